//! `thermatt window-study`: the accuracy and the trustworthiness of the joint window fit
//! ([`thermatt::attitude::window`]) and of the MEKF ([`thermatt::filter`]) over windows of epochs.
//!
//! **Geometries.** The nine reference cases (`fixtures/dissertation/case-*.toml`: their orbit, date and true
//! attitude, the window starting at the case's epoch) and random LEO geometries from
//! [`crate::random_geometry::draw`] whose first epoch is sunlit (perigee 300–1500 km, any plane, argument of
//! latitude and day, a uniformly random attitude). Each geometry is propagated as a Kepler orbit with the
//! dissertation's Sun model (the Sun moves by t/86400 days).
//!
//! **Windows.** Lengths L (minutes, default 0, 1, 5, 20; 0 is the single-epoch weighted snapshot) sampled every
//! `--step` seconds (default 30 s: 1, 3, 11 and 41 epochs), with the attitude fixed in the inertial frame or in the
//! orbital frame; the reference epoch is the first. Fluxes are the forward model's at the truth plus Gaussian
//! noise of 1σ = δ·q + σ₀ (σ₀ = `--floor`, default 0.5 W/m²), clamped at 0; the fit's σ_m = δ·q_m^exp + σ₀ is
//! computed from the *measured* flux, as a flight estimator must. Every run is seeded by (seed, geometry, trial,
//! configuration), so results do not depend on the thread count.
//!
//! **Scores** (per length × frame × noise × regime; *sunlit* = every epoch sunlit). The error is the rotation
//! angle between the estimate and the truth at the reference epoch (the body-nadir angle when yaw is not
//! determined). *Confident-wrong*: confident and error > 5 × the predicted total 1σ or > 20°. *Not confident*:
//! the verdict's doubt is anything but none (rival, poor fit, imprecise, no bound). *Efficiency* per angle:
//! √mean((e_i/σ_i)²) over confident results, e_i the angle error, σ_i the bound's 1σ (1 when the bound is attained).
//!
//! **MEKF** on the 20-minute windows: initialised from the weighted snapshot (1-epoch window fit) of the first
//! epoch with its bound covariance (30° per axis when it has none; an axis the bound leaves unobserved, yaw held in
//! shadow, gets the filter's 30° prior, [`thermatt::filter::FilterConfig::unobserved_sigma_rad`]), then sequential
//! updates at every epoch,
//! without gyro (held in the true frame, q = 1e-10 rad²/s) and with a simulated gyro (reading the true mean body
//! rate between epochs + bias (5, −3, 2)·1e-5 rad/s + white noise of ARW 1e-4 rad/√s). Reported: the final-epoch
//! error p50/p95, the fraction beyond 5σ of the filter's own covariance, and the NIS per degree of freedom (first
//! update excluded).

use super::CommandError;
use crate::accuracy::{cell, cmd, gaussian, quantile, stream, write_text, Case};
use crate::random_geometry::draw;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use thermatt::attitude::{
    FluxModel, Frame, Motion, NoiseModel, PlateModel, Window, WindowConfig, WindowEpoch, WindowFit,
};
use thermatt::epoch::EpochGeometry;
use thermatt::filter::{FilterConfig, GyroNoise, Mekf};
use thermatt::flux::{cubesat6, EpochContext, FluxEnvironment, Plate};
use thermatt::frames::{wrap_pi, Attitude};
use thermatt::nalgebra::{Matrix3, UnitQuaternion, Vector3};
use thermatt::orbit::{KeplerOrbit, OrbitElements};
use thermatt::planet::{Planet, SOLAR_CONSTANT_DISSERTATION_W_M2};
use thermatt::sun::{FluxDistance, SunModel};

/// Arguments of `thermatt window-study`.
#[derive(Debug, Clone, clap::Args)]
pub struct WindowStudyArgs {
    /// Folder with the reference cases (`case-*.toml`).
    #[arg(long, default_value = "fixtures/dissertation")]
    pub cases: PathBuf,
    /// Noise trials per reference case and configuration.
    #[arg(long, default_value_t = 20)]
    pub case_trials: usize,
    /// Random LEO geometries (one trial each per configuration).
    #[arg(long, default_value_t = 200)]
    pub geometries: usize,
    /// Window lengths (minutes); 0 is the single-epoch snapshot.
    #[arg(long, value_delimiter = ',', default_values_t = [0.0, 1.0, 5.0, 20.0])]
    pub minutes: Vec<f64>,
    /// Sampling step (s).
    #[arg(long, default_value_t = 30.0)]
    pub step: f64,
    /// Relative 1σ flux-noise levels δ (0.03 = 3 %).
    #[arg(long, value_delimiter = ',', default_values_t = [0.005, 0.01, 0.03, 0.05])]
    pub noise: Vec<f64>,
    /// Noise floor σ₀ (W/m²).
    #[arg(long, default_value_t = 0.5)]
    pub floor: f64,
    /// Seed of every stream.
    #[arg(long, default_value_t = 2026)]
    pub seed: u64,
    /// Worker threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Output folder for `window-study.{csv,md}`, `window-study-runs.csv` and `window-study-mekf.csv`
    /// (`--out`, as the other studies; `--output` is an alias).
    #[arg(long = "out", visible_alias = "output", default_value = "target/window-study")]
    pub output: PathBuf,
    /// A reduced configuration for smoke tests: 2 case trials, 4 geometries, lengths 0 and 5 min, noise 3 %.
    #[arg(long)]
    pub small: bool,
    /// Hide the progress bar.
    #[arg(long)]
    pub no_progress: bool,
    /// The verdict's rival threshold Λ_min, in (0, 1) (default: the library's, `ConfidenceConfig::default`).
    #[arg(long)]
    pub min_lr: Option<f64>,
}

