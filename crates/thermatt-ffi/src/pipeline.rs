//! The temperature pipeline: timestamped thermocouple temperatures → online inverse heat conduction → attitude,
//! through the core's `estimator::Estimator`.

use crate::context::{candidates_c, real_to_f64, residuals_c, Context, Real};
use crate::status::thermatt_status as S;
use crate::types::*;
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use thermatt::estimator::{Estimate, Estimator, EstimatorConfig, EstimatorError, Exclusion};
use thermatt::ihcp::BeckConfig;
use thermatt::nalgebra::{convert, Vector3};
use thermatt::sensor::{drtp1, drtp2};

/// Marks an initialised pipeline.
pub(crate) const MAGIC: u32 = 0x7468_7070; // "thpp"

/// °C → K.
const ZERO_CELSIUS_K: f64 = 273.15;

/// A pipeline living in caller storage.
pub struct Pipeline {
    magic: u32,
    estimator: Estimator<Real, Xoshiro256PlusPlus>,
    result: Option<thermatt_result>,
}

fn estimator_status(e: EstimatorError) -> S {
    match e {
        EstimatorError::TooManyChannels { .. }
        | EstimatorError::NoSuchChannel { .. }
        | EstimatorError::SampleCount { .. } => S::WrongSensorCount,
        EstimatorError::NonFiniteTime { .. } => S::NonFinite,
        EstimatorError::NoEstimates => S::NotReady,
        EstimatorError::NotEnoughSensors { .. } => S::NotEnoughSensors,
        EstimatorError::Orbit(_) => S::BadOrbit,
        EstimatorError::Sun(_) => S::BadTime,
        EstimatorError::Epoch(_) => S::BadGeometry,
        EstimatorError::Flux(_) | EstimatorError::Ihcp(_) => S::OutOfRange,
        EstimatorError::Attitude(_) | EstimatorError::NonFiniteOutput => S::SolverFailed,
        EstimatorError::ConfigurationCorrupted { .. } => S::ConfigurationCorrupted,
        EstimatorError::StateCorrupted { .. } => S::StateCorrupted,
        EstimatorError::SelfCheckFailed { .. } | EstimatorError::DualMismatch { .. } => S::SelfCheckFailed,
        // The FFI builds the core with `smart-policy`, so this is never returned; a policy the build lacks is a
        // configuration out of range.
        EstimatorError::PolicyUnavailable { .. } => S::OutOfRange,
        // The C pipeline sets no evaluation budget (`max_evaluations` 0), so this is never returned either; were
        // it, the solve did not finish.
        EstimatorError::EvaluationBudgetExceeded { .. } => S::SolverFailed,
    }
}

fn exclusion_code(e: Option<Exclusion>) -> u8 {
    let code = match e {
        None => thermatt_exclusion::Used,
        Some(Exclusion::NoData) => thermatt_exclusion::NoData,
        Some(Exclusion::Warmup) => thermatt_exclusion::Warmup,
        Some(Exclusion::NotYetEstimated) => thermatt_exclusion::NotYetEstimated,
        Some(Exclusion::TooOld) => thermatt_exclusion::TooOld,
        Some(Exclusion::NonFinite) => thermatt_exclusion::NonFinite,
        Some(Exclusion::OutOfRange) => thermatt_exclusion::OutOfRange,
        Some(Exclusion::ImpossibleStep) => thermatt_exclusion::ImpossibleStep,
        Some(Exclusion::BadTimestamp) => thermatt_exclusion::BadTimestamp,
        Some(Exclusion::Stale) => thermatt_exclusion::Stale,
        Some(Exclusion::Stuck) => thermatt_exclusion::Stuck,
        Some(Exclusion::FluxImplausible) => thermatt_exclusion::FluxImplausible,
        Some(Exclusion::Outlier) => thermatt_exclusion::Outlier,
    };
    code as u8
}

