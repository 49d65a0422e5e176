//! `thermatt simulate-pass PASS.toml --output DIR`: thermocouple traces of a whole pass, and the pass-file format
//! (documented in `docs/ESTIMATOR.md`).
//!
//! The simulation propagates the orbit with the core's [`EpochProvider`] (the estimator's own), computes each
//! plate's absorbed flux with the forward flux model at the true attitude, and integrates each plate's forward
//! thermal model with [`SUBSTEPS`] flux steps per sample (lumped RK4 for ДРТП-1, the 21-node Crank–Nicolson slab
//! for ДРТП-2) — finer than the estimator's one backward-Euler step per sample, so the inverse never sees its own
//! discretisation. Readings get Gaussian noise and are quantised.

use super::simulate_sensor::{Gauss, FORWARD_MAX_STEP_S, FORWARD_NODES};
use super::CommandError;
use serde::Deserialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use thermatt::estimator::{EpochProvider, OrbitSource, SunSource};
use thermatt::flux::plate::CUBESAT6_NAMES;
use thermatt::flux::{absorbed, AlbedoModel, FluxSample, Plate};
use thermatt::frames::Attitude;
use thermatt::nalgebra::{Matrix3, Rotation3, Vector3};
use thermatt::sensor::material::ZERO_CELSIUS_K;
use thermatt::sensor::{preset, LumpedPlate, SensorSpec, Slab, Thermocouples};

/// Flux steps per sample in the forward simulation.
pub const SUBSTEPS: usize = 10;

/// A pass file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassFile {
    /// A label.
    pub name: Option<String>,
    /// Free-text provenance.
    pub description: Option<String>,
    /// Planet (default `earth`).
    pub planet: Option<String>,
    /// S₀ at 1 AU (W/m²), default 1398.
    pub solar_constant_w_m2: Option<f64>,
    /// Pass length (s).
    pub duration_s: f64,
    /// Sampling interval Δt (s).
    pub sample_interval_s: f64,
    /// The orbit at t = 0.
    pub orbit: PassOrbit,
    /// The Sun at t = 0.
    pub sun: PassSun,
    /// The attitude profile.
    pub attitude: PassAttitude,
    /// The sensors.
    pub sensors: PassSensors,
    /// Thermocouple and front-end noise.
    pub noise: PassNoise,
    /// Estimator settings for `thermatt run`.
    #[serde(default)]
    pub estimator: PassEstimator,
}

/// `[orbit]`: Keplerian elements with the position at t = 0, or a TLE (then `[sun] utc` is t = 0).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassOrbit {
    /// H_π (km).
    pub perigee_altitude_km: Option<f64>,
    /// H_a (km).
    pub apogee_altitude_km: Option<f64>,
    /// Ω (deg).
    pub raan_deg: Option<f64>,
    /// i (deg).
    pub inclination_deg: Option<f64>,
    /// ω (deg).
    pub arg_perigee_deg: Option<f64>,
    /// u at t = 0 (deg).
    pub arg_latitude_deg: Option<f64>,
    /// TLE lines.
    pub tle: Option<[String; 2]>,
}

/// `[sun]`: the dissertation's Δt at t = 0 or a UTC date for t = 0.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassSun {
    /// Δt (days) at t = 0.
    pub days_since_vernal_equinox: Option<f64>,
    /// UTC of t = 0 (ISO 8601).
    pub utc: Option<String>,
}

/// `[attitude]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassAttitude {
    /// `orbital` (fixed in n r b), `inertial` (fixed in XYZ) or `tumble` (constant body rate).
    pub profile: String,
    /// Pitch ϑ at t = 0 (deg).
    pub pitch_deg: f64,
    /// Yaw ψ at t = 0 (deg).
    pub yaw_deg: f64,
    /// Roll γ at t = 0 (deg).
    pub roll_deg: f64,
    /// Body rate (deg/s) about X_C, Y_C, Z_C relative to inertial space (`tumble` only).
    pub rate_deg_s: Option<[f64; 3]>,
}

/// `[sensors]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassSensors {
    /// Plate preset: `drtp1` or `drtp2`.
    pub preset: String,
    /// Layout: `cubesat-6` (one plate per face).
    pub layout: String,
    /// Initial plate temperature (°C).
    pub initial_c: f64,
}

/// `[noise]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassNoise {
    /// Reading noise σ (K = °C difference) after front-end filtering.
    pub sigma_c: f64,
    /// ADC quantum (°C), 0 for none.
    pub quantum_c: f64,
    /// RNG seed of the noise.
    pub seed: u64,
}