/// A geometry to propagate: Kepler elements, the start, the date and the truth at the first epoch.
#[derive(Debug, Clone)]
struct Geometry {
    name: String,
    reference: bool,
    /// Perigee and apogee altitude (km), RAAN, inclination, argument of perigee (deg).
    elements: [f64; 5],
    /// Argument of latitude (deg) or time since the node (s) at the first epoch.
    start: Start,
    days: f64,
    truth: Attitude<f64>,
}

#[derive(Debug, Clone, Copy)]
enum Start {
    ArgLatitudeDeg(f64),
    SecondsSinceNode(f64),
}

/// One window run.
#[derive(Debug, Clone)]
pub struct Run {
    /// Geometry name.
    pub geometry: String,
    /// From a reference case.
    pub reference: bool,
    /// Trial.
    pub trial: usize,
    /// Window length (min).
    pub minutes: f64,
    /// Inertial (`true`) or orbital frame.
    pub inertial: bool,
    /// δ.
    pub noise: f64,
    /// Every epoch sunlit.
    pub sunlit: bool,
    /// Epochs.
    pub epochs: usize,
    /// Error at the reference epoch (deg).
    pub error_deg: f64,
    /// Per-angle errors (deg).
    pub angle_error_deg: [f64; 3],
    /// Predicted total 1σ (deg), NaN without a bound.
    pub sigma_deg: f64,
    /// Predicted per-angle 1σ (deg), NaN when not determined.
    pub angle_sigma_deg: [f64; 3],
    /// Verdict.
    pub confident: bool,
    /// The doubt, as text.
    pub doubt: String,
    /// Distinct minima.
    pub candidates: usize,
    /// J_w / (N − 3).
    pub cost_per_dof: f64,
    /// Wall time of the fit (µs).
    pub micros: f64,
    /// J_w of one descent from the truth minus the fit's best J_w: negative when the search missed a better
    /// minimum (the true basin), between 0 and −2 ln Λ_min when the true basin is a plausible rival, larger when
    /// the noise made another minimum fit better beyond the rival threshold (a genuine ambiguity).
    pub true_basin_gap: f64,
}

/// One MEKF run on a 20-minute window.
#[derive(Debug, Clone)]
pub struct FilterRun {
    /// Geometry name.
    pub geometry: String,
    /// Trial.
    pub trial: usize,
    /// Inertial or orbital truth.
    pub inertial: bool,
    /// δ.
    pub noise: f64,
    /// Every epoch sunlit.
    pub sunlit: bool,
    /// With the simulated gyro.
    pub gyro: bool,
    /// Error of the initialising snapshot (deg).
    pub initial_error_deg: f64,
    /// The initialising snapshot was confident.
    pub initial_confident: bool,
    /// Final-epoch error (deg).
    pub final_error_deg: f64,
    /// Final 1σ (deg).
    pub final_sigma_deg: f64,
    /// Σ NIS (first update excluded).
    pub nis: f64,
    /// Its degrees of freedom.
    pub dof: usize,
    /// Sensor-epochs rejected by the gate.
    pub rejected: usize,
    /// The filter failed (error); the other fields are NaN.
    pub failed: bool,
    /// The error, when it failed.
    pub error: String,
    /// Axes of the initial covariance left unobserved that started with the prior (`Mekf::initial_prior_axes`).
    pub prior_axes: usize,
}

/// One configuration's summary.
#[derive(Debug, Clone)]
pub struct Summary {
    /// Length (min).
    pub minutes: f64,
    /// Inertial frame.
    pub inertial: bool,
    /// δ.
    pub noise: f64,
    /// Regime label.
    pub regime: &'static str,
    /// Runs.
    pub runs: usize,
    /// p50, p95 error over all runs (deg).
    pub p50: f64,
    /// p95.
    pub p95: f64,
    /// Confident runs.
    pub confident: usize,
    /// p50 among confident.
    pub p50_confident: f64,
    /// p95 among confident.
    pub p95_confident: f64,
    /// Confident-wrong runs.
    pub confident_wrong: usize,
    /// Runs with a plausible rival.
    pub rival: usize,
    /// Per-angle efficiency √mean((e/σ)²) over confident runs.
    pub efficiency: [f64; 3],
    /// p50 of the predicted total 1σ among confident (deg).
    pub sigma_p50: f64,
}

