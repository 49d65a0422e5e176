//! The context the caller's storage holds, and the safe Rust behind each C call.

use crate::status::thermatt_status as S;
use crate::types::*;
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use thermatt::attitude::{
    self, AttitudeError, Doubt, Loss, NoiseModel, PlateModel, Problem, RestartConfig, StopReason,
};
use thermatt::epoch::{EpochError, EpochGeometry};
use thermatt::flux::{AlbedoModel, EpochContext, FluxEnvironment, FluxError, Plate};

/// Quadrature-table capacity of the epoch context: none on the Cortex-M4F (the compact context keeps ≈ 6 KB off
/// the stack; only the dissertation's albedo model is available there), the full rule on the host.
#[cfg(target_os = "none")]
const QUADRATURE_NODES: usize = 0;
#[cfg(not(target_os = "none"))]
const QUADRATURE_NODES: usize = thermatt::flux::quadrature::NODES;
use thermatt::nalgebra::{convert, Vector3};
use thermatt::orbit::{KeplerOrbit, OrbitElements, OrbitError, OrbitState, TleOrbit};
use thermatt::planet::{Planet, SOLAR_CONSTANT_DISSERTATION_W_M2};
use thermatt::sun::{FluxDistance, SunModel};
use thermatt::time::UtcEpoch;

/// The computation precision: f32 on the Cortex-M4F (single-precision FPU), f64 on the host.
#[cfg(target_os = "none")]
pub type Real = f32;
/// The computation precision: f32 on the Cortex-M4F (single-precision FPU), f64 on the host.
#[cfg(not(target_os = "none"))]
pub type Real = f64;

/// Marks an initialised context.
pub(crate) const MAGIC: u32 = 0x7468_6d74; // "thmt"

// No heap: the larger variant is stored inline on purpose (the context lives in caller storage).
#[allow(clippy::large_enum_variant)]
#[derive(Clone)]
enum Orbit {
    Kepler(KeplerOrbit),
    Tle(TleOrbit),
}

#[derive(Clone, Copy)]
enum Position {
    ArgLatitude(f64),
    TimeSinceNode(f64),
}

/// Everything a context holds. Lives in the caller's storage; never moved after `init`.
pub struct Context {
    magic: u32,
    orbit: Option<Orbit>,
    position: Option<Position>,
    sun: Option<SunModel>,
    utc: Option<UtcEpoch>,
    plates: [Plate<Real>; THERMATT_MAX_SENSORS],
    plate_count: usize,
    measured: [Real; THERMATT_MAX_SENSORS],
    measured_count: usize,
    result: Option<thermatt_result>,
    noise: Option<NoiseModel<Real>>,
    loss: Loss<Real>,
}

fn orbit_status(e: OrbitError) -> S {
    match e {
        OrbitError::NonFinite { .. } => S::NonFinite,
        OrbitError::TleParse { .. }
        | OrbitError::TleEpoch { .. }
        | OrbitError::TleElements { .. }
        | OrbitError::TlePropagation { .. }
        | OrbitError::TleTooFarFromEpoch { .. }
        | OrbitError::TleInsidePlanet { .. }
        | OrbitError::TleDegenerateState { .. }
        | OrbitError::TleRequiresEarth { .. } => S::BadTle,
        _ => S::BadOrbit,
    }
}

fn finite(values: &[f64]) -> Result<(), S> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(S::NonFinite)
    }
}

impl Context {
    /// A fresh context: nothing set.
    pub fn new() -> Self {
        let placeholder = thermatt::flux::cubesat6::<Real>()[0];
        Context {
            magic: MAGIC,
            orbit: None,
            position: None,
            sun: None,
            utc: None,
            plates: [placeholder; THERMATT_MAX_SENSORS],
            plate_count: 0,
            measured: [0.0; THERMATT_MAX_SENSORS],
            measured_count: 0,
            result: None,
            noise: None,
            loss: Loss::LeastSquares,
        }
    }