/// `[estimator]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassEstimator {
    /// Inverse solver future steps r.
    pub future_steps: usize,
    /// Estimate every this many seconds.
    pub estimate_every_s: f64,
    /// Random restarts with a warm start.
    pub warm_restarts: usize,
    /// Random restarts of a cold solve.
    pub cold_restarts: usize,
    /// Seed of the restart RNG.
    pub seed: u64,
}

impl Default for PassEstimator {
    fn default() -> Self {
        PassEstimator {
            future_steps: 10,
            estimate_every_s: 10.0,
            warm_restarts: 4,
            cold_restarts: 200,
            seed: 1,
        }
    }
}

fn err(message: impl Into<String>) -> CommandError {
    CommandError(message.into())
}

impl PassFile {
    /// Reads a pass file.
    pub fn load(path: &Path) -> Result<Self, CommandError> {
        let text = std::fs::read_to_string(path).map_err(|e| err(format!("{}: {e}", path.display())))?;
        Self::parse(&text).map_err(|e| err(format!("{}: {}", path.display(), e.0)))
    }

    /// Parses and checks pass-file text (what [`PassFile::load`] does after reading the file).
    pub fn parse(text: &str) -> Result<Self, CommandError> {
        let p: PassFile = toml::from_str(text).map_err(|e| err(e.to_string()))?;
        let positive = |x: f64| x > 0.0 && x.is_finite();
        if !positive(p.duration_s) {
            return Err(err(format!(
                "duration_s must be positive and finite, got {}",
                p.duration_s
            )));
        }
        if !positive(p.sample_interval_s) {
            return Err(err(format!(
                "sample_interval_s must be positive and finite, got {}",
                p.sample_interval_s
            )));
        }
        let non_negative = |x: f64| x >= 0.0 && x.is_finite();
        if !(non_negative(p.noise.sigma_c) && non_negative(p.noise.quantum_c)) {
            return Err(err(format!(
                "[noise] sigma_c and quantum_c must be non-negative and finite, got {} and {}",
                p.noise.sigma_c, p.noise.quantum_c
            )));
        }
        Ok(p)
    }

    /// The planet.
    pub fn planet(&self) -> Result<thermatt::planet::Planet, CommandError> {
        match &self.planet {
            None => Ok(thermatt::planet::Planet::Earth),
            Some(n) => thermatt::planet::Planet::parse(n).map_err(|e| err(e.to_string())),
        }
    }

    /// The epoch provider (shared by the simulation and the estimator).
    pub fn provider(&self) -> Result<EpochProvider, CommandError> {
        use thermatt::orbit::{KeplerOrbit, OrbitElements, TleOrbit};
        use thermatt::sun::FluxDistance;
        use thermatt::time::UtcEpoch;
        let planet = self.planet()?;
        let utc = match &self.sun.utc {
            Some(t) => Some(UtcEpoch::parse_iso8601(t).map_err(|e| err(format!("[sun] utc = \"{t}\": {e}")))?),
            None => None,
        };
        let (sun, flux_distance) = match (self.sun.days_since_vernal_equinox, utc) {
            (Some(d), None) => (
                SunSource::Equinox {
                    days_since_vernal_equinox_at_zero: d,
                },
                FluxDistance::Mean,
            ),
            (None, Some(e)) => (SunSource::Dated { epoch_at_zero: e }, FluxDistance::Instantaneous),
            _ => return Err(err("[sun] needs exactly one of days_since_vernal_equinox or utc")),
        };
        let o = &self.orbit;
        let orbit = if let Some([l1, l2]) = &o.tle {
            let Some(e) = utc else {
                return Err(err("[orbit] tle needs [sun] utc for t = 0"));
            };
            let tle = TleOrbit::from_lines_for_planet(l1.as_bytes(), l2.as_bytes(), planet)
                .map_err(|e| err(format!("[orbit] tle: {e}")))?;
            OrbitSource::Tle {
                orbit: tle,
                epoch_at_zero: e,
            }
        } else {
            let need = |v: Option<f64>, k: &str| v.ok_or_else(|| err(format!("[orbit] {k} is required")));
            let hp = need(o.perigee_altitude_km, "perigee_altitude_km")?;
            let ha = need(o.apogee_altitude_km, "apogee_altitude_km")?;
            let el = OrbitElements::from_km_deg(
                hp,
                ha,
                need(o.raan_deg, "raan_deg")?,
                need(o.inclination_deg, "inclination_deg")?,
                o.arg_perigee_deg.unwrap_or(0.0),
            );
            let orbit = KeplerOrbit::new(el, &planet.constants()).map_err(|e| err(format!("[orbit]: {e}")))?;
            let u0 = need(o.arg_latitude_deg, "arg_latitude_deg")?;
            let t0 = orbit
                .time_since_node_at_arg_latitude(u0.to_radians())
                .map_err(|e| err(format!("[orbit]: {e}")))?;
            OrbitSource::Kepler {
                orbit,
                time_since_node_at_zero_s: t0,
            }
        };
        Ok(EpochProvider {
            planet,
            orbit,
            sun,
            solar_constant_w_m2: self
                .solar_constant_w_m2
                .unwrap_or(thermatt::planet::SOLAR_CONSTANT_DISSERTATION_W_M2),
            flux_distance,
            albedo_model: AlbedoModel::Dissertation,
        })
    }