fn geometry_cases(folder: &Path) -> Result<Vec<Geometry>, CommandError> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(folder)
        .map_err(|e| CommandError(format!("{}: {e}", folder.display())))?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("case-") && n.ends_with(".toml"))
        })
        .collect();
    paths.sort();
    let mut out = Vec::new();
    for p in paths {
        let case = Case::load(&p)?;
        let o = &case.scenario.orbit;
        let need =
            |v: Option<f64>, k: &str| v.ok_or_else(|| CommandError(format!("{}: [orbit] {k} needed", p.display())));
        let elements = [
            need(o.perigee_altitude_km, "perigee_altitude_km")?,
            need(o.apogee_altitude_km, "apogee_altitude_km")?,
            need(o.raan_deg, "raan_deg")?,
            need(o.inclination_deg, "inclination_deg")?,
            o.arg_perigee_deg.unwrap_or(0.0),
        ];
        let start = match (o.arg_latitude_deg, o.seconds_since_ascending_node) {
            (Some(u), _) => Start::ArgLatitudeDeg(u),
            (None, Some(t)) => Start::SecondsSinceNode(t),
            (None, None) => return Err(CommandError(format!("{}: no position in orbit", p.display()))),
        };
        let days = case
            .scenario
            .sun
            .days_since_vernal_equinox
            .ok_or_else(|| CommandError(format!("{}: needs days_since_vernal_equinox", p.display())))?;
        out.push(Geometry {
            name: case.name.clone(),
            reference: true,
            elements,
            start,
            days,
            truth: case.truth,
        });
    }
    if out.is_empty() {
        return Err(CommandError(format!("no case-*.toml in {}", folder.display())));
    }
    Ok(out)
}

/// The per-epoch contexts and B matrices of a window.
struct Pass {
    contexts: Vec<EpochContext<f64>>,
    b: Vec<Matrix3<f64>>,
    times: Vec<f64>,
    sunlit: bool,
}

fn propagate(g: &Geometry, minutes: f64, step_s: f64) -> Result<Pass, CommandError> {
    let [hp, ha, raan, inc, argp] = g.elements;
    let orbit = KeplerOrbit::new(
        OrbitElements::from_km_deg(hp, ha, raan, inc, argp),
        &Planet::Earth.constants(),
    )
    .map_err(cmd)?;
    let t0 = match g.start {
        Start::ArgLatitudeDeg(u) => orbit.time_since_node_at_arg_latitude(u.to_radians()).map_err(cmd)?,
        Start::SecondsSinceNode(t) => t,
    };
    let n = (minutes * 60.0 / step_s).round() as usize;
    let mut pass = Pass {
        contexts: Vec::with_capacity(n + 1),
        b: Vec::with_capacity(n + 1),
        times: Vec::with_capacity(n + 1),
        sunlit: true,
    };
    for i in 0..=n {
        let t = i as f64 * step_s;
        let state = orbit.state_at_time_since_node(t0 + t).map_err(cmd)?;
        let sun = SunModel::Equinox {
            days_since_vernal_equinox: g.days + t / 86400.0,
        }
        .geometry(Planet::Earth)
        .map_err(cmd)?;
        let geo = EpochGeometry::new(
            Planet::Earth,
            &state,
            &sun,
            SOLAR_CONSTANT_DISSERTATION_W_M2,
            FluxDistance::Mean,
        )
        .map_err(cmd)?;
        let env = FluxEnvironment::for_planet(&geo.planet_constants, geo.solar_flux_w_m2);
        let ctx = EpochContext::new(&env, &geo.b_matrix, &geo.sun_eq, geo.radius_m).map_err(cmd)?;
        pass.sunlit &= !ctx.in_shadow();
        pass.contexts.push(ctx);
        pass.b.push(geo.b_matrix);
        pass.times.push(t);
    }
    Ok(pass)
}

/// Truth per epoch (A_k = A_r M_k), measured fluxes and the fit's σ.
struct Data {
    truths: Vec<Attitude<f64>>,
    measured: Vec<Vec<f64>>,
    sigma: Vec<Vec<f64>>,
}

fn simulate(
    pass: &Pass,
    plates: &[Plate<f64>],
    truth: &Attitude<f64>,
    frame: Frame,
    noise: &NoiseModel<f64>,
    seed: u64,
    path: &[u64],
) -> Result<Data, CommandError> {
    let mut rng = stream(seed, path);
    let mut d = Data {
        truths: Vec::new(),
        measured: Vec::new(),
        sigma: Vec::new(),
    };
    let b0 = pass.b.first().copied().unwrap_or_else(Matrix3::identity);
    for (ctx, b) in pass.contexts.iter().zip(&pass.b) {
        let m = match frame {
            Frame::Inertial => b0 * b.transpose(),
            Frame::Orbital => Matrix3::identity(),
        };
        let t = Attitude::from_matrix_a_unchecked(&(truth.matrix_a() * m));
        let model = PlateModel::new(ctx, plates);
        let mut q = vec![0.0; plates.len()];
        let mut j = vec![[0.0; 3]; plates.len()];
        model.evaluate(&t, &mut q, &mut j).map_err(cmd)?;
        let meas: Vec<f64> = q
            .iter()
            .map(|&v| (v + noise.sigma(v) * gaussian(&mut rng)).max(0.0))
            .collect();
        d.sigma.push(meas.iter().map(|&v| noise.sigma(v)).collect());
        d.measured.push(meas);
        d.truths.push(t);
    }
    Ok(d)
}

