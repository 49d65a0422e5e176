//! Online inverse heat conduction: the absorbed external flux q_abs,ext (1.12) from plate temperatures.
//!
//! One method serves both plates: Beck's **sequential function specification** (Beck, Blackwell & St. Clair,
//! *Inverse Heat Conduction*, 1985, ch. 4–5) on the finite-volume model of [`crate::sensor::slab`]:
//!
//! * N = 1 is the lumped plate; its inverse is (1.8) with a regularised derivative (the estimator [`LumpedBeck`]);
//! * N > 1 is the boundary inverse problem (1.10)–(1.11) for the thick plate ([`SequentialBeck`]).
//!
//! Each update assumes the flux constant over the next r sample intervals ("function specification"), linearises
//! the model about the current state (re-linearised every step, so c(T), λ(T) and ε σ T⁴ are followed), fits
//! that constant to the r future readings by least squares, keeps it for the first interval only and advances
//! the state with the full nonlinear model. The output excludes the plate's own emission, as (1.12) requires:
//! the model radiates ε σ T⁴ itself.
//!
//! r is the regulariser: the estimate's noise falls like r^{-3/2} while its latency grows like r, and
//! [`choose_future_steps`] picks the smallest r whose predicted σ_q meets a target, from σ_T. See
//! `docs/IHCP.md` for the derivation, the noise-versus-lag trade-off and the measured performance.
//!
//! Every sample is screened ([`Flags`]): NaN, out-of-range temperatures, stale or non-monotone timestamps and
//! temperature steps larger than the physics allows are rejected and reported; gaps and extrapolated material
//! properties are flagged on the estimates they affect.

use core::fmt;

use crate::sensor::SensorError;

pub mod beck;

pub use beck::{
    choose_future_steps, BeckConfig, FluxEstimate, LumpedBeck, PlateEstimator, PushOutcome, Sample, SequentialBeck,
    PLATE_R_MAX, PLATE_SLAB_NODES,
};

/// Bit flags describing a sample or an estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Flags(pub u16);

impl Flags {
    /// No flag.
    pub const NONE: Flags = Flags(0);
    /// The sample was rejected and did not enter the estimator.
    pub const REJECTED: Flags = Flags(1);
    /// A time or temperature was NaN or infinite.
    pub const NON_FINITE: Flags = Flags(1 << 1);
    /// A temperature was outside the configured plausible range.
    pub const OUT_OF_RANGE: Flags = Flags(1 << 2);
    /// A timestamp went backwards.
    pub const NON_MONOTONE_TIME: Flags = Flags(1 << 3);
    /// A timestamp repeated the previous one (stale sample).
    pub const STALE_TIME: Flags = Flags(1 << 4);
    /// A temperature step exceeded what the largest plausible flux can cause in the elapsed time.
    pub const IMPOSSIBLE_STEP: Flags = Flags(1 << 5);
    /// The interval before this sample was longer than the configured gap factor × nominal step.
    pub const TIME_GAP: Flags = Flags(1 << 6);
    /// The model temperature is outside the material tables (properties extrapolated).
    pub const PROPERTY_EXTRAPOLATED: Flags = Flags(1 << 7);
    /// The estimated flux exceeds the configured plausible magnitude.
    pub const FLUX_IMPLAUSIBLE: Flags = Flags(1 << 8);
    /// The estimator is still settling after (re)initialisation; σ_q does not yet describe the error.
    pub const WARMUP: Flags = Flags(1 << 9);
    /// The estimator re-initialised itself (after repeated rejections or a numerical failure).
    pub const RESET: Flags = Flags(1 << 10);

    /// Whether every bit of `other` is set.
    pub const fn contains(self, other: Flags) -> bool {
        self.0 & other.0 == other.0
    }

    /// The union of two flag sets.
    pub const fn union(self, other: Flags) -> Flags {
        Flags(self.0 | other.0)
    }

    /// Whether no flag is set.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }
}

impl core::ops::BitOr for Flags {
    type Output = Flags;
    fn bitor(self, rhs: Flags) -> Flags {
        self.union(rhs)
    }
}

impl core::ops::BitOrAssign for Flags {
    fn bitor_assign(&mut self, rhs: Flags) {
        *self = self.union(rhs);
    }
}

/// Errors of the ihcp module (configuration; bad samples are flagged, not errors).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IhcpError {
    /// The sensor model could not be built.
    Sensor(SensorError),
    /// The number of future steps r is outside 1..=R.
    FutureSteps {
        /// Requested r.
        requested: usize,
        /// Capacity R of the estimator type.
        capacity: usize,
    },
    /// A configuration number is not positive and finite (or a range is empty).
    InvalidConfig {
        /// Which field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
}

impl From<SensorError> for IhcpError {
    fn from(e: SensorError) -> Self {
        IhcpError::Sensor(e)
    }
}

impl fmt::Display for IhcpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            IhcpError::Sensor(e) => write!(f, "sensor model: {e}"),
            IhcpError::FutureSteps { requested, capacity } => {
                write!(f, "future steps r = {requested} outside 1..={capacity}")
            }
            IhcpError::InvalidConfig { field, value } => write!(f, "invalid configuration: {field} = {value}"),
        }
    }
}

#[cfg(test)]
mod tests;