    /// The plate preset.
    pub fn spec(&self) -> Result<SensorSpec, CommandError> {
        preset::by_name(&self.sensors.preset)
            .ok_or_else(|| err(format!("[sensors] preset = \"{}\": unknown", self.sensors.preset)))
    }

    /// The sensor names and body normals.
    pub fn layout(&self) -> Result<Vec<(String, Vector3<f64>)>, CommandError> {
        match self.sensors.layout.as_str() {
            "cubesat-6" => Ok(CUBESAT6_NAMES
                .iter()
                .zip(thermatt::flux::cubesat6::<f64>())
                .map(|(n, p)| ((*n).to_string(), p.normal_body()))
                .collect()),
            other => Err(err(format!(
                "[sensors] layout = \"{other}\": unknown (known: cubesat-6)"
            ))),
        }
    }

    /// The flux-model plates (normal + the preset's coating).
    pub fn plates(&self) -> Result<Vec<Plate<f64>>, CommandError> {
        let spec = self.spec()?;
        self.layout()?
            .into_iter()
            .map(|(_, n)| {
                Plate::new(n, spec.coating.solar_absorptance, spec.coating.emissivity).map_err(|e| err(e.to_string()))
            })
            .collect()
    }
}

/// The true attitude as a function of time.
pub struct Truth {
    provider: EpochProvider,
    profile: Profile,
}

enum Profile {
    Orbital(Attitude<f64>),
    /// v_body = M v_eq.
    Inertial(Matrix3<f64>),
    Tumble {
        m0: Matrix3<f64>,
        rate_rad_s: Vector3<f64>,
    },
}

impl Truth {
    /// From the pass file.
    pub fn new(pass: &PassFile) -> Result<Self, CommandError> {
        let provider = pass.provider()?;
        let a = &pass.attitude;
        let a0 =
            Attitude::from_degrees(a.pitch_deg, a.yaw_deg, a.roll_deg).map_err(|e| err(format!("[attitude]: {e}")))?;
        let b0 = provider.orbit_state(0.0).map_err(|e| err(e.to_string()))?.b_matrix;
        let profile = match a.profile.as_str() {
            "orbital" => Profile::Orbital(a0),
            "inertial" => Profile::Inertial(a0.matrix_a() * b0),
            "tumble" => {
                let r = a.rate_deg_s.ok_or_else(|| err("[attitude] tumble needs rate_deg_s"))?;
                Profile::Tumble {
                    m0: a0.matrix_a() * b0,
                    rate_rad_s: Vector3::new(r[0], r[1], r[2]).map(f64::to_radians),
                }
            }
            other => {
                return Err(err(format!(
                    "[attitude] profile = \"{other}\": use orbital, inertial or tumble"
                )))
            }
        };
        Ok(Truth { provider, profile })
    }

    /// The true attitude at `t_s`.
    pub fn at(&self, t_s: f64) -> Result<Attitude<f64>, CommandError> {
        let m = match &self.profile {
            Profile::Orbital(a) => return Ok(*a),
            Profile::Inertial(m) => *m,
            Profile::Tumble { m0, rate_rad_s } => {
                // The body turns at ω (body axes) relative to inertial space: body components of fixed vectors
                // rotate by −ω t, v_body(t) = R(−ω t) v_body(0).
                Rotation3::from_scaled_axis(-rate_rad_s * t_s).into_inner() * m0
            }
        };
        let b = self.provider.orbit_state(t_s).map_err(|e| err(e.to_string()))?.b_matrix;
        let a = m * b.transpose();
        Ok(Attitude::from_matrix_a_unchecked(&a).reduced())
    }