/// The window epochs of `pass` with `data`'s measured fluxes and σ, one per model (the first `models.len()`).
fn window_epochs<'a>(
    models: &'a [PlateModel<'a, f64>],
    pass: &'a Pass,
    data: &'a Data,
) -> Vec<WindowEpoch<'a, f64, PlateModel<'a, f64>>> {
    models
        .iter()
        .zip(&data.measured)
        .zip(&data.sigma)
        .zip(pass.times.iter().zip(&pass.b))
        .map(|(((model, m), s), (&t, &b))| WindowEpoch {
            model,
            measured_w_m2: m,
            sigma_w_m2: s,
            time_s: t,
            equatorial_to_orbital: b,
        })
        .collect()
}

/// The attitude motion of `frame`: fixed in it.
fn motion(frame: Frame) -> Motion<f64> {
    match frame {
        Frame::Inertial => Motion::inertial(),
        Frame::Orbital => Motion::orbital(),
    }
}

/// The window fit's configuration: the library's, with `--min-lr` as the rival threshold of the window's verdict
/// and of its snapshot seeds.
fn window_config(args: &WindowStudyArgs) -> WindowConfig<f64> {
    let mut config = WindowConfig::default();
    if let Some(lr) = args.min_lr {
        config.confidence.min_likelihood_ratio = lr;
        config.snapshot.confidence.min_likelihood_ratio = lr;
    }
    config
}

/// The window fit of the first `count` epochs of `pass`, seeded by (`rng_seed`, `path`).
fn fit_window(
    config: &WindowConfig<f64>,
    pass: &Pass,
    plates: &[Plate<f64>],
    data: &Data,
    (count, frame): (usize, Frame),
    (rng_seed, path): (u64, &[u64]),
) -> Result<WindowFit<f64>, CommandError> {
    let models: Vec<PlateModel<'_, f64>> = pass
        .contexts
        .iter()
        .take(count)
        .map(|c| PlateModel::new(c, plates))
        .collect();
    let epochs = window_epochs(&models, pass, data);
    let window = Window::new(&epochs, motion(frame), 0).map_err(cmd)?;
    let mut rng = stream(rng_seed ^ 0x5749_4e44, path);
    window.fit(config, &[], &mut rng).map_err(cmd)
}

/// J_w of one descent from the truth (reference epoch) in the same window as [`fit_window`], minus `best`.
fn true_basin_gap(
    pass: &Pass,
    plates: &[Plate<f64>],
    data: &Data,
    frame: Frame,
    truth: &Attitude<f64>,
    best: f64,
) -> Result<f64, CommandError> {
    let models: Vec<PlateModel<'_, f64>> = pass.contexts.iter().map(|c| PlateModel::new(c, plates)).collect();
    let epochs = window_epochs(&models, pass, data);
    let window = Window::new(&epochs, motion(frame), 0).map_err(cmd)?;
    let defaults = WindowConfig::<f64>::default();
    let only_truth = WindowConfig {
        seed_epochs: 0,
        random_starts: 0,
        snapshot: thermatt::attitude::RestartConfig {
            confidence_restarts: 0,
            ..defaults.snapshot
        },
        ..defaults
    };
    let mut rng = stream(0, &[]);
    let fit = window.fit(&only_truth, &[*truth], &mut rng).map_err(cmd)?;
    Ok(fit.cost - best)
}

fn nadir_angle(a: &Attitude<f64>, b: &Attitude<f64>) -> f64 {
    let n = Vector3::new(0.0, -1.0, 0.0);
    (a.matrix_a() * n).angle(&(b.matrix_a() * n))
}

fn score(fit: &WindowFit<f64>, truth: &Attitude<f64>) -> (f64, [f64; 3], f64, [f64; 3]) {
    let all = fit.determined.iter().all(|d| *d);
    let err = if all {
        fit.attitude.rotation_angle_to(truth)
    } else {
        nadir_angle(&fit.attitude, truth)
    };
    let e = [
        (fit.attitude.pitch - truth.pitch).abs(),
        wrap_pi(fit.attitude.yaw - truth.yaw).abs(),
        wrap_pi(fit.attitude.roll - truth.roll).abs(),
    ];
    let (sig, sig3) = match &fit.bound {
        Some(b) => (
            b.total_sigma_rad.to_degrees(),
            b.sigma_rad.map(|s| s.map_or(f64::NAN, f64::to_degrees)),
        ),
        None => (f64::NAN, [f64::NAN; 3]),
    };
    (err.to_degrees(), e.map(f64::to_degrees), sig, sig3)
}

