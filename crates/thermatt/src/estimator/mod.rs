//! The end-to-end estimator: timestamped thermocouple temperatures → absorbed fluxes → attitude.
//!
//! This is the only module that joins the sensor side ([`crate::sensor`], [`crate::ihcp`]) and the attitude side
//! ([`crate::epoch`], [`crate::flux`], [`crate::attitude`]). An [`Estimator`] owns
//!
//! * up to [`MAX_CHANNELS`] sensor [`Channel`]s, each a plate (normal, coating, thermal spec), an online inverse
//!   solver ([`PlateEstimator`](crate::ihcp::PlateEstimator)) and a health state;
//! * an [`EpochProvider`]: a Keplerian or TLE orbit, the Sun model and the planet constants;
//! * the attitude-solver configuration and a seeded RNG for the random restarts.
//!
//! ## Use
//!
//! 1. [`Estimator::push`] one temperature sample per channel with its timestamp (seconds on the estimator's
//!    clock; [`EpochProvider`] maps that clock onto the orbit and the Sun).
//! 2. [`Estimator::estimate`] at a time t. Every channel's flux estimates carry the time they describe (the middle
//!    of their sample interval), so the inverse solvers' lag is accounted for by *interpolating each channel's
//!    estimate history at t*; t can be at most [`HealthConfig::max_hold_s`] later than a channel's newest estimate.
//!    [`Estimator::aligned_time`] is the latest t at which every live channel has an estimate, and
//!    [`Estimator::estimate_latest`] estimates there. The [`Estimate::data_age_s`] is then the solvers' lag.
//!
//! ## Health
//!
//! A channel is excluded, with an [`Exclusion`] reason, when the inverse solver rejected its samples (NaN or
//! infinite reading — an open thermocouple reads NaN or full scale —, out of range, an impossible step such as a
//! spike, repeated or backward timestamps), when its reading is bit-identical for
//! [`HealthConfig::stuck_samples`] samples (stuck), when its newest accepted sample is older than
//! [`HealthConfig::stale_after_s`] (stale), when it has no estimate yet (warm-up), or when its residual after the
//! solve is an outlier ([`HealthConfig::outlier_sigma`]). A fault holds until [`HealthConfig::recovery_samples`]
//! good samples arrived and every estimate at t was made after it. The remaining channels are solved if their
//! normals span three dimensions; otherwise [`EstimatorError::NotEnoughSensors`] says which were excluded and
//! why.
//!
//! ## Warm start
//!
//! An estimate within [`EstimatorConfig::warm_max_gap_s`] of the previous one starts a descent from the previous
//! solution and adds [`EstimatorConfig::warm_restarts`] random restarts; otherwise (first estimate, long gap,
//! leaving shadow, where yaw was held) it runs [`EstimatorConfig::cold_restarts`]. With a seeded RNG the output
//! is bit-identical for the same input.

mod channel;
mod integrity;
mod provider;

pub use crate::integrity::Protection;
pub use channel::{Channel, ChannelHealth, HISTORY};
pub use integrity::{NoUpset, Point, Reals, Rows, Upset, WATCHDOG};
pub use provider::{EpochProvider, OrbitSource, SunSource};

#[cfg(feature = "confidence")]
use crate::attitude::qualify;
#[cfg(feature = "smart-policy")]
use crate::attitude::solve;
use crate::attitude::{
    solve_faithful_into, AttitudeError, Candidate, FluxModel, Observability, PlateModel, Policy, Problem,
    RestartConfig, Solution, StopReason, MAX_CANDIDATES, MAX_SENSORS,
};
use crate::epoch::EpochError;
use crate::flux::quadrature::NODES;
use crate::flux::{EpochContext, FluxError, Plate};
use crate::frames::Attitude;
use crate::ihcp::{BeckConfig, Flags, IhcpError, Sample};
use crate::orbit::OrbitError;
use crate::sensor::SensorSpec;
use crate::sun::SunError;
use channel::Aligned;
use core::fmt;
use nalgebra::{Matrix3, RealField, UnitQuaternion, Vector3};
use rand_core::RngCore;

/// The most channels an estimator holds (the attitude problem's [`MAX_SENSORS`]).
pub const MAX_CHANNELS: usize = MAX_SENSORS;

/// Why a channel was not used in an estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exclusion {
    /// No sample accepted yet.
    NoData,
    /// The inverse solver has not produced an estimate yet (after start or a reset).
    Warmup,
    /// The newest estimate is older than t by more than the hold, i.e. the estimate time is ahead of the data.
    NotYetEstimated,
    /// The estimate time is older than the kept history.
    TooOld,
    /// A reading or its timestamp was NaN or infinite (an open thermocouple).
    NonFinite,
    /// A reading was outside the plausible range (an open thermocouple reading full scale).
    OutOfRange,
    /// A reading jumped further than any plausible flux can move it (a spike).
    ImpossibleStep,
    /// Timestamps repeated or went backwards.
    BadTimestamp,
    /// The newest accepted sample is older than the stale limit, or the estimates around t have a gap.
    Stale,
    /// The reading was bit-identical for too many samples.
    Stuck,
    /// The inverse solver's flux was implausible or it re-initialised.
    FluxImplausible,
    /// The channel's residual was an outlier against the other channels' fit.
    Outlier,
}

impl Exclusion {
    /// A short lower-case name (`no-data`, `warmup`, …, `outlier`) for files.
    pub fn name(self) -> &'static str {
        match self {
            Exclusion::NoData => "no-data",
            Exclusion::Warmup => "warmup",
            Exclusion::NotYetEstimated => "not-yet-estimated",
            Exclusion::TooOld => "too-old",
            Exclusion::NonFinite => "non-finite",
            Exclusion::OutOfRange => "out-of-range",
            Exclusion::ImpossibleStep => "impossible-step",
            Exclusion::BadTimestamp => "bad-timestamp",
            Exclusion::Stale => "stale",
            Exclusion::Stuck => "stuck",
            Exclusion::FluxImplausible => "flux-implausible",
            Exclusion::Outlier => "outlier",
        }
    }

    /// Whether this is a fault of the channel (as opposed to a normal start-up or alignment condition).
    pub fn is_fault(self) -> bool {
        !matches!(
            self,
            Exclusion::NoData | Exclusion::Warmup | Exclusion::NotYetEstimated | Exclusion::TooOld
        )
    }

    /// The reason for a rejected sample's flags.
    pub fn from_flags(flags: Flags) -> Exclusion {
        if flags.contains(Flags::NON_FINITE) {
            Exclusion::NonFinite
        } else if flags.contains(Flags::OUT_OF_RANGE) {
            Exclusion::OutOfRange
        } else if flags.contains(Flags::IMPOSSIBLE_STEP) {
            Exclusion::ImpossibleStep
        } else if flags.contains(Flags::STALE_TIME) || flags.contains(Flags::NON_MONOTONE_TIME) {
            Exclusion::BadTimestamp
        } else {
            Exclusion::FluxImplausible
        }
    }
}