    /// The noise model and loss of the weighted fit. `relative` = `floor_w_m2` = 0 with least squares returns to
    /// the unweighted fit. `loss_param` 0 takes the loss's 95 %-efficiency default.
    ///
    /// Errors: `NON_FINITE` for NaN/infinite numbers; `OUT_OF_RANGE` for a negative relative part, a floor ≤ 0
    /// (unless both are 0), a negative loss parameter, or a robust loss without a noise model; `UNKNOWN_VALUE` for
    /// an unknown loss kind.
    pub fn set_noise_model(
        &mut self,
        relative: f64,
        floor_w_m2: f64,
        loss_kind: u32,
        loss_param: f64,
    ) -> Result<(), S> {
        finite(&[relative, floor_w_m2, loss_param])?;
        if loss_param < 0.0 {
            return Err(S::OutOfRange);
        }
        let p: Real = convert(loss_param);
        let loss = match loss_kind {
            0 => Loss::LeastSquares,
            1 if loss_param == 0.0 => Loss::huber(),
            1 => Loss::Huber { k: p },
            2 if loss_param == 0.0 => Loss::cauchy(),
            2 => Loss::Cauchy { c: p },
            _ => return Err(S::UnknownValue),
        };
        loss.validate().map_err(|_| S::OutOfRange)?;
        let noise = if relative == 0.0 && floor_w_m2 == 0.0 {
            if loss != Loss::LeastSquares {
                return Err(S::OutOfRange);
            }
            None
        } else {
            Some(NoiseModel::new(convert(relative), convert(floor_w_m2)).map_err(|_| S::OutOfRange)?)
        };
        self.noise = noise;
        self.loss = loss;
        self.result = None;
        Ok(())
    }

    /// `true` if the magic number is intact.
    pub fn is_initialised(&self) -> bool {
        self.magic == MAGIC
    }

    /// Sets a Keplerian orbit.
    pub fn set_orbit_kepler(&mut self, k: &thermatt_kepler) -> Result<(), S> {
        finite(&[
            k.perigee_altitude_km,
            k.apogee_altitude_km,
            k.raan_deg,
            k.inclination_deg,
            k.arg_perigee_deg,
        ])?;
        let el = OrbitElements::from_km_deg(
            k.perigee_altitude_km,
            k.apogee_altitude_km,
            k.raan_deg,
            k.inclination_deg,
            k.arg_perigee_deg,
        );
        let orbit = KeplerOrbit::new(el, &Planet::Earth.constants()).map_err(orbit_status)?;
        self.orbit = Some(Orbit::Kepler(orbit));
        self.result = None;
        Ok(())
    }

    /// Sets a TLE orbit.
    pub fn set_orbit_tle(&mut self, line1: &[u8], line2: &[u8]) -> Result<(), S> {
        let tle = TleOrbit::from_lines(line1, line2).map_err(orbit_status)?;
        self.orbit = Some(Orbit::Tle(tle));
        self.result = None;
        Ok(())
    }

    /// Sets the position by argument of latitude (deg).
    pub fn set_arg_latitude(&mut self, u_deg: f64) -> Result<(), S> {
        finite(&[u_deg])?;
        self.position = Some(Position::ArgLatitude(u_deg.to_radians()));
        self.result = None;
        Ok(())
    }

    /// Sets the position by time since the ascending node (s).
    pub fn set_time_since_node(&mut self, t_s: f64) -> Result<(), S> {
        finite(&[t_s])?;
        self.position = Some(Position::TimeSinceNode(t_s));
        self.result = None;
        Ok(())
    }

    /// The dissertation's Sun model.
    pub fn set_sun_equinox(&mut self, days: f64) -> Result<(), S> {
        finite(&[days])?;
        self.sun = Some(SunModel::Equinox {
            days_since_vernal_equinox: days,
        });
        self.utc = None;
        self.result = None;
        Ok(())
    }