/// The MEKF over the pass, initialised from the weighted snapshot of the first epoch.
fn filter_run(
    pass: &Pass,
    plates: &[Plate<f64>],
    data: &Data,
    frame: Frame,
    gyro: bool,
    snap: &WindowFit<f64>,
    mut rng: rand_xoshiro::Xoshiro256PlusPlus,
) -> FilterRun {
    let mut out = FilterRun {
        geometry: String::new(),
        trial: 0,
        inertial: frame == Frame::Inertial,
        noise: 0.0,
        sunlit: pass.sunlit,
        gyro,
        initial_error_deg: data
            .truths
            .first()
            .map_or(f64::NAN, |t| snap.attitude.rotation_angle_to(t).to_degrees()),
        initial_confident: snap.verdict.confident,
        final_error_deg: f64::NAN,
        final_sigma_deg: f64::NAN,
        nis: 0.0,
        dof: 0,
        rejected: 0,
        failed: true,
        error: String::new(),
        prior_axes: 0,
    };
    let g = GyroNoise {
        angle_random_walk_rad2_s: 1e-8,
        bias_random_walk_rad2_s3: 1e-14,
        initial_bias_sigma_rad_s: 1e-4,
    };
    let bias = Vector3::new(5e-5, -3e-5, 2e-5);
    let config = FilterConfig {
        frame,
        gyro: gyro.then_some(g),
        ..FilterConfig::default()
    };
    // The bound's rotation covariance as it is: `Mekf::new` gives an axis it leaves unobserved (yaw held in
    // shadow: rank 2) the prior `FilterConfig::unobserved_sigma_rad` (30°); 30° per axis without a bound.
    let p0 = snap
        .bound
        .map_or(Matrix3::identity() * 30f64.to_radians().powi(2), |b| {
            b.rotation_covariance_rad2
        });
    let (Some(&t0), Some(b0)) = (pass.times.first(), pass.b.first()) else {
        return out;
    };
    let mut f = match Mekf::new(&snap.attitude, &p0, t0, b0, config) {
        Ok(f) => f,
        Err(e) => {
            out.error = format!("init: {e}");
            return out;
        }
    };
    out.prior_axes = f.initial_prior_axes();
    for k in 0..pass.times.len() {
        if k > 0 {
            let (Some(&t), Some(b), Some(tp), Some(tk), Some(&tprev)) = (
                pass.times.get(k),
                pass.b.get(k),
                data.truths.get(k - 1),
                data.truths.get(k),
                pass.times.get(k - 1),
            ) else {
                return out;
            };
            let reading = gyro.then(|| {
                // True mean body rate: C_k = exp(−[ωΔt×]) C_{k−1}, C = A B.
                let bp = pass.b.get(k - 1).copied().unwrap_or_else(Matrix3::identity);
                let c = (tk.matrix_a() * b) * (tp.matrix_a() * bp).transpose();
                let dt = t - tprev;
                let w = -UnitQuaternion::from_matrix(&c).scaled_axis() / dt;
                let sd = (g.angle_random_walk_rad2_s / dt).sqrt();
                w + bias + Vector3::new(gaussian(&mut rng), gaussian(&mut rng), gaussian(&mut rng)) * sd
            });
            if let Err(e) = f.predict(t, b, reading) {
                out.error = format!("predict at epoch {k}: {e}");
                return out;
            }
        }
        let (Some(ctx), Some(m), Some(s)) = (pass.contexts.get(k), data.measured.get(k), data.sigma.get(k)) else {
            return out;
        };
        let model = PlateModel::new(ctx, plates);
        let r = match f.update(&model, m, s) {
            Ok(r) => r,
            Err(e) => {
                out.error = format!("update at epoch {k}: {e}");
                return out;
            }
        };
        out.rejected += r.sensors - r.accepted;
        if k > 0 {
            out.nis += r.nis;
            out.dof += r.accepted;
        }
    }
    if let Some(t) = data.truths.last() {
        out.final_error_deg = f.attitude().rotation_angle_to(t).to_degrees();
        out.final_sigma_deg = f.total_sigma_rad().to_degrees();
        out.failed = false;
    }
    out
}

type Job = (usize, usize, usize, usize, usize);

fn one(
    g: &Geometry,
    job: Job,
    minutes: f64,
    frame: Frame,
    noise: &NoiseModel<f64>,
    args: &WindowStudyArgs,
    with_filter: bool,
) -> Result<(Run, Vec<FilterRun>), CommandError> {
    let (step, seed) = (args.step, args.seed);
    let (gi, trial, li, fi, ni) = job;
    let plates: Vec<Plate<f64>> = cubesat6().to_vec();
    let pass = propagate(g, minutes, step)?;
    let path = [gi as u64, trial as u64, li as u64, fi as u64, ni as u64];
    let data = simulate(&pass, &plates, &g.truth, frame, noise, seed, &path)?;
    let started = std::time::Instant::now();
    let config = window_config(args);
    let fit = fit_window(&config, &pass, &plates, &data, (pass.times.len(), frame), (seed, &path))?;
    let micros = started.elapsed().as_secs_f64() * 1e6;
    let gap = true_basin_gap(&pass, &plates, &data, frame, &g.truth, fit.cost)?;
    let (error_deg, angle_error_deg, sigma_deg, angle_sigma_deg) = score(&fit, &g.truth);
    let run = Run {
        geometry: g.name.clone(),
        reference: g.reference,
        trial,
        minutes,
        inertial: frame == Frame::Inertial,
        noise: noise.relative,
        sunlit: pass.sunlit,
        epochs: pass.times.len(),
        error_deg,
        angle_error_deg,
        sigma_deg,
        angle_sigma_deg,
        confident: fit.verdict.confident,
        doubt: format!("{:?}", fit.verdict.doubt),
        candidates: fit.candidate_count,
        cost_per_dof: fit.verdict.cost_per_dof,
        micros,
        true_basin_gap: gap,
    };
    let mut filters = Vec::new();
    if with_filter {
        let snap = fit_window(&config, &pass, &plates, &data, (1, frame), (seed ^ 1, &path))?;
        for gyro in [false, true] {
            let rng = stream(
                seed ^ 0x4d45_4b46,
                &[path[0], path[1], path[2], path[3], path[4], u64::from(gyro)],
            );
            let mut f = filter_run(&pass, &plates, &data, frame, gyro, &snap, rng);
            f.geometry = g.name.clone();
            f.trial = trial;
            f.noise = noise.relative;
            filters.push(f);
        }
    }
    Ok((run, filters))
}