impl fmt::Display for Exclusion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Health thresholds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HealthConfig {
    /// A reading repeated bit-identically this many samples in a row is stuck (0 disables). With noise σ_T and
    /// ADC quantum Δ, a chance repeat has probability ≈ Δ / (2 √π σ_T) per sample (≈ 6 % at σ_T = 0.05 K,
    /// Δ = 0.01 K), so 10 in a row happens by chance with probability ≈ 10⁻¹¹.
    pub stuck_samples: usize,
    /// A channel whose newest accepted sample is this much older than the newest sample of any channel is stale
    /// (s).
    pub stale_after_s: f64,
    /// Good samples needed after a fault before the channel is used again.
    pub recovery_samples: usize,
    /// Estimates within this time of the inverse solver's (re)initialisation are not used (s): the solver
    /// starts from q = 0 and its error decays with time constant ≈ (2r + 1) Δt / 3 (`docs/IHCP.md`), so a
    /// 1000 W/m² start-up error falls below 5 W/m² after ≈ 5.3 time constants, 2 (2r + 1) Δt.
    pub warmup_s: f64,
    /// How far t may lie beyond a channel's newest estimate, holding it (s).
    pub max_hold_s: f64,
    /// The longest gap between two estimates that is still interpolated (s).
    pub max_bracket_s: f64,
    /// Outlier test: when a normalised residual z_m = |r_m| / s_m, s_m² = σ_m² + (model_rel · q_m)² +
    /// model_floor², exceeds `outlier_sigma`, or Σ z_m² exceeds its square, each channel is left out in turn;
    /// the subset that fits within `outlier_sigma` with the lowest Σ z² is kept if that is at least four times
    /// lower, and the channel left out is marked an outlier (0 disables).
    pub outlier_sigma: f64,
    /// Relative model uncertainty in the outlier test (and in the bound of an unweighted fit, see
    /// [`Estimate::bound`]).
    pub model_rel: f64,
    /// Absolute model uncertainty in the outlier test (W/m²; and in the bound of an unweighted fit).
    pub model_floor_w_m2: f64,
}

impl HealthConfig {
    /// s_m (W/m²), a channel's flux uncertainty: its inverse solver's σ_q and the model allowance in quadrature,
    /// s_m² = σ_q² + (model_rel · q_m)² + model_floor² (the outlier test's normalisation).
    pub fn channel_sigma_w_m2(&self, measured_w_m2: f64, solver_sigma_w_m2: f64) -> f64 {
        let (rel, floor) = (self.model_rel * measured_w_m2, self.model_floor_w_m2);
        let s = solver_sigma_w_m2;
        libm::sqrt(s * s + rel * rel + floor * floor)
    }

    /// Defaults for a nominal sampling interval `dt_s` and `future_steps` r of the inverse solver: stuck after 10
    /// samples, stale after 5 Δt, recovery after 5 good samples, warm-up 2 (2r + 1) Δt, hold ½ Δt, interpolate
    /// across at most 3 Δt, outliers at 6 s_m with 5 % and 5 W/m² model uncertainty.
    pub fn for_interval(dt_s: f64, future_steps: usize) -> Self {
        HealthConfig {
            stuck_samples: 10,
            stale_after_s: 5.0 * dt_s,
            recovery_samples: 5,
            warmup_s: 2.0 * (2.0 * future_steps as f64 + 1.0) * dt_s,
            max_hold_s: 0.5 * dt_s,
            max_bracket_s: 3.0 * dt_s,
            outlier_sigma: 6.0,
            model_rel: 0.05,
            model_floor_w_m2: 5.0,
        }
    }
}

/// Estimator settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorConfig<T> {
    /// The attitude solver (merge, ambiguity, pruning and descent settings; `restarts` is overridden by the two
    /// counts below).
    pub solver: RestartConfig<T>,
    /// Random restarts added to the warm start.
    pub warm_restarts: usize,
    /// Random restarts of a cold solve.
    pub cold_restarts: usize,
    /// The previous solution is a warm start only if it is at most this old (s).
    pub warm_max_gap_s: f64,
    /// Health thresholds.
    pub health: HealthConfig,
    /// When a warm-started solve is ambiguous, report the candidate that fits within the ambiguity threshold and
    /// lies closest to the previous solution instead of the lowest J (tracking continuity); the estimate's
    /// `ambiguous` flag stays set.
    pub prefer_continuity: bool,
    /// Upset protection: checksums, result self-check, dual execution (see [`integrity`](self#upsets)).
    pub protection: Protection,
    /// The most model evaluations one estimate may take, over its solve and its outlier round (0: no limit but
    /// the configured bounds, the default). A budget makes the estimate's worst-case time a choice instead of the
    /// product of the loop bounds (docs/RELIABILITY.md, "Bounded time"): a main solve that would exceed it fails
    /// with [`EstimatorError::EvaluationBudgetExceeded`]; an outlier round that reaches it stops, keeping the
    /// estimate it has.
    pub max_evaluations: usize,
}

impl<T: RealField + Copy> EstimatorConfig<T> {
    /// Defaults for a nominal sampling interval `dt_s` and inverse-solver `future_steps`: the default solver, 4
    /// warm and 200 cold restarts, warm starts up to 60 s old, [`HealthConfig::for_interval`], continuity
    /// preference on, [`Protection::STANDARD`].
    pub fn for_interval(dt_s: f64, future_steps: usize) -> Self {
        EstimatorConfig {
            solver: RestartConfig::default(),
            warm_restarts: 4,
            cold_restarts: 200,
            warm_max_gap_s: 60.0,
            health: HealthConfig::for_interval(dt_s, future_steps),
            prefer_continuity: true,
            protection: Protection::STANDARD,
            max_evaluations: 0,
        }
    }
}

/// A set of channels as bits (bit m is channel m).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ChannelMask(pub u16);

impl ChannelMask {
    /// Whether channel `m` is in the set.
    pub fn contains(self, m: usize) -> bool {
        m < MAX_CHANNELS && self.0 & (1 << m) != 0
    }

    /// Adds channel `m`.
    pub fn insert(&mut self, m: usize) {
        if m < MAX_CHANNELS {
            self.0 |= 1 << m;
        }
    }

    /// Number of channels in the set.
    pub fn count(self) -> usize {
        self.0.count_ones() as usize
    }
}

/// How an estimate was started.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartKind {
    /// From the previous solution plus a few random restarts.
    Warm,
    /// From random restarts only.
    Cold,
}

/// One attitude estimate.
#[derive(Debug, Clone, Copy)]
pub struct Estimate<T> {
    /// The time the estimate describes (s, estimator clock).
    pub t_s: f64,
    /// Newest sample time minus `t_s` (s): how old the data behind the estimate is.
    pub data_age_s: f64,
    /// The attitude (ϑ, ψ, γ) in the definition ranges (rad).
    pub attitude: Attitude<T>,
    /// The DCM A (1.14): orbital (n, r, b) components → body components.
    pub dcm_orbital_to_body: Matrix3<T>,
    /// The Hamilton quaternion body → orbital (see [`crate::frames`]).
    pub quaternion: UnitQuaternion<T>,
    /// J at the attitude (W²/m⁴), over the used channels.
    pub cost: T,
    /// Number of channels.
    pub channels: usize,
    /// Residual q_model − q_measured per channel (W/m²); 0 for excluded channels.
    pub residuals_w_m2: [T; MAX_CHANNELS],
    /// Measured (aligned) absorbed flux per channel (W/m²), clamped at 0; 0 for channels with none.
    pub measured_w_m2: [T; MAX_CHANNELS],
    /// The inverse solver's σ_q per channel (W/m²); 0 for channels with none.
    pub sigma_w_m2: [T; MAX_CHANNELS],
    /// The channels used.
    pub used: ChannelMask,
    /// Why each unused channel was excluded.
    pub exclusions: [Option<Exclusion>; MAX_CHANNELS],
    /// The epoch's observability (yaw in shadow; Sun-only far from the planet).
    pub observability: Observability,
    /// Which of (ϑ, ψ, γ) were determined (yaw is held at 0 in shadow).
    pub determined: [bool; 3],
    /// The spacecraft is in the planet's shadow at `t_s`.
    pub in_shadow: bool,
    /// A distinct minimum fits nearly as well as the best.
    pub ambiguous: bool,
    /// The distinct minima, best first; `candidate_count` are valid.
    pub candidates: [Option<Candidate<T>>; MAX_CANDIDATES],
    /// Valid entries in `candidates`.
    pub candidate_count: usize,
    /// Why the best descent stopped.
    pub stop: StopReason,
    /// Warm or cold start.
    pub start: StartKind,
    /// The attitude is not the lowest-J candidate but the one closest to the previous solution
    /// ([`EstimatorConfig::prefer_continuity`]).
    pub continuity_choice: bool,
    /// Descents run.
    pub descents: usize,
    /// Model evaluations over all descents (a cost measure).
    pub evaluations: usize,
    /// The Cramér–Rao bound at the lowest-J candidate (issue 12; see [`crate::attitude::qualify`]). With
    /// [`EstimatorConfig::solver`]`.noise` set the fit is weighted by σ_m = the noise model combined with each
    /// channel's σ_q ([`crate::attitude::NoiseModel::sigma_with`]); otherwise the fit is unweighted and its bound
    /// and verdict use each channel's uncertainty s_m ([`HealthConfig::channel_sigma_w_m2`]: σ_q with the model
    /// allowance of the outlier test), not σ̂ from the residual.
    pub bound: Option<crate::attitude::Bound<T>>,
    /// The verdict at the lowest-J candidate ([`crate::attitude::Verdict`]).
    pub verdict: crate::attitude::Verdict<T>,
}