    /// A UTC epoch: the dated Sun model, and the position of a TLE orbit.
    pub fn set_utc(&mut self, iso: &str) -> Result<(), S> {
        let epoch = UtcEpoch::parse_iso8601(iso).map_err(|_| S::BadTime)?;
        let sun = SunModel::Dated {
            jd_tt: epoch.julian_date_tt(),
        };
        sun.geometry(Planet::Earth).map_err(|_| S::BadTime)?;
        self.sun = Some(sun);
        self.utc = Some(epoch);
        self.result = None;
        Ok(())
    }

    /// Sets the sensors.
    pub fn set_sensors(&mut self, sensors: &[thermatt_sensor]) -> Result<(), S> {
        if sensors.is_empty() || sensors.len() > THERMATT_MAX_SENSORS {
            return Err(S::WrongSensorCount);
        }
        let mut plates = self.plates;
        for (slot, s) in plates.iter_mut().zip(sensors) {
            finite(&[
                s.normal_body[0],
                s.normal_body[1],
                s.normal_body[2],
                s.absorptivity,
                s.emissivity,
            ])?;
            let n = Vector3::new(
                convert(s.normal_body[0]),
                convert(s.normal_body[1]),
                convert(s.normal_body[2]),
            );
            // A zero normal and a coating outside [0, 1] are both range errors at this boundary.
            *slot =
                Plate::new(n, convert(s.absorptivity), convert(s.emissivity)).map_err(|_: FluxError| S::OutOfRange)?;
        }
        self.plates = plates;
        self.plate_count = sensors.len();
        self.measured_count = 0;
        self.result = None;
        Ok(())
    }

    /// Sets a preset sensor set.
    pub fn set_preset(&mut self, preset: u32) -> Result<(), S> {
        match preset {
            p if p == thermatt_preset::Cubesat6 as u32 => {
                for (slot, p) in self.plates.iter_mut().zip(thermatt::flux::cubesat6::<Real>()) {
                    *slot = p;
                }
                self.plate_count = 6;
            }
            _ => return Err(S::UnknownValue),
        }
        self.measured_count = 0;
        self.result = None;
        Ok(())
    }

    /// Stores measured absorbed fluxes (W/m²), one per sensor.
    pub fn push_fluxes(&mut self, fluxes: &[f64]) -> Result<(), S> {
        if self.plate_count == 0 {
            return Err(S::WrongOrder);
        }
        if fluxes.len() != self.plate_count {
            return Err(S::WrongSensorCount);
        }
        finite(fluxes)?;
        if fluxes.iter().any(|&q| q < 0.0) {
            return Err(S::NegativeFlux);
        }
        for (slot, &q) in self.measured.iter_mut().zip(fluxes) {
            *slot = convert(q);
        }
        self.measured_count = fluxes.len();
        self.result = None;
        Ok(())
    }

    fn orbit_state(&self) -> Result<OrbitState, S> {
        match (&self.orbit, self.position, self.utc) {
            (Some(Orbit::Kepler(k)), Some(Position::ArgLatitude(u)), _) => k.state_at_arg_latitude(u),
            (Some(Orbit::Kepler(k)), Some(Position::TimeSinceNode(t)), _) => k.state_at_time_since_node(t),
            (Some(Orbit::Tle(t)), _, Some(epoch)) => t.state_at(&epoch),
            _ => return Err(S::WrongOrder),
        }
        .map_err(orbit_status)
    }