fn summarise(minutes: f64, inertial: bool, noise: f64, regime: &'static str, runs: &[&Run]) -> Summary {
    let err: Vec<f64> = runs.iter().map(|r| r.error_deg).collect();
    let conf: Vec<&&Run> = runs.iter().filter(|r| r.confident).collect();
    let cerr: Vec<f64> = conf.iter().map(|r| r.error_deg).collect();
    let wrong = conf
        .iter()
        .filter(|r| beyond(r.error_deg, 5.0 * r.sigma_deg) || r.error_deg > 20.0)
        .count();
    let mut eff = [f64::NAN; 3];
    for (i, slot) in eff.iter_mut().enumerate() {
        let z: Vec<f64> = conf
            .iter()
            .filter_map(|r| {
                let (e, s) = (r.angle_error_deg.get(i)?, r.angle_sigma_deg.get(i)?);
                (s.is_finite() && *s > 0.0).then_some((e / s).powi(2))
            })
            .collect();
        if !z.is_empty() {
            *slot = (z.iter().sum::<f64>() / z.len() as f64).sqrt();
        }
    }
    let sig: Vec<f64> = conf.iter().map(|r| r.sigma_deg).collect();
    Summary {
        minutes,
        inertial,
        noise,
        regime,
        runs: runs.len(),
        p50: quantile(&err, 0.5),
        p95: quantile(&err, 0.95),
        confident: conf.len(),
        p50_confident: quantile(&cerr, 0.5),
        p95_confident: quantile(&cerr, 0.95),
        confident_wrong: wrong,
        rival: runs.iter().filter(|r| r.doubt == "Rival").count(),
        efficiency: eff,
        sigma_p50: quantile(&sig, 0.5),
    }
}

/// `true` when `x` exceeds `limit` or either is NaN (a missing σ counts against the result).
fn beyond(x: f64, limit: f64) -> bool {
    !matches!(
        x.partial_cmp(&limit),
        Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
    )
}

fn pct(n: usize, d: usize) -> String {
    if d == 0 {
        "—".into()
    } else {
        format!("{:.1} %", 100.0 * n as f64 / d as f64)
    }
}

fn markdown(
    args: &WindowStudyArgs,
    summaries: &[Summary],
    filters: &[FilterRun],
    cases: usize,
    geometries: usize,
    trials: usize,
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{cases} reference cases × {trials} noise trials + {geometries} random LEO geometries (first epoch sunlit), seed {}, step {} s, noise floor σ₀ = {} W/m². Error = rotation angle at the reference epoch (°); confident-wrong = confident and error > 5 × predicted 1σ or > 20°; efficiency = √mean((e/σ)²) per angle (ϑ/ψ/γ) over confident results.",
        args.seed, args.step, args.floor
    );
    let _ = writeln!(s);
    let _ = writeln!(s, "| window | frame | noise | regime | runs | p50 ° | p95 ° | confident | p50 conf ° | p95 conf ° | confident-wrong | not confident | rival | efficiency ϑ/ψ/γ | σ p50 ° |");
    let _ = writeln!(
        s,
        "|---:|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|"
    );
    for m in summaries.iter().filter(|m| m.runs > 0) {
        let window = if m.minutes == 0.0 {
            "snapshot".to_string()
        } else {
            format!("{} min", m.minutes)
        };
        let _ = writeln!(
            s,
            "| {window} | {} | {} % | {} | {} | {} | {} | {} | {} | {} | {} ({}) | {} | {} | {} / {} / {} | {} |",
            if m.inertial { "inertial" } else { "orbital" },
            m.noise * 100.0,
            m.regime,
            m.runs,
            cell(Some(m.p50), 2),
            cell(Some(m.p95), 2),
            pct(m.confident, m.runs),
            cell(Some(m.p50_confident), 2),
            cell(Some(m.p95_confident), 2),
            pct(m.confident_wrong, m.confident),
            m.confident_wrong,
            pct(m.runs - m.confident, m.runs),
            pct(m.rival, m.runs),
            cell(Some(m.efficiency[0]), 2),
            cell(Some(m.efficiency[1]), 2),
            cell(Some(m.efficiency[2]), 2),
            cell(Some(m.sigma_p50), 3),
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "MEKF over the 20-minute windows, initialised from the first epoch's weighted snapshot (NIS/dof excludes the first update; > 5σ: final error beyond 5 × the filter's own total 1σ).");
    let _ = writeln!(s);
    let _ = writeln!(s, "| frame | noise | gyro | regime | runs | final p50 ° | final p95 ° | > 5σ | NIS/dof | init wrong basin (> 20°) | confident init | final p95 ° (confident init) | > 5σ (confident init) |");
    let _ = writeln!(s, "|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut noises: Vec<f64> = filters.iter().map(|f| f.noise).collect();
    noises.sort_by(f64::total_cmp);
    noises.dedup();
    for inertial in [true, false] {
        for &d in &noises {
            for gyro in [false, true] {
                for (regime, lit) in [("sunlit", true), ("shadow-touching", false)] {
                    let sel: Vec<&FilterRun> = filters
                        .iter()
                        .filter(|f| {
                            f.inertial == inertial && f.noise == d && f.gyro == gyro && f.sunlit == lit && !f.failed
                        })
                        .collect();
                    if sel.is_empty() {
                        continue;
                    }
                    let fe: Vec<f64> = sel.iter().map(|f| f.final_error_deg).collect();
                    let out5 = sel
                        .iter()
                        .filter(|f| beyond(f.final_error_deg, 5.0 * f.final_sigma_deg))
                        .count();
                    let (nis, dof) = sel.iter().fold((0.0, 0usize), |(a, b), f| (a + f.nis, b + f.dof));
                    let init_wrong = sel.iter().filter(|f| f.initial_error_deg > 20.0).count();
                    let ci: Vec<&&FilterRun> = sel.iter().filter(|f| f.initial_confident).collect();
                    let cfe: Vec<f64> = ci.iter().map(|f| f.final_error_deg).collect();
                    let c5 = ci
                        .iter()
                        .filter(|f| beyond(f.final_error_deg, 5.0 * f.final_sigma_deg))
                        .count();
                    let _ = writeln!(
                        s,
                        "| {} | {} % | {} | {regime} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                        if inertial { "inertial" } else { "orbital" },
                        d * 100.0,
                        if gyro { "yes" } else { "no" },
                        sel.len(),
                        cell(Some(quantile(&fe, 0.5)), 2),
                        cell(Some(quantile(&fe, 0.95)), 2),
                        pct(out5, sel.len()),
                        cell(Some(nis / dof.max(1) as f64), 2),
                        pct(init_wrong, sel.len()),
                        ci.len(),
                        cell(Some(quantile(&cfe, 0.95)), 2),
                        pct(c5, ci.len()),
                    );
                }
            }
        }
    }
    let failed = filters.iter().filter(|f| f.failed).count();
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "Filter runs that stopped on an error: {failed} of {}.",
        filters.len()
    );
    s
}