    /// True absorbed fluxes (W/m²) and the shadow flag at `t_s`.
    pub fn fluxes(&self, plates: &[Plate<f64>], t_s: f64) -> Result<(Vec<f64>, bool), CommandError> {
        let g = self.provider.geometry(t_s).map_err(|e| err(e.to_string()))?;
        let ctx = self.provider.context::<f64>(&g).map_err(|e| err(e.to_string()))?;
        let mut out = vec![FluxSample::<f64>::default(); plates.len()];
        absorbed(&ctx, plates, &self.at(t_s)?, &mut out).map_err(|e| err(e.to_string()))?;
        Ok((out.iter().map(|s| s.absorbed_w_m2).collect(), g.in_shadow))
    }
}

/// One simulated sample row.
#[derive(Debug, Clone)]
pub struct SimRow {
    /// Time (s).
    pub t_s: f64,
    /// Readings (K) per sensor.
    pub temps_k: Vec<f64>,
    /// True attitude.
    pub truth: Attitude<f64>,
    /// True absorbed fluxes (W/m²).
    pub fluxes_w_m2: Vec<f64>,
    /// In shadow.
    pub in_shadow: bool,
}

// Six of these live in a Vec for one pass; the size difference does not matter.
#[allow(clippy::large_enum_variant)]
enum Forward {
    Lumped(LumpedPlate<f64>),
    Slab(Slab<f64, FORWARD_NODES>),
}

/// Simulates the pass; `progress(done, total)` is called every sample.
pub fn simulate(pass: &PassFile, progress: &mut dyn FnMut(usize, usize)) -> Result<Vec<SimRow>, CommandError> {
    simulate_with_plates(pass, &pass.plates()?, progress)
}

/// As [`simulate`], with the flux-model plates given instead of the pass's (one per layout sensor), e.g. a
/// plate whose coating has degraded (another A_S than the one the estimator assumes). The thermal model stays
/// the preset's.
pub fn simulate_with_plates(
    pass: &PassFile,
    plates: &[Plate<f64>],
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<SimRow>, CommandError> {
    let truth = Truth::new(pass)?;
    let spec = pass.spec()?;
    let t0_k = pass.sensors.initial_c + ZERO_CELSIUS_K;
    let mut forward: Vec<Forward> = plates
        .iter()
        .map(|_| match spec.thermocouples {
            Thermocouples::Plate => LumpedPlate::new(&spec, t0_k).map(Forward::Lumped),
            Thermocouples::FrontAndBack => Slab::new(&spec, t0_k).map(Forward::Slab),
        })
        .collect::<Result<_, _>>()
        .map_err(|e| err(e.to_string()))?;
    let dt = pass.sample_interval_s;
    let n = (pass.duration_s / dt).floor() as usize;
    let sub = SUBSTEPS.max((dt / FORWARD_MAX_STEP_S).ceil() as usize);
    let h = dt / sub as f64;
    let mut gauss = Gauss::new(pass.noise.seed);
    let (sigma, quantum) = (pass.noise.sigma_c, pass.noise.quantum_c);
    let mut read = |v: f64| {
        let v = v + sigma * gauss.normal();
        if quantum > 0.0 {
            (v / quantum).round() * quantum
        } else {
            v
        }
    };
    let (mut q_prev, mut shadow) = truth.fluxes(plates, 0.0)?;
    let mut rows = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let t = k as f64 * dt;
        if k > 0 {
            for j in 1..=sub {
                let (q, s) = truth.fluxes(plates, t - dt + j as f64 * h)?;
                for (m, f) in forward.iter_mut().enumerate() {
                    match f {
                        Forward::Lumped(p) => p.advance(h, q_prev[m], q[m]),
                        Forward::Slab(p) => p.advance(h, q_prev[m], q[m], 0.0, 0.0),
                    }
                    .map_err(|e| err(format!("forward model at t = {t} s: {e}")))?;
                }
                q_prev = q;
                shadow = s;
            }
        }
        let temps_k = forward
            .iter()
            .map(|f| match f {
                Forward::Lumped(p) => p.temp_k(),
                Forward::Slab(p) => p.back_k(),
            })
            .map(&mut read)
            .collect();
        rows.push(SimRow {
            t_s: t,
            temps_k,
            truth: truth.at(t)?,
            fluxes_w_m2: q_prev.clone(),
            in_shadow: shadow,
        });
        progress(k, n);
    }
    Ok(rows)
}