    /// Builds the epoch context.
    fn epoch_context(&self, albedo: AlbedoModel) -> Result<(EpochGeometry, EpochContext<Real, QUADRATURE_NODES>), S> {
        let orbit = self.orbit_state()?;
        let sun_model = self.sun.ok_or(S::WrongOrder)?;
        let sun = sun_model.geometry(Planet::Earth).map_err(|_| S::BadTime)?;
        let distance = match sun_model {
            SunModel::Equinox { .. } => FluxDistance::Mean,
            SunModel::Dated { .. } => FluxDistance::Instantaneous,
        };
        let g = EpochGeometry::new(Planet::Earth, &orbit, &sun, SOLAR_CONSTANT_DISSERTATION_W_M2, distance).map_err(
            |e| match e {
                EpochError::Shadow(_) => S::BadGeometry,
                EpochError::Sun(_) => S::BadTime,
            },
        )?;
        let env = FluxEnvironment::for_planet(&g.planet_constants, g.solar_flux_w_m2).with_albedo_model(albedo);
        let ctx = EpochContext::new(&env, &g.b_matrix, &g.sun_eq, g.radius_m).map_err(|e| match e {
            FluxError::QuadratureUnavailable { .. } => S::UnknownValue,
            _ => S::BadGeometry,
        })?;
        Ok((g, ctx))
    }

    /// Solves the dissertation's problem from the stored fluxes; stores and returns the result.
    pub fn solve(&mut self, options: &thermatt_solve_options) -> Result<(), S> {
        if self.plate_count == 0 || self.measured_count != self.plate_count {
            return Err(S::WrongOrder);
        }
        let albedo = match options.albedo_model {
            0 => AlbedoModel::Dissertation,
            1 => AlbedoModel::Quadrature,
            _ => return Err(S::UnknownValue),
        };
        let (geometry, ctx) = self.epoch_context(albedo)?;
        let plates = self.plates.get(..self.plate_count).ok_or(S::WrongSensorCount)?;
        let measured = self.measured.get(..self.measured_count).ok_or(S::WrongSensorCount)?;
        let model = PlateModel::new(&ctx, plates);
        let problem = Problem::new(&model, measured).map_err(attitude_status)?;
        let cfg = RestartConfig::<Real> {
            restarts: options.restarts as usize,
            noise: self.noise,
            loss: self.loss,
            ..RestartConfig::default()
        };
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(options.seed);
        let sol = attitude::solve(&problem, &cfg, &[], &mut rng).map_err(attitude_status)?;
        let ev = problem.evaluate(&sol.attitude).map_err(attitude_status)?;
        let f = real_to_f64;
        let [p, y, r] = sol.attitude.to_degrees();
        let q = sol.quaternion;
        let residuals = residuals_c(ev.residual.get(..ev.count).unwrap_or(&[]));
        let (candidates, count) = candidates_c(sol.candidates());
        let result = thermatt_result {
            pitch_deg: f(p),
            yaw_deg: f(y),
            roll_deg: f(r),
            quaternion_wxyz: [f(q.w), f(q.i), f(q.j), f(q.k)],
            cost_w2_m4: f(sol.cost),
            residuals_w_m2: residuals,
            sensor_count: self.plate_count as u32,
            sensor_mask: (1u32 << self.plate_count) - 1,
            yaw_observable: sol.determined[1],
            planet_negligible: sol.observability.planet_negligible,
            ambiguous: sol.ambiguous,
            in_shadow: geometry.in_shadow,
            stop_reason: stop_reason(sol.best_descent.stop),
            iterations: u32::try_from(sol.iterations).unwrap_or(u32::MAX),
            restarts: u32::try_from(sol.restarts).unwrap_or(u32::MAX),
            candidate_count: count,
            candidates,
            exclusions: [0; THERMATT_MAX_SENSORS],
            t_s: 0.0,
            data_age_s: 0.0,
            warm_start: false,
            confidence: confidence_c(&sol),
        };
        if !result_is_finite(&result) {
            return Err(S::SolverFailed);
        }
        self.result = Some(result);
        Ok(())
    }