fn summary_csv(summaries: &[Summary]) -> String {
    let mut s = String::from("minutes,frame,noise,regime,runs,p50_deg,p95_deg,confident,p50_confident_deg,p95_confident_deg,confident_wrong,rival,eff_pitch,eff_yaw,eff_roll,sigma_p50_deg\n");
    for m in summaries {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            m.minutes,
            if m.inertial { "inertial" } else { "orbital" },
            m.noise,
            m.regime,
            m.runs,
            m.p50,
            m.p95,
            m.confident,
            m.p50_confident,
            m.p95_confident,
            m.confident_wrong,
            m.rival,
            m.efficiency[0],
            m.efficiency[1],
            m.efficiency[2],
            m.sigma_p50
        );
    }
    s
}

fn runs_csv(runs: &[Run]) -> String {
    let mut s = String::from("geometry,reference,trial,minutes,frame,noise,sunlit,epochs,error_deg,err_pitch_deg,err_yaw_deg,err_roll_deg,sigma_deg,sigma_pitch_deg,sigma_yaw_deg,sigma_roll_deg,confident,doubt,candidates,cost_per_dof,micros,true_basin_gap\n");
    for r in runs {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.0},{}",
            r.geometry,
            u8::from(r.reference),
            r.trial,
            r.minutes,
            if r.inertial { "inertial" } else { "orbital" },
            r.noise,
            u8::from(r.sunlit),
            r.epochs,
            r.error_deg,
            r.angle_error_deg[0],
            r.angle_error_deg[1],
            r.angle_error_deg[2],
            r.sigma_deg,
            r.angle_sigma_deg[0],
            r.angle_sigma_deg[1],
            r.angle_sigma_deg[2],
            u8::from(r.confident),
            r.doubt,
            r.candidates,
            r.cost_per_dof,
            r.micros,
            r.true_basin_gap
        );
    }
    s
}

fn filters_csv(filters: &[FilterRun]) -> String {
    let mut s = String::from(
        "geometry,trial,frame,noise,sunlit,gyro,initial_confident,initial_error_deg,final_error_deg,final_sigma_deg,nis,dof,rejected,failed,error,prior_axes\n",
    );
    for f in filters {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},\"{}\",{}",
            f.geometry,
            f.trial,
            if f.inertial { "inertial" } else { "orbital" },
            f.noise,
            u8::from(f.sunlit),
            u8::from(f.gyro),
            u8::from(f.initial_confident),
            f.initial_error_deg,
            f.final_error_deg,
            f.final_sigma_deg,
            f.nis,
            f.dof,
            f.rejected,
            u8::from(f.failed),
            f.error.replace('"', "'"),
            f.prior_axes
        );
    }
    s
}

/// The campaign's results.
#[derive(Debug, Clone)]
pub struct Report {
    /// The arguments actually used.
    pub args: WindowStudyArgs,
    /// Reference cases loaded.
    pub cases: usize,
    /// Every window run.
    pub runs: Vec<Run>,
    /// Every MEKF run.
    pub filters: Vec<FilterRun>,
    /// Per configuration.
    pub summaries: Vec<Summary>,
}