impl<T: RealField + Copy> Estimate<T> {
    /// The excluded channels that were excluded for a fault (not start-up or alignment).
    pub fn faulted(&self) -> ChannelMask {
        let mut m = ChannelMask::default();
        for (i, e) in self.exclusions.iter().enumerate().take(self.channels) {
            if e.is_some_and(Exclusion::is_fault) {
                m.insert(i);
            }
        }
        m
    }
}

/// Errors of the estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EstimatorError {
    /// More channels than the estimator's capacity (at most [`MAX_CHANNELS`]).
    TooManyChannels {
        /// The capacity.
        max: usize,
    },
    /// A channel index beyond the channels added.
    NoSuchChannel {
        /// The index.
        index: usize,
        /// Channels added.
        count: usize,
    },
    /// A temperature slice whose length differs from the channel count.
    SampleCount {
        /// Samples given.
        samples: usize,
        /// Channels added.
        channels: usize,
    },
    /// A time is NaN or infinite.
    NonFiniteTime {
        /// The time (s).
        t_s: f64,
    },
    /// No channel has a flux estimate yet.
    NoEstimates,
    /// Too few usable channels, or their normals do not span three dimensions.
    NotEnoughSensors {
        /// Channels usable.
        usable: usize,
        /// Smallest eigenvalue of Σ N Nᵀ over the usable normals (0 when fewer than three).
        smallest_eigenvalue: f64,
        /// Why the others were excluded.
        exclusions: [Option<Exclusion>; MAX_CHANNELS],
    },
    /// The orbit could not be propagated.
    Orbit(OrbitError),
    /// The Sun model failed.
    Sun(SunError),
    /// The epoch geometry failed.
    Epoch(EpochError),
    /// The flux model rejected the epoch or a plate.
    Flux(FluxError),
    /// The inverse solver's configuration was rejected.
    Ihcp(IhcpError),
    /// The attitude solver failed.
    Attitude(AttitudeError),
    /// The solve produced a non-finite attitude or cost (never expected; guards the no-NaN contract).
    NonFiniteOutput,
    /// The configuration's checksum does not match its seal: an upset changed the sensor table, orbit or solver
    /// settings. Rebuild the estimator from the golden configuration.
    ConfigurationCorrupted {
        /// The CRC-32C sealed at set-up.
        stored: u32,
        /// The CRC-32C now.
        computed: u32,
    },
    /// A channel's state (or, for `channel: None`, the previous solution) does not match its seal. Call
    /// [`Estimator::recover_state`].
    StateCorrupted {
        /// The channel, or `None` for the estimator's own state.
        channel: Option<usize>,
        /// The CRC-32C sealed after the last change.
        stored: u32,
        /// The CRC-32C now.
        computed: u32,
    },
    /// The residual recomputed from the verified inputs differs from the solver's ([`Protection::self_check`]).
    SelfCheckFailed {
        /// The solver's J (W²/m⁴).
        reported: f64,
        /// The recomputed J (W²/m⁴).
        recomputed: f64,
    },
    /// The two runs of a dual execution disagree ([`Protection::dual_execution`]).
    DualMismatch {
        /// CRC-32C of the first run's outputs.
        first: u32,
        /// CRC-32C of the second run's outputs (0 if it failed).
        second: u32,
    },
    /// The solver policy is not built in: [`Policy::Smart`] needs the cargo feature `smart-policy` (on by
    /// default), which a small firmware may leave off to save the initializer's flash.
    PolicyUnavailable {
        /// The policy asked for.
        policy: Policy,
    },
    /// The estimate's solve needed more model evaluations than [`EstimatorConfig::max_evaluations`] allows; no
    /// estimate (a detected overrun: the time bound held).
    EvaluationBudgetExceeded {
        /// The budget (evaluations per estimate).
        max_evaluations: usize,
    },
}

impl fmt::Display for EstimatorError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            EstimatorError::TooManyChannels { max } => write!(f, "at most {max} channels supported"),
            EstimatorError::NoSuchChannel { index, count } => {
                write!(f, "channel {index} does not exist ({count} channels)")
            }
            EstimatorError::SampleCount { samples, channels } => {
                write!(f, "{samples} samples given for {channels} channels")
            }
            EstimatorError::NonFiniteTime { t_s } => write!(f, "time {t_s} s is not finite"),
            EstimatorError::NoEstimates => f.write_str("no channel has a flux estimate yet"),
            EstimatorError::NotEnoughSensors {
                usable,
                smallest_eigenvalue,
                exclusions,
            } => {
                write!(
                    f,
                    "not enough sensors: {usable} usable, normals' smallest eigenvalue {smallest_eigenvalue}; excluded:"
                )?;
                let mut any = false;
                for (i, e) in exclusions.iter().enumerate() {
                    if let Some(e) = e {
                        write!(f, " {i}={e}")?;
                        any = true;
                    }
                }
                if !any {
                    f.write_str(" none")?;
                }
                Ok(())
            }
            EstimatorError::Orbit(e) => write!(f, "orbit: {e}"),
            EstimatorError::Sun(e) => write!(f, "sun: {e}"),
            EstimatorError::Epoch(e) => write!(f, "{e}"),
            EstimatorError::Flux(e) => write!(f, "flux model: {e}"),
            EstimatorError::Ihcp(e) => write!(f, "inverse heat conduction: {e}"),
            EstimatorError::Attitude(e) => write!(f, "attitude solver: {e}"),
            EstimatorError::NonFiniteOutput => f.write_str("the solve produced a non-finite result"),
            EstimatorError::ConfigurationCorrupted { stored, computed } => write!(
                f,
                "configuration corrupted: CRC {computed}, sealed {stored}; rebuild from the golden copy"
            ),
            EstimatorError::StateCorrupted {
                channel,
                stored,
                computed,
            } => match channel {
                Some(m) => write!(f, "channel {m} state corrupted: CRC {computed}, sealed {stored}"),
                None => write!(f, "estimator state corrupted: CRC {computed}, sealed {stored}"),
            },
            EstimatorError::SelfCheckFailed { reported, recomputed } => {
                write!(
                    f,
                    "self-check failed: solver J = {reported} W²/m⁴, recomputed {recomputed} W²/m⁴"
                )
            }
            EstimatorError::DualMismatch { first, second } => {
                write!(f, "dual execution mismatch: outputs {first} and {second}")
            }
            EstimatorError::PolicyUnavailable { policy } => {
                let name = match policy {
                    Policy::Faithful => "faithful",
                    Policy::Smart { .. } => "smart",
                };
                write!(f, "solver policy {name} not built in (cargo feature `smart-policy`)")
            }
            EstimatorError::EvaluationBudgetExceeded { max_evaluations } => {
                write!(
                    f,
                    "evaluation budget of {max_evaluations} model evaluations per estimate exceeded"
                )
            }
        }
    }
}