    /// The epoch provider for the temperature pipeline: the orbit with the current position as estimator time 0,
    /// and the Sun model at that time.
    pub fn provider(&self) -> Result<thermatt::estimator::EpochProvider, S> {
        use thermatt::estimator::{EpochProvider, OrbitSource, SunSource};
        let orbit = match (&self.orbit, self.position, self.utc) {
            (Some(Orbit::Kepler(k)), Some(Position::ArgLatitude(u)), _) => OrbitSource::Kepler {
                orbit: *k,
                time_since_node_at_zero_s: k.time_since_node_at_arg_latitude(u).map_err(orbit_status)?,
            },
            (Some(Orbit::Kepler(k)), Some(Position::TimeSinceNode(t)), _) => OrbitSource::Kepler {
                orbit: *k,
                time_since_node_at_zero_s: t,
            },
            (Some(Orbit::Tle(t)), _, Some(epoch)) => OrbitSource::Tle {
                orbit: t.clone(),
                epoch_at_zero: epoch,
            },
            _ => return Err(S::WrongOrder),
        };
        let (sun, flux_distance) = match (self.sun, self.utc) {
            (
                Some(SunModel::Equinox {
                    days_since_vernal_equinox,
                }),
                _,
            ) => (
                SunSource::Equinox {
                    days_since_vernal_equinox_at_zero: days_since_vernal_equinox,
                },
                FluxDistance::Mean,
            ),
            (Some(SunModel::Dated { .. }), Some(epoch)) => {
                (SunSource::Dated { epoch_at_zero: epoch }, FluxDistance::Instantaneous)
            }
            _ => return Err(S::WrongOrder),
        };
        Ok(EpochProvider {
            planet: Planet::Earth,
            orbit,
            sun,
            solar_constant_w_m2: SOLAR_CONSTANT_DISSERTATION_W_M2,
            flux_distance,
            albedo_model: AlbedoModel::Dissertation,
        })
    }

    /// The last result.
    pub fn result(&self) -> Option<&thermatt_result> {
        self.result.as_ref()
    }
}

impl Default for Context {
    fn default() -> Self {
        Self::new()
    }
}

/// Residuals (W/m²) in the C result's fixed array; entries past `values.len()` are 0.
pub(crate) fn residuals_c(values: &[Real]) -> [f64; THERMATT_MAX_SENSORS] {
    let mut out = [0.0; THERMATT_MAX_SENSORS];
    for (slot, &v) in out.iter_mut().zip(values) {
        *slot = real_to_f64(v);
    }
    out
}

/// Distinct minima in the C result's fixed array, and how many are valid.
pub(crate) fn candidates_c<'c>(
    candidates: impl Iterator<Item = &'c thermatt::attitude::Candidate<Real>>,
) -> ([thermatt_candidate; THERMATT_MAX_CANDIDATES], u32) {
    let empty = thermatt_candidate {
        pitch_deg: 0.0,
        yaw_deg: 0.0,
        roll_deg: 0.0,
        cost_w2_m4: 0.0,
    };
    let mut out = [empty; THERMATT_MAX_CANDIDATES];
    let mut count = 0u32;
    for (slot, c) in out.iter_mut().zip(candidates) {
        let [p, y, r] = c.attitude.to_degrees();
        *slot = thermatt_candidate {
            pitch_deg: real_to_f64(p),
            yaw_deg: real_to_f64(y),
            roll_deg: real_to_f64(r),
            cost_w2_m4: real_to_f64(c.cost),
        };
        count += 1;
    }
    (out, count)
}

/// The computation precision widened to the interface's `double`.
#[allow(clippy::useless_conversion)] // Real is f32 on the thumb target
pub(crate) fn real_to_f64(x: Real) -> f64 {
    f64::from(x)
}

/// The C code of a descent's stop reason.
pub fn stop_reason(stop: StopReason) -> thermatt_stop_reason {
    match stop {
        StopReason::GradientSmall => thermatt_stop_reason::GradientSmall,
        StopReason::AnglesStuck => thermatt_stop_reason::AnglesStuck,
        StopReason::MaxIterations => thermatt_stop_reason::MaxIterations,
        StopReason::Singular => thermatt_stop_reason::Singular,
        StopReason::Abandoned => thermatt_stop_reason::Abandoned,
    }
}