/// Runs the campaign (after `--small` is applied) without writing anything.
pub fn campaign(args: &WindowStudyArgs) -> Result<Report, CommandError> {
    let mut a = args.clone();
    if a.small {
        a.case_trials = 2;
        a.geometries = 4;
        a.minutes = vec![0.0, 5.0];
        a.noise = vec![0.03];
    }
    if let Some(lr) = a.min_lr {
        if !(lr > 0.0 && lr < 1.0) {
            return Err(CommandError(format!("--min-lr {lr} must be in (0, 1)")));
        }
    }
    if !(a.step.is_finite() && a.step > 0.0) {
        return Err(CommandError(format!("--step {} must be > 0", a.step)));
    }
    if let Some(bad) = a
        .minutes
        .iter()
        .find(|m| !(m.is_finite() && **m >= 0.0 && (**m * 60.0 / a.step).round() + 1.0 <= 64.0))
    {
        return Err(CommandError(format!(
            "--minutes {bad}: must be ≥ 0 and give at most 64 epochs at --step {}",
            a.step
        )));
    }
    let noise_models: Vec<NoiseModel<f64>> = a
        .noise
        .iter()
        .map(|&d| NoiseModel::new(d, a.floor).map_err(cmd))
        .collect::<Result<_, _>>()?;
    let mut geos = geometry_cases(&a.cases)?;
    let cases = geos.len();
    let mut rng = stream(a.seed, &[u64::MAX]);
    for i in 0..a.geometries {
        let r = draw(&mut rng, true);
        let [hp, ha, raan, inc, argp, u] = r.elements_km_deg;
        geos.push(Geometry {
            name: format!("leo-{i}"),
            reference: false,
            elements: [hp, ha, raan, inc, argp],
            start: Start::ArgLatitudeDeg(u),
            days: r.days,
            truth: r.truth,
        });
    }
    let mut jobs: Vec<Job> = Vec::new();
    for (gi, g) in geos.iter().enumerate() {
        let trials = if g.reference { a.case_trials } else { 1 };
        for t in 0..trials {
            for li in 0..a.minutes.len() {
                for fi in 0..2 {
                    for ni in 0..a.noise.len() {
                        jobs.push((gi, t, li, fi, ni));
                    }
                }
            }
        }
    }
    let longest = a.minutes.iter().copied().fold(0.0, f64::max);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads)
        .build()
        .map_err(|e| CommandError(format!("thread pool: {e}")))?;
    let bar = if a.no_progress {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(Some(jobs.len() as u64), ProgressDrawTarget::stderr())
    };
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} windows, {elapsed} elapsed, eta {eta}") {
        bar.set_style(style);
    }
    let results: Result<Vec<(Run, Vec<FilterRun>)>, CommandError> = pool.install(|| {
        jobs.par_iter()
            .map(|&job| {
                let (gi, _, li, fi, ni) = job;
                let g = geos.get(gi).ok_or_else(|| CommandError("geometry index".into()))?;
                let minutes = a.minutes.get(li).copied().unwrap_or(0.0);
                let frame = if fi == 0 { Frame::Inertial } else { Frame::Orbital };
                let noise = noise_models.get(ni).ok_or_else(|| CommandError("noise index".into()))?;
                let r = one(g, job, minutes, frame, noise, &a, minutes == longest && minutes >= 20.0);
                bar.inc(1);
                r.map_err(|e| {
                    CommandError(format!(
                        "{} ({minutes} min, {frame:?}, δ = {}): {e}",
                        g.name, noise.relative
                    ))
                })
            })
            .collect()
    });
    bar.finish_and_clear();
    let results = results?;
    let runs: Vec<Run> = results.iter().map(|(r, _)| r.clone()).collect();
    let filters: Vec<FilterRun> = results.into_iter().flat_map(|(_, f)| f).collect();
    let mut summaries = Vec::new();
    for &m in &a.minutes {
        for inertial in [true, false] {
            for &d in &a.noise {
                for (regime, lit) in [("sunlit", Some(true)), ("shadow-touching", Some(false)), ("all", None)] {
                    let sel: Vec<&Run> = runs
                        .iter()
                        .filter(|r| {
                            r.minutes == m
                                && r.inertial == inertial
                                && r.noise == d
                                && lit.is_none_or(|l| r.sunlit == l)
                        })
                        .collect();
                    summaries.push(summarise(m, inertial, d, regime, &sel));
                }
            }
        }
    }
    Ok(Report {
        args: a,
        cases,
        runs,
        filters,
        summaries,
    })
}

/// Runs the study and writes `window-study.{md,csv}`, `window-study-runs.csv` and `window-study-mekf.csv` under
/// `--output`.
pub fn run(args: &WindowStudyArgs) -> Result<(), CommandError> {
    let r = campaign(args)?;
    let (a, summaries, filters, cases) = (&r.args, &r.summaries, &r.filters, r.cases);
    let md = markdown(a, summaries, filters, cases, a.geometries, a.case_trials);
    let dir = &a.output;
    write_text(&dir.join("window-study.md"), &md)?;
    write_text(&dir.join("window-study.csv"), &summary_csv(summaries))?;
    write_text(&dir.join("window-study-runs.csv"), &runs_csv(&r.runs))?;
    write_text(&dir.join("window-study-mekf.csv"), &filters_csv(filters))?;
    println!("{md}");
    Ok(())
}