/// Smallest eigenvalue of Σ N Nᵀ below which normals are said not to span 3-D (as in the attitude problem).
const SPAN_TOLERANCE: f64 = 1e-4;

/// The previous solution, for warm starts.
#[derive(Debug, Clone, Copy)]
struct Previous<T> {
    t_s: f64,
    attitude: Attitude<T>,
    yaw_determined: bool,
}

/// The estimator: channels, epoch provider, solver configuration and restart RNG. See the module docs.
///
/// Two capacities are parameters, so that a microcontroller build pays only for what it uses:
/// * `Q`, the quadrature-table capacity of the per-estimate flux context ([`EpochContext<T, Q>`]): the default
///   [`NODES`] supports both albedo models; `Q = 0` builds a [`CompactEpochContext`](crate::flux::CompactEpochContext)
///   (a few hundred bytes of stack instead of ≈ 6 KB in f32) and supports [`AlbedoModel::Dissertation`] only —
///   asking it for [`AlbedoModel::Quadrature`] makes every estimate fail with
///   [`EstimatorError::Flux`]`(`[`FluxError::QuadratureUnavailable`]`)`.
/// * `C`, the storage of the channel slots: anything that lends a slice of `Option<Channel<T>>` (at most
///   [`MAX_CHANNELS`] of them are used). The default is an array of [`MAX_CHANNELS`] slots inside the estimator
///   ([`Estimator::new`]). Each slot holds a [`Channel`] (≈ 1.7 KB in f32), so a microcontroller passes a
///   `&mut [Option<Channel<T>>; 6]` in static storage to [`Estimator::with_storage`]: the slots are cleared in
///   place, and the estimator itself is then a few hundred bytes, so that building it by value costs no stack.
///
/// [`AlbedoModel::Dissertation`]: crate::flux::AlbedoModel::Dissertation
/// [`AlbedoModel::Quadrature`]: crate::flux::AlbedoModel::Quadrature
#[derive(Debug, Clone)]
pub struct Estimator<T, R, const Q: usize = NODES, C = [Option<Channel<T>>; MAX_CHANNELS]> {
    channels: C,
    count: usize,
    provider: EpochProvider,
    config: EstimatorConfig<T>,
    rng: R,
    previous: Option<Previous<T>>,
    newest_sample_t_s: f64,
    seals: integrity::Seals,
}

fn to_f64<T: RealField + Copy>(x: T) -> f64 {
    x.to_subset().unwrap_or(f64::NAN)
}

impl<T: RealField + Copy, R: RngCore> Estimator<T, R> {
    /// An estimator without channels, with the full flux context and [`MAX_CHANNELS`] slots of its own; add
    /// channels with [`Estimator::add_channel`].
    pub fn new(provider: EpochProvider, config: EstimatorConfig<T>, rng: R) -> Self {
        Self::with_storage([None; MAX_CHANNELS], provider, config, rng)
    }
}