impl Pipeline {
    /// Builds the pipeline from a configured context (orbit, position at estimator time 0, Sun), the channels and
    /// the settings.
    pub fn new(ctx: &Context, channels: &[thermatt_channel], cfg: &thermatt_pipeline_config) -> Result<Self, S> {
        let dt = cfg.sample_interval_s;
        let sigma = cfg.thermocouple_noise_c;
        if !(dt.is_finite() && sigma.is_finite()) {
            return Err(S::NonFinite);
        }
        if !(dt > 0.0 && sigma > 0.0) || cfg.future_steps == 0 || cfg.future_steps > 64 {
            return Err(S::OutOfRange);
        }
        if channels.len() < 3 || channels.len() > THERMATT_MAX_SENSORS {
            return Err(S::WrongSensorCount);
        }
        let provider = ctx.provider()?;
        let r = cfg.future_steps as usize;
        let mut config = EstimatorConfig::<Real>::for_interval(dt, r);
        config.warm_restarts = cfg.warm_restarts as usize;
        config.cold_restarts = cfg.cold_restarts as usize;
        let mut estimator = Estimator::new(provider, config, Xoshiro256PlusPlus::seed_from_u64(cfg.seed));
        for ch in channels {
            let n = ch.normal_body;
            if !n.iter().all(|v| v.is_finite()) {
                return Err(S::NonFinite);
            }
            let spec = match ch.plate {
                p if p == thermatt_plate::Drtp1 as u32 => drtp1(),
                p if p == thermatt_plate::Drtp2 as u32 => drtp2(),
                _ => return Err(S::UnknownValue),
            };
            let normal = Vector3::new(convert(n[0]), convert(n[1]), convert(n[2]));
            let beck = BeckConfig::new(&spec, dt, sigma, r);
            estimator.add_channel(&spec, normal, beck).map_err(estimator_status)?;
        }
        Ok(Pipeline {
            magic: MAGIC,
            estimator,
            result: None,
        })
    }

    /// `true` if the magic number is intact.
    pub fn is_initialised(&self) -> bool {
        self.magic == MAGIC
    }

    /// Feeds one reading per channel taken at `t_s` (°C). A bad reading (NaN, out of range, a spike) is not an
    /// error: the channel's health excludes it and the estimate says so.
    pub fn push(&mut self, t_s: f64, temps_c: &[f64]) -> Result<(), S> {
        if !t_s.is_finite() {
            return Err(S::NonFinite);
        }
        if temps_c.len() != self.estimator.channel_count() {
            return Err(S::WrongSensorCount);
        }
        let mut temps_k = [0.0 as Real; THERMATT_MAX_SENSORS];
        for (slot, &c) in temps_k.iter_mut().zip(temps_c) {
            *slot = convert(c + ZERO_CELSIUS_K);
        }
        let temps = temps_k.get(..temps_c.len()).ok_or(S::WrongSensorCount)?;
        self.estimator
            .push_all(t_s, temps)
            .map(|_| ())
            .map_err(estimator_status)
    }

    /// Estimates the attitude at `t_s`, or at the newest time every channel can serve when `t_s` is NaN.
    pub fn estimate(&mut self, t_s: f64) -> Result<(), S> {
        let e = if t_s.is_nan() {
            self.estimator.estimate_latest()
        } else {
            self.estimator.estimate(t_s)
        }
        .map_err(estimator_status)?;
        self.result = Some(result_of(&e));
        Ok(())
    }

    /// The last result.
    pub fn result(&self) -> Option<&thermatt_result> {
        self.result.as_ref()
    }
}

fn result_of(e: &Estimate<Real>) -> thermatt_result {
    let f = real_to_f64;
    let [p, y, r] = e.attitude.to_degrees();
    let q = e.quaternion;
    let residuals = residuals_c(e.residuals_w_m2.get(..e.channels).unwrap_or(&[]));
    let mut exclusions = [0u8; THERMATT_MAX_SENSORS];
    for (slot, &x) in exclusions.iter_mut().zip(e.exclusions.iter().take(e.channels)) {
        *slot = exclusion_code(x);
    }
    let (candidates, count) = candidates_c(e.candidates.iter().flatten());
    thermatt_result {
        pitch_deg: f(p),
        yaw_deg: f(y),
        roll_deg: f(r),
        quaternion_wxyz: [f(q.w), f(q.i), f(q.j), f(q.k)],
        cost_w2_m4: f(e.cost),
        residuals_w_m2: residuals,
        sensor_count: e.channels as u32,
        sensor_mask: u32::from(e.used.0),
        yaw_observable: e.determined[1],
        planet_negligible: e.observability.planet_negligible,
        ambiguous: e.ambiguous,
        in_shadow: e.in_shadow,
        stop_reason: crate::context::stop_reason(e.stop),
        iterations: u32::try_from(e.evaluations).unwrap_or(u32::MAX),
        restarts: u32::try_from(e.descents).unwrap_or(u32::MAX),
        candidate_count: count,
        candidates,
        exclusions,
        t_s: e.t_s,
        data_age_s: e.data_age_s,
        warm_start: matches!(e.start, thermatt::estimator::StartKind::Warm),
        // The pipeline's fit is unweighted; its bound and verdict use each channel's σ_q with the model
        // allowance (`HealthConfig::channel_sigma_w_m2`), assessed on every estimate.
        confidence: crate::context::confidence_parts(
            &e.verdict,
            e.bound.as_ref(),
            false,
            None,
            e.candidates.iter().flatten(),
        ),
    }
}