/// Renders the temperatures CSV (°C): `time_s` + one column per sensor.
pub fn temperatures_csv(pass: &PassFile, names: &[String], rows: &[SimRow]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# thermatt simulate-pass: {} ({} plates, {} layout); noise sigma {} C, quantum {} C, seed {}",
        pass.name.as_deref().unwrap_or("pass"),
        pass.sensors.preset,
        pass.sensors.layout,
        pass.noise.sigma_c,
        pass.noise.quantum_c,
        pass.noise.seed
    );
    let _ = writeln!(s, "time_s,{}", names.join(","));
    for r in rows {
        let vals: Vec<String> = r.temps_k.iter().map(|v| format!("{:.4}", v - ZERO_CELSIUS_K)).collect();
        let _ = writeln!(s, "{},{}", r.t_s, vals.join(","));
    }
    s
}

/// Renders the truth CSV: attitude (deg), shadow flag and absorbed fluxes (W/m²) per sensor.
pub fn truth_csv(names: &[String], rows: &[SimRow]) -> String {
    let mut s = String::new();
    let q: Vec<String> = names.iter().map(|n| format!("q_{n}_w_m2")).collect();
    let _ = writeln!(s, "time_s,pitch_deg,yaw_deg,roll_deg,in_shadow,{}", q.join(","));
    for r in rows {
        let [p, y, ro] = r.truth.to_degrees();
        let f: Vec<String> = r.fluxes_w_m2.iter().map(|v| format!("{v:.4}")).collect();
        let _ = writeln!(
            s,
            "{},{p:.6},{y:.6},{ro:.6},{},{}",
            r.t_s,
            u8::from(r.in_shadow),
            f.join(",")
        );
    }
    s
}

/// Arguments of `thermatt simulate-pass`.
#[derive(Debug, Clone, clap::Args)]
pub struct SimulatePassArgs {
    /// Pass TOML file.
    pub pass: PathBuf,
    /// Output directory (created): `temperatures.csv`, `truth.csv`.
    #[arg(long)]
    pub output: PathBuf,
}

/// `thermatt simulate-pass`.
pub fn run(args: &SimulatePassArgs) -> Result<(), CommandError> {
    let pass = PassFile::load(&args.pass)?;
    let names: Vec<String> = pass.layout()?.into_iter().map(|(n, _)| n).collect();
    let rows = simulate(&pass, &mut |_, _| {})?;
    std::fs::create_dir_all(&args.output).map_err(|e| err(format!("{}: {e}", args.output.display())))?;
    let write = |f: &str, text: String| {
        let p = args.output.join(f);
        std::fs::write(&p, text).map_err(|e| err(format!("{}: {e}", p.display())))
    };
    write("temperatures.csv", temperatures_csv(&pass, &names, &rows))?;
    write("truth.csv", truth_csv(&names, &rows))?;
    eprintln!(
        "wrote {} samples of {} sensors to {}",
        rows.len(),
        names.len(),
        args.output.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::PassFile;

    const CASE2: &str = include_str!("../../../../fixtures/passes/case2-orbit.toml");

    #[test]
    fn the_fixture_parses() {
        assert!(PassFile::parse(CASE2).is_ok());
    }

    /// An infinite sampling interval or noise (TOML `inf`, found by the fuzzer) is refused with the value, not
    /// passed on to a simulation that would never sample or an inverse solver with an infinite σ.
    #[test]
    fn non_finite_interval_and_noise_are_refused() {
        for (from, to, what) in [
            (
                "sample_interval_s = 1.0",
                "sample_interval_s = inf",
                "sample_interval_s",
            ),
            (
                "sample_interval_s = 1.0",
                "sample_interval_s = nan",
                "sample_interval_s",
            ),
            ("sigma_c = 0.05", "sigma_c = inf", "sigma_c"),
        ] {
            assert!(CASE2.contains(from), "{from}");
            let text = CASE2.replacen(from, to, 1);
            let e = PassFile::parse(&text).err().map(|e| e.0).unwrap_or_default();
            assert!(
                e.contains(what) && (e.contains("inf") || e.contains("NaN")),
                "{to}: {e}"
            );
        }
    }
}