impl<T, R, const Q: usize, C> Estimator<T, R, Q, C>
where
    T: RealField + Copy,
    R: RngCore,
    C: AsRef<[Option<Channel<T>>]> + AsMut<[Option<Channel<T>>]>,
{
    /// An estimator without channels whose channel slots live in `channels` (e.g. a `&mut` array in static
    /// storage); every slot is cleared in place. Add channels with [`Estimator::add_channel`].
    pub fn with_storage(mut channels: C, provider: EpochProvider, config: EstimatorConfig<T>, rng: R) -> Self {
        for slot in channels.as_mut() {
            *slot = None;
        }
        let mut e = Estimator {
            channels,
            count: 0,
            provider,
            config,
            rng,
            previous: None,
            newest_sample_t_s: f64::NEG_INFINITY,
            seals: integrity::Seals::default(),
        };
        if e.protection().checksums {
            e.seal_all();
        }
        e
    }

    /// Adds a channel: plate `spec` with body-frame normal `normal_body`, inverse solver configured by `beck`.
    /// Returns its index.
    pub fn add_channel(
        &mut self,
        spec: &SensorSpec,
        normal_body: Vector3<T>,
        beck: BeckConfig,
    ) -> Result<usize, EstimatorError> {
        let checksums = self.protection().checksums;
        if checksums {
            self.verify()?;
        }
        let index = self.count;
        let max = self.capacity();
        let slot = self
            .channels
            .as_mut()
            .get_mut(index)
            .filter(|_| index < max)
            .ok_or(EstimatorError::TooManyChannels { max })?;
        *slot = Some(Channel::new(spec, normal_body, beck)?);
        self.count += 1;
        if checksums {
            self.seal_all();
        }
        Ok(index)
    }

    /// The channel capacity: the storage's slots, but at most [`MAX_CHANNELS`].
    pub fn capacity(&self) -> usize {
        self.channels.as_ref().len().min(MAX_CHANNELS)
    }

    /// Number of channels.
    pub fn channel_count(&self) -> usize {
        self.count
    }

    /// A channel.
    pub fn channel(&self, index: usize) -> Option<&Channel<T>> {
        self.channels.as_ref().get(index).and_then(Option::as_ref)
    }

    /// The configuration.
    pub fn config(&self) -> &EstimatorConfig<T> {
        &self.config
    }

    /// The epoch provider.
    pub fn provider(&self) -> &EpochProvider {
        &self.provider
    }

    /// Forgets the previous solution, so that the next estimate starts cold.
    pub fn forget_solution(&mut self) {
        self.previous = None;
        if self.protection().checksums {
            self.seal_core();
        }
    }

    /// Feeds one sample to channel `index`; returns the inverse solver's flags on it.
    ///
    /// With [`Protection::checksums`] the channel's state seal and the seal of the estimator's own state (warm
    /// start, newest sample time) are verified first ([`EstimatorError::StateCorrupted`]) and renewed after.
    pub fn push(&mut self, index: usize, sample: Sample<T>) -> Result<Flags, EstimatorError> {
        let count = self.count;
        let health = self.config.health;
        let checksums = self.protection().checksums;
        if index >= count {
            return Err(EstimatorError::NoSuchChannel { index, count });
        }
        if checksums {
            self.verify_channel(index)?;
            // The core seal is renewed below: check it first, or a corrupted warm start would be re-sealed.
            self.verify_core()?;
        }
        let ch = self
            .channels
            .as_mut()
            .get_mut(index)
            .and_then(Option::as_mut)
            .ok_or(EstimatorError::NoSuchChannel { index, count })?;
        let flags = ch.push(sample, &health);
        if !flags.contains(Flags::REJECTED) && sample.t_s > self.newest_sample_t_s {
            self.newest_sample_t_s = sample.t_s;
        }
        if checksums {
            self.seal_channel(index);
            self.seal_core();
        }
        Ok(flags)
    }

    /// Feeds one sample per channel, all taken at `t_s`, readings `temps_k` in channel order (K). Returns the
    /// union of the flags.
    pub fn push_all(&mut self, t_s: f64, temps_k: &[T]) -> Result<Flags, EstimatorError> {
        if temps_k.len() != self.count {
            return Err(EstimatorError::SampleCount {
                samples: temps_k.len(),
                channels: self.count,
            });
        }
        let mut all = Flags::NONE;
        for (i, &y) in temps_k.iter().enumerate() {
            all |= self.push(i, Sample::new(t_s, y))?;
        }
        Ok(all)
    }

    /// The newest accepted sample time over all channels (s), if any.
    pub fn newest_sample_t_s(&self) -> Option<f64> {
        self.newest_sample_t_s.is_finite().then_some(self.newest_sample_t_s)
    }

    /// The reference "now" for staleness and data age (s): the upper median of the channels' newest accepted
    /// sample times. One channel with a corrupt future timestamp cannot make the others look stale, and as long
    /// as more than half the channels are live, the stale ones are still found.
    pub fn reference_t_s(&self) -> Option<f64> {
        let mut times = [0.0f64; MAX_CHANNELS];
        let mut n = 0usize;
        for t in self
            .channels
            .as_ref()
            .iter()
            .flatten()
            .filter_map(|c| c.health().last_accepted_t_s)
        {
            if let Some(slot) = times.get_mut(n) {
                *slot = t;
                n += 1;
            }
        }
        let used = times.get_mut(..n)?;
        used.sort_unstable_by(f64::total_cmp);
        used.get(n / 2).copied()
    }

    /// The latest time at which every live channel has a flux estimate: the earliest of their newest estimate
    /// times. A channel is live when it has no active fault and its newest accepted sample is within
    /// [`HealthConfig::stale_after_s`] of the newest of all; if none is, the newest estimate of any channel.
    pub fn aligned_time(&self) -> Option<f64> {
        let stale = self.config.health.stale_after_s;
        let newest = self.reference_t_s().unwrap_or(f64::NEG_INFINITY);
        let live = |c: &&Channel<T>| {
            let h = c.health();
            h.fault.is_none() && h.last_accepted_t_s.is_some_and(|t| newest - t <= stale)
        };
        let t = self
            .channels
            .as_ref()
            .iter()
            .flatten()
            .filter(live)
            .filter_map(Channel::newest_estimate_t_s)
            .fold(f64::INFINITY, f64::min);
        if t.is_finite() {
            return Some(t);
        }
        let any = self
            .channels
            .as_ref()
            .iter()
            .flatten()
            .filter_map(Channel::newest_estimate_t_s)
            .fold(f64::NEG_INFINITY, f64::max);
        any.is_finite().then_some(any)
    }

    /// One run of the estimate at `t_s`: alignment, solve, outlier test. Changes nothing but the RNG; returns the
    /// estimate and writes the warm start it leaves for the next one to `previous`. Not inlined: the protection
    /// around it keeps its own frame small.
    fn estimate_once<U: Upset>(
        &mut self,
        t_s: f64,
        upset: &mut U,
        previous: &mut Option<Previous<T>>,
        out: &mut Result<Estimate<T>, EstimatorError>,
    ) {
        if let Err(e) = self.run_once(t_s, upset, previous, out) {
            *out = Err(e);
        }
    }

    /// The body of [`Estimator::estimate_once`]: the estimate is written to `out` on success only.
    #[inline(never)]
    fn run_once<U: Upset>(
        &mut self,
        t_s: f64,
        upset: &mut U,
        previous: &mut Option<Previous<T>>,
        out: &mut Result<Estimate<T>, EstimatorError>,
    ) -> Result<(), EstimatorError> {
        if !t_s.is_finite() {
            return Err(EstimatorError::NonFiniteTime { t_s });
        }
        // Used in place, not moved out of the result (one copy less on a microcontroller's stack).
        let mut epoch = self.epoch(t_s);
        let (ctx, in_shadow) = match &mut epoch {
            Ok((ctx, in_shadow)) => (ctx, *in_shadow),
            Err(e) => return Err(*e),
        };
        upset.at(Point::Context, ctx);
        let outlier_sigma = self.config.health.outlier_sigma;
        let newest = self.reference_t_s().unwrap_or(f64::NEG_INFINITY);

        let zero = T::zero();
        let mut measured = [zero; MAX_CHANNELS];
        let mut sigma = [zero; MAX_CHANNELS];
        let mut exclusions: [Option<Exclusion>; MAX_CHANNELS] = [None; MAX_CHANNELS];
        let used = self.align_channels(t_s, newest, &mut measured, &mut sigma, &mut exclusions);

        upset.at(Point::Aligned, &mut (Reals(&mut measured), Reals(&mut sigma)));

        let warm = self.previous.filter(|p| {
            let gap = t_s - p.t_s;
            gap.abs() <= self.config.warm_max_gap_s && (p.yaw_determined || in_shadow)
        });
        let warm_start = warm.map(|p| [p.attitude]);
        let mut slot = None;
        let budget = integrity::Budget::new(self.config.max_evaluations);
        let solved = self.solve_subset(
            ctx,
            used,
            &measured,
            &sigma,
            &exclusions,
            warm_start.as_ref().map_or(&[][..], |s| &s[..]),
            warm.is_none(),
            upset,
            &budget,
            &mut slot,
        );
        if let Err(e) = solved {
            return Err(if budget.exhausted() {
                EstimatorError::EvaluationBudgetExceeded {
                    max_evaluations: self.config.max_evaluations,
                }
            } else {
                e
            });
        }
        // A successful solve always fills the slot.
        let Some(run) = slot.as_ref() else {
            return Err(EstimatorError::NonFiniteOutput);
        };
        let start = if warm.is_some() {
            StartKind::Warm
        } else {
            StartKind::Cold
        };
        let mut sink = Sink {
            t_s,
            newest,
            in_shadow,
            start,
            measured: &measured,
            sigma: &sigma,
            previous,
            out,
        };
        self.assemble(run, used, &exclusions, &mut sink)?;

        // Outlier test: if some residual is far outside its uncertainty, try leaving each channel out once and
        // keep the subset whose fit is consistent (bounded: at most one channel dropped, M re-solves).
        if outlier_sigma > 0.0 && used.count() > 3 {
            let warm_attitude = warm.map(|p| p.attitude);
            self.outlier_round(
                ctx,
                &mut slot,
                used,
                &exclusions,
                warm_attitude,
                upset,
                &budget,
                &mut sink,
            )?;
        }
        Ok(())
    }

    /// The estimate of a run and the warm start it leaves (into `previous`). Not inlined, so that its temporaries
    /// are off the stack during the solve.
    #[inline(never)]
    fn assemble(
        &self,
        run: &Run<T>,
        used: ChannelMask,
        exclusions: &[Option<Exclusion>; MAX_CHANNELS],
        sink: &mut Sink<'_, T>,
    ) -> Result<(), EstimatorError> {
        let Sink {
            t_s,
            newest,
            in_shadow,
            start,
            measured,
            sigma,
            ref mut previous,
            ref mut out,
        } = *sink;
        let zero = T::zero();
        let sol = &run.solution;
        let attitude = sol.attitude;
        if !(sol.cost.is_finite()
            && attitude.pitch.is_finite()
            && attitude.yaw.is_finite()
            && attitude.roll.is_finite())
        {
            return Err(EstimatorError::NonFiniteOutput);
        }
        let mut residuals = [zero; MAX_CHANNELS];
        for (k, m) in (0..self.count).filter(|&m| used.contains(m)).enumerate() {
            if let (Some(slot), Some(&r)) = (residuals.get_mut(m), run.residuals.get(k)) {
                *slot = r;
            }
        }
        **previous = Some(Previous {
            t_s,
            attitude,
            yaw_determined: sol.determined[1],
        });
        // Built in the caller's storage, not in a local first (one copy less on a microcontroller's stack).
        **out = Ok(Estimate {
            t_s,
            data_age_s: if newest.is_finite() { newest - t_s } else { 0.0 },
            attitude,
            dcm_orbital_to_body: attitude.matrix_a(),
            quaternion: sol.quaternion,
            cost: sol.cost,
            channels: self.count,
            residuals_w_m2: residuals,
            measured_w_m2: *measured,
            sigma_w_m2: *sigma,
            used,
            exclusions: *exclusions,
            observability: sol.observability,
            determined: sol.determined,
            in_shadow,
            ambiguous: sol.ambiguous,
            candidates: sol.candidates,
            candidate_count: sol.candidate_count,
            stop: sol.best_descent.stop,
            start,
            continuity_choice: run.continuity,
            bound: sol.bound,
            verdict: sol.verdict,
            descents: run.descents,
            evaluations: run.evaluations,
        });
        Ok(())
    }

    /// The aligned flux and σ of every channel at `t_s` into `measured`/`sigma` (or why a channel is excluded
    /// into `exclusions`); returns the channels used. Not inlined, so that the alignment's temporaries are off the
    /// stack during the solve.
    #[inline(never)]
    fn align_channels(
        &mut self,
        t_s: f64,
        newest: f64,
        measured: &mut [T; MAX_CHANNELS],
        sigma: &mut [T; MAX_CHANNELS],
        exclusions: &mut [Option<Exclusion>; MAX_CHANNELS],
    ) -> ChannelMask {
        let health = self.config.health;
        let zero = T::zero();
        let mut used = ChannelMask::default();
        for (m, slot) in self.channels.as_mut().iter_mut().enumerate().take(self.count) {
            let Some(ch) = slot.as_mut() else { continue };
            match ch.align(t_s, newest, &health) {
                Aligned::Flux(q, s) => {
                    if let (Some(mq), Some(ms)) = (measured.get_mut(m), sigma.get_mut(m)) {
                        // The inverse solver's flux of a dark face scatters about 0; absorbed flux cannot be
                        // negative, and the problem rejects it, so clamp.
                        *mq = q.max(zero);
                        *ms = s;
                    }
                    used.insert(m);
                }
                Aligned::Excluded(reason) => {
                    if let Some(e) = exclusions.get_mut(m) {
                        *e = Some(reason);
                    }
                }
            }
        }
        used
    }

    /// The epoch at `t_s`: the flux context and whether the spacecraft is in shadow. Not inlined, so that the
    /// f64 orbit, Sun and geometry temporaries are off the stack before the solve (a microcontroller's budget).
    #[inline(never)]
    fn epoch(&self, t_s: f64) -> Result<(EpochContext<T, Q>, bool), EstimatorError> {
        let geometry = self.provider.geometry(t_s)?;
        let ctx = self.provider.context_with_capacity::<T, Q>(&geometry)?;
        Ok((ctx, geometry.in_shadow))
    }

    /// The outlier round of [`Estimator::estimate`] (see [`HealthConfig::outlier_sigma`]): when a residual of
    /// the run in `slot` (already assembled into the sink) is far outside its uncertainty, re-solves with each used
    /// channel left out once and keeps the subset whose fit is consistent, marking the channel left out an
    /// outlier. The trials reuse `slot`: the estimate of the run to keep is always in the sink (the caller's
    /// storage), so a microcontroller's stack holds one run record, not two. Not inlined, so that its state is on
    /// the stack only when the test fires.
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    fn outlier_round<U: Upset>(
        &mut self,
        ctx: &EpochContext<T, Q>,
        slot: &mut Option<Run<T>>,
        used: ChannelMask,
        exclusions: &[Option<Exclusion>; MAX_CHANNELS],
        warm_attitude: Option<Attitude<T>>,
        upset: &mut U,
        budget: &integrity::Budget,
        sink: &mut Sink<'_, T>,
    ) -> Result<(), EstimatorError> {
        let outlier_sigma = self.config.health.outlier_sigma;
        let (measured, sigma) = (sink.measured, sink.sigma);
        let Some(run) = slot.as_ref() else {
            return Ok(());
        };
        let (worst, total) = self.worst_z(run, used, measured, sigma);
        let k2 = outlier_sigma * outlier_sigma;
        if !(worst > outlier_sigma || total > k2) {
            return Ok(());
        }
        let starts = [warm_attitude.unwrap_or(run.solution_attitude), run.solution_attitude];
        // A best trial that passes the acceptance test below is assembled into the sink at once. Any later best
        // has a smaller normalised cost and passes too, so this keeps the same subset as holding the best apart
        // and testing it at the end.
        let (mut descents, mut evaluations) = (run.descents, run.evaluations);
        let mut best: Option<(usize, f64)> = None;
        for m in (0..self.count).filter(|&m| used.contains(m)) {
            let mut fewer = used;
            fewer.0 &= !(1u16 << m);
            // A subset whose normals no longer span 3-D is `NotEnoughSensors` from the solve: skipped.
            if self
                .solve_subset(
                    ctx, fewer, measured, sigma, exclusions, &starts, false, upset, budget, slot,
                )
                .is_err()
            {
                continue;
            }
            let Some(r2) = slot.as_ref() else {
                continue;
            };
            descents += r2.descents;
            evaluations += r2.evaluations;
            let (z, t2) = self.worst_z(r2, fewer, measured, sigma);
            if z <= outlier_sigma && best.is_none_or(|(_, bt)| t2 < bt) {
                best = Some((m, t2));
                // Accept only a clear improvement: the rest fits within its uncertainty and the normalised cost
                // falls fourfold.
                if t2 * 4.0 < total {
                    let mut marked = *exclusions;
                    if let Some(e) = marked.get_mut(m) {
                        *e = Some(Exclusion::Outlier);
                    }
                    self.assemble(r2, fewer, &marked, sink)?;
                }
            }
        }
        // The kept estimate counts the work of every trial.
        if let Ok(e) = sink.out {
            e.descents = descents;
            e.evaluations = evaluations;
        }
        Ok(())
    }

    /// The largest normalised residual |r_m| / s_m of a run over the channels in `mask` and the sum of their
    /// squares (see [`HealthConfig::outlier_sigma`]).
    fn worst_z(
        &self,
        run: &Run<T>,
        mask: ChannelMask,
        measured: &[T; MAX_CHANNELS],
        sigma: &[T; MAX_CHANNELS],
    ) -> (f64, f64) {
        let h = &self.config.health;
        let (mut worst, mut total) = (0.0f64, 0.0f64);
        for (k, m) in (0..self.count).filter(|&m| mask.contains(m)).enumerate() {
            let r = run.residuals.get(k).copied().map(to_f64).unwrap_or(0.0);
            let q = measured.get(m).copied().map(to_f64).unwrap_or(0.0);
            let s = sigma.get(m).copied().map(to_f64).unwrap_or(0.0);
            let z = libm::fabs(r) / h.channel_sigma_w_m2(q, s);
            worst = worst.max(z);
            total += z * z;
        }
        (worst, total)
    }

    /// The plates of the channels in `mask`, packed in channel order, and their number, written to `out` (`None`
    /// for an empty set); the slots after them repeat the first and are never used. Written in place, not
    /// returned, so that the 16 plates are not copied on a microcontroller's stack.
    fn plates(&self, mask: ChannelMask, out: &mut Option<([Plate<T>; MAX_CHANNELS], usize)>) {
        let mut selected = self
            .channels
            .as_ref()
            .iter()
            .enumerate()
            .take(self.count)
            .filter_map(|(m, ch)| ch.as_ref().filter(|_| mask.contains(m)).map(Channel::plate));
        let Some(first) = selected.next() else {
            *out = None;
            return;
        };
        let (plates, n) = out.insert(([*first; MAX_CHANNELS], 1usize));
        for p in selected {
            if let Some(slot) = plates.get_mut(*n) {
                *slot = *p;
                *n += 1;
            }
        }
    }

    /// The values `f(m)` of the channels in `mask`, packed in channel order (the order of
    /// [`Estimator::plates`]); the slots after them are zero.
    fn packed(&self, mask: ChannelMask, f: impl Fn(usize) -> T) -> [T; MAX_CHANNELS] {
        let mut out = [T::zero(); MAX_CHANNELS];
        for (slot, m) in out.iter_mut().zip((0..self.count).filter(|&m| mask.contains(m))) {
            *slot = f(m);
        }
        out
    }

    // The measured fluxes and their σ_q travel side by side; a struct for the pair would only rename them.
    #[allow(clippy::too_many_arguments)]
    fn solve_subset<U: Upset>(
        &mut self,
        ctx: &EpochContext<T, Q>,
        mask: ChannelMask,
        measured: &[T; MAX_CHANNELS],
        sigma: &[T; MAX_CHANNELS],
        exclusions: &[Option<Exclusion>; MAX_CHANNELS],
        starts: &[Attitude<T>],
        cold: bool,
        upset: &mut U,
        budget: &integrity::Budget,
        out: &mut Option<Run<T>>,
    ) -> Result<(), EstimatorError> {
        let mut selected = None;
        self.plates(mask, &mut selected);
        let Some((plates, n)) = selected.as_ref().map(|(p, n)| (p, *n)) else {
            return Err(EstimatorError::NotEnoughSensors {
                usable: 0,
                smallest_eigenvalue: 0.0,
                exclusions: *exclusions,
            });
        };
        let smallest = span(plates.get(..n).unwrap_or(&[]), n);
        if n < 3 || !(smallest > SPAN_TOLERANCE) {
            return Err(EstimatorError::NotEnoughSensors {
                usable: n,
                smallest_eigenvalue: if n < 3 { 0.0 } else { smallest },
                exclusions: *exclusions,
            });
        }
        let at = |a: &[T; MAX_CHANNELS], m: usize| a.get(m).copied().unwrap_or(T::zero());
        let q = self.packed(mask, |m| at(measured, m));
        // σ_m (issue 12): with a noise model, the model combined with the inverse solver's own σ_q, for the
        // weighted fit and its bound; without one, the channel uncertainty of the outlier test, for the bound and
        // verdict of the unweighted fit.
        let (noise, health) = (self.config.solver.noise, &self.config.health);
        let s = self.packed(mask, |m| {
            let (v, sq) = (at(measured, m), at(sigma, m));
            match noise {
                Some(noise) => noise.sigma_with(v, sq),
                None => nalgebra::convert(health.channel_sigma_w_m2(to_f64(v), to_f64(sq))),
            }
        });
        let (Some(plates), Some(q)) = (plates.get(..n), q.get(..n)) else {
            return Err(EstimatorError::TooManyChannels { max: MAX_CHANNELS });
        };
        let plain = PlateModel::new(ctx, plates);
        let model = integrity::Hooked::new(&plain, upset, budget);
        // Each problem is built in the frame that uses it (a problem carries σ, weights and scales for
        // MAX_SENSORS rows: a microcontroller's stack holds one at a time).
        let Some(s) = s.get(..n) else {
            return Err(EstimatorError::TooManyChannels { max: MAX_CHANNELS });
        };
        self.solve_problem(&model, q, s, starts, cold, out)?;
        self.finish_run(&model, q, starts, n, out)
    }

    /// The restart solve of a subset (`cold`: the cold restarts, else the warm ones) on the problem of `measured`,
    /// weighted by `sigma` when given, written to `out` as a run without continuity preference or residuals (see
    /// [`Estimator::finish_run`]). Not inlined, so that the problem and the solver configuration's copy are on
    /// the stack only during the solve.
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    fn solve_problem<M: FluxModel<T>>(
        &mut self,
        model: &M,
        measured: &[T],
        sigma: &[T],
        starts: &[Attitude<T>],
        cold: bool,
        out: &mut Option<Run<T>>,
    ) -> Result<(), EstimatorError> {
        let weighted = self.config.solver.noise.is_some();
        let problem = if weighted {
            Problem::with_noise(model, measured, sigma)
        } else {
            Problem::new(model, measured)
        }
        .map_err(EstimatorError::Attitude)?;
        let problem = &problem;
        let mut cfg = self.config.solver;
        cfg.restarts = if cold {
            self.config.cold_restarts.max(1)
        } else {
            self.config.warm_restarts
        };
        // The run is built in the caller's slot and the solver writes its solution there (one 0.6 KB solution
        // less on a microcontroller's stack during the descents).
        fresh_run(out);
        let Some(run) = out.as_mut() else {
            return Err(EstimatorError::Attitude(AttitudeError::NoStarts));
        };
        let solved = match cfg.policy {
            Policy::Faithful => {
                let solved = solve_faithful_into(problem, &cfg, starts, &mut self.rng, &mut run.solution);
                // The bound and verdict (issue 12) need the eigen-solver, which a small firmware leaves out.
                #[cfg(feature = "confidence")]
                let solved = solved.and_then(|()| {
                    if weighted {
                        qualify_solution(problem, &cfg, &mut run.solution)
                    } else {
                        qualify_under(model, measured, sigma, &cfg, &mut run.solution)
                    }
                });
                solved
            }
            #[cfg(feature = "smart-policy")]
            Policy::Smart { .. } => solve(problem, &cfg, starts, &mut self.rng).map(|s| run.solution = s),
            #[cfg(not(feature = "smart-policy"))]
            Policy::Smart { .. } => return Err(EstimatorError::PolicyUnavailable { policy: cfg.policy }),
        };
        if let Err(e) = solved {
            return Err(EstimatorError::Attitude(e));
        }
        run.solution_attitude = run.solution.attitude;
        run.descents = run.solution.restarts;
        run.evaluations = run.solution.evaluations;
        Ok(())
    }

    /// Completes the subset's run in `out` from its solution: the continuity preference
    /// ([`EstimatorConfig::prefer_continuity`]) and the residuals at the reported attitude (on an error the run's
    /// contents are unspecified). Not inlined, so that its evaluation is never on the stack during the solve.
    #[inline(never)]
    fn finish_run<M: FluxModel<T>>(
        &self,
        model: &M,
        measured: &[T],
        starts: &[Attitude<T>],
        n: usize,
        out: &mut Option<Run<T>>,
    ) -> Result<(), EstimatorError> {
        let cfg = &self.config.solver;
        let Some(run) = out.as_mut() else {
            return Err(EstimatorError::Attitude(AttitudeError::NoStarts));
        };
        let solution = &mut run.solution;
        let mut continuity = false;
        if let (true, true, Some(prev)) = (self.config.prefer_continuity, solution.ambiguous, starts.first()) {
            let floor = cfg.ambiguity_floor_w2_m4 * nalgebra::convert::<f64, T>(n as f64);
            let threshold = cfg.ambiguity_ratio * solution.cost + floor;
            let closest = solution
                .candidates()
                .filter(|c| c.cost <= threshold)
                .min_by(|a, b| {
                    let (da, db) = (a.attitude.rotation_angle_to(prev), b.attitude.rotation_angle_to(prev));
                    da.partial_cmp(&db).unwrap_or(core::cmp::Ordering::Equal)
                })
                .copied();
            if let Some(c) = closest {
                if c.attitude.rotation_angle_to(&solution.attitude) > cfg.merge_angle_rad {
                    solution.attitude = c.attitude;
                    solution.cost = c.cost;
                    solution.quaternion = c.attitude.quaternion();
                    continuity = true;
                }
            }
        }
        // The residuals are those of the unweighted functional (W/m², what the outlier test normalises).
        let problem = Problem::new(model, measured).map_err(EstimatorError::Attitude)?;
        let eval = problem.evaluate(&solution.attitude).map_err(EstimatorError::Attitude)?;
        run.solution_attitude = run.solution.attitude;
        run.continuity = continuity;
        run.residuals = eval.residual;
        Ok(())
    }
}