fn result_is_finite(r: &thermatt_result) -> bool {
    let scalars = [r.pitch_deg, r.yaw_deg, r.roll_deg, r.cost_w2_m4];
    let c = &r.confidence;
    let conf = [
        c.total_sigma_deg,
        c.condition,
        c.weak_sigma_deg,
        c.cost_per_dof,
        c.sigma_hat_w_m2,
    ];
    scalars
        .iter()
        .chain(&r.quaternion_wxyz)
        .chain(&r.residuals_w_m2)
        .chain(&conf)
        .chain(&c.sigma_deg)
        .chain(&c.weak_axis_body)
        .chain(&c.weighted_costs)
        .chain(&c.likelihood_ratios)
        .all(|v| v.is_finite())
}

/// The C form of a solution's bound and verdict. Non-finite values (none are expected: the library never
/// reports NaN) become 0, and `cost_per_dof` is capped at `f64::MAX`.
pub(crate) fn confidence_c(sol: &attitude::Solution<Real>) -> thermatt_confidence {
    confidence_parts(
        &sol.verdict,
        sol.bound.as_ref(),
        sol.weighted,
        sol.sigma_hat_w_m2,
        sol.candidates(),
    )
}

/// The C form of a verdict, its bound and the candidates' weighted costs and likelihood ratios (shared by the flux
/// solve and the temperature pipeline).
pub(crate) fn confidence_parts<'a>(
    v: &attitude::Verdict<Real>,
    bound: Option<&attitude::Bound<Real>>,
    weighted: bool,
    sigma_hat_w_m2: Option<Real>,
    candidates: impl Iterator<Item = &'a attitude::Candidate<Real>>,
) -> thermatt_confidence {
    let f = |x: Real| {
        let v = real_to_f64(x);
        if v.is_finite() {
            v
        } else {
            0.0
        }
    };
    let deg = |x: Real| f(x).to_degrees();
    let mut out = thermatt_confidence {
        assessed: true,
        confident: v.confident,
        weighted,
        doubt: match v.doubt {
            Doubt::None => thermatt_doubt::None,
            Doubt::NoBound => thermatt_doubt::NoBound,
            Doubt::PoorFit => thermatt_doubt::PoorFit,
            Doubt::Rival => thermatt_doubt::Rival,
            Doubt::Imprecise => thermatt_doubt::Imprecise,
        } as u32,
        plausible_rivals: u32::try_from(v.plausible_rivals).unwrap_or(u32::MAX),
        cost_per_dof: {
            let c = real_to_f64(v.cost_per_dof);
            if c.is_finite() {
                c
            } else {
                f64::MAX
            }
        },
        sigma_hat_w_m2: sigma_hat_w_m2.map_or(0.0, f),
        ..thermatt_confidence::NONE
    };
    if let Some(b) = bound {
        out.has_bound = true;
        out.sigma_deg = b.sigma_rad.map(|s| s.map_or(0.0, deg));
        out.total_sigma_deg = deg(b.total_sigma_rad);
        out.condition = f(b.condition);
        out.weak_axis_body = [f(b.weak_axis_body.x), f(b.weak_axis_body.y), f(b.weak_axis_body.z)];
        out.weak_sigma_deg = deg(b.weak_sigma_rad);
    }
    for ((w, l), c) in out
        .weighted_costs
        .iter_mut()
        .zip(out.likelihood_ratios.iter_mut())
        .zip(candidates)
    {
        *w = f(c.weighted_cost);
        *l = f(c.likelihood_ratio);
    }
    out
}

fn attitude_status(e: AttitudeError) -> S {
    match e {
        AttitudeError::TooFewSensors { .. }
        | AttitudeError::TooManySensors { .. }
        | AttitudeError::MeasurementCount { .. } => S::WrongSensorCount,
        AttitudeError::NonFiniteFlux { .. } => S::NonFinite,
        AttitudeError::NegativeFlux { .. } => S::NegativeFlux,
        AttitudeError::NormalsDoNotSpan { .. } => S::SensorsDoNotSpan,
        _ => S::SolverFailed,
    }
}