impl<T, R, const Q: usize, C> Estimator<T, R, Q, C>
where
    T: RealField + Copy,
    R: RngCore + Clone,
    C: AsRef<[Option<Channel<T>>]> + AsMut<[Option<Channel<T>>]>,
{
    /// Estimates at [`Estimator::aligned_time`].
    pub fn estimate_latest(&mut self) -> Result<Estimate<T>, EstimatorError> {
        let t = self.aligned_time().ok_or(EstimatorError::NoEstimates)?;
        self.estimate(t)
    }

    /// Estimates the attitude at `t_s`. See the module docs for alignment, exclusion, warm starts and upset
    /// protection.
    pub fn estimate(&mut self, t_s: f64) -> Result<Estimate<T>, EstimatorError> {
        self.estimate_with_upset(t_s, &mut NoUpset)
    }

    /// [`Estimator::estimate`] writing the result into `out`, the caller's storage: an [`Estimate`] is about
    /// 0.8 KB (f32), which a microcontroller application keeps in static RAM rather than receive by value on
    /// its stack.
    pub fn estimate_into(&mut self, t_s: f64, out: &mut Result<Estimate<T>, EstimatorError>) {
        self.estimate_with_upset_into(t_s, &mut NoUpset, out);
    }
}

/// [`qualify`] in its own frame: its evaluation and information matrix are on the stack only after the solve,
/// not through the descents (a microcontroller's stack).
#[cfg(feature = "confidence")]
#[inline(never)]
fn qualify_solution<T: RealField + Copy, M: FluxModel<T>>(
    problem: &Problem<'_, T, M>,
    config: &RestartConfig<T>,
    solution: &mut Solution<T>,
) -> Result<(), AttitudeError> {
    qualify(problem, config, solution)
}

/// Where an estimate goes: the epoch's facts that every estimate of it shares, the aligned inputs, and the
/// caller's storage for the estimate and the warm start it leaves.
struct Sink<'a, T> {
    t_s: f64,
    newest: f64,
    in_shadow: bool,
    start: StartKind,
    measured: &'a [T; MAX_CHANNELS],
    sigma: &'a [T; MAX_CHANNELS],
    previous: &'a mut Option<Previous<T>>,
    out: &'a mut Result<Estimate<T>, EstimatorError>,
}

/// The bound and verdict of an unweighted solution under the per-channel uncertainty `sigma` (W/m², one per
/// measurement): every candidate's J_w = Σ (r_m/σ_m)² is recomputed under `sigma` (best first, as the solver
/// ranked them), then [`qualify`] on the problem weighted by `sigma`. σ̂ from the residual would have only M − n
/// degrees of freedom (3 for six sensors): too unsteady to vouch for an estimate, and blind to the model's
/// systematic errors, which `sigma`'s model allowance carries. A `sigma` that cannot weight (a zero entry, with a
/// zero model floor) leaves the residual's σ̂. Not inlined (its records are off the stack during the descents).
#[cfg(feature = "confidence")]
#[inline(never)]
fn qualify_under<T: RealField + Copy, M: FluxModel<T>>(
    model: &M,
    measured: &[T],
    sigma: &[T],
    config: &RestartConfig<T>,
    solution: &mut Solution<T>,
) -> Result<(), AttitudeError> {
    let Ok(weighted) = Problem::with_noise(model, measured, sigma) else {
        return match Problem::new(model, measured) {
            Ok(plain) => qualify(&plain, config, solution),
            Err(e) => Err(e),
        };
    };
    let mut evaluation = crate::attitude::Evaluation::empty();
    for c in solution.candidates.iter_mut().flatten() {
        weighted.evaluate_into(&c.attitude, &mut evaluation)?;
        c.weighted_cost = evaluation.cost;
    }
    solution.evaluations += solution.candidate_count;
    qualify(&weighted, config, solution)?;
    for (c, &lr) in solution
        .candidates
        .iter_mut()
        .flatten()
        .zip(solution.verdict.likelihood_ratio.iter())
    {
        c.likelihood_ratio = lr;
    }
    Ok(())
}

/// An empty run in `out`, ready for the solver to write into. Not inlined: the run's temporary is on the stack
/// only here, not through the solve.
#[inline(never)]
fn fresh_run<T: RealField + Copy>(out: &mut Option<Run<T>>) {
    *out = Some(Run {
        solution: Solution::unsolved(),
        continuity: false,
        solution_attitude: Attitude {
            pitch: T::zero(),
            yaw: T::zero(),
            roll: T::zero(),
        },
        residuals: [T::zero(); MAX_SENSORS],
        descents: 0,
        evaluations: 0,
    });
}

/// J (W²/m⁴) of `attitude` against `measured`, over `plates` (the same length) in the epoch `ctx`.
fn residual_cost<T: RealField + Copy, const Q: usize>(
    ctx: &EpochContext<T, Q>,
    plates: &[Plate<T>],
    measured: &[T],
    attitude: &Attitude<T>,
) -> Result<T, EstimatorError> {
    let model = PlateModel::new(ctx, plates);
    let problem = Problem::new(&model, measured).map_err(EstimatorError::Attitude)?;
    Ok(problem.evaluate(attitude).map_err(EstimatorError::Attitude)?.cost)
}

/// One solve over a subset.
#[derive(Clone, Copy)]
struct Run<T> {
    solution: Solution<T>,
    /// The continuity preference replaced the lowest-J candidate.
    continuity: bool,
    solution_attitude: Attitude<T>,
    /// Residuals in packed order.
    residuals: [T; MAX_SENSORS],
    descents: usize,
    evaluations: usize,
}

/// The smallest eigenvalue of Σ N Nᵀ over the plates, computed in `T` (as the attitude problem's own check: on
/// an FPU without double precision an f64 eigen-solve would cost more than a warm descent) and reported as f64.
#[inline(never)]
fn span<T: RealField + Copy>(plates: &[Plate<T>], n: usize) -> f64 {
    if n < 3 {
        return 0.0;
    }
    let mut s = Matrix3::<T>::zeros();
    for p in plates {
        let v = p.normal_body();
        s += v * v.transpose();
    }
    s.symmetric_eigenvalues()
        .iter()
        .map(|&e| to_f64(e))
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_integrity;
