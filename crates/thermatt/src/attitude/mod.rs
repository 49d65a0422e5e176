//! The attitude solver (§2): least squares over (ϑ, ψ, γ) by conjugate directions with a vector step, and random
//! restarts over the definition ranges.
//!
//! * [`problem`]: the functional J (3.5) over a [`FluxModel`], with input validation.
//! * [`descent`]: one conjugate-direction descent, its safeguards and stopping rules.
//! * [`restarts`]: random restarts, the table of distinct minima, ambiguity and observability; the
//!   [`Policy`] (`Faithful` random restarts, or `Smart`: closed-form start, refinement, a few restarts).
//! * [`init`]: the closed-form initial attitude from the pair-difference of the fluxes (issue 10).
//! * [`noise`]: the flux-noise model σ_m = δ·q_m + σ₀ and the (robust) loss of the weighted fit (issue 12).
//! * [`confidence`]: the verdict *confident* / ambiguous from likelihood ratios, fit and predicted 1σ (issue 12).
//! * [`information`]: the Fisher information, the Cramér–Rao covariance and the weakly observed axis (issue 12).
//! * [`window`]: one attitude fitted jointly over a window of epochs (inertial, orbital or known rate).
//! * [`model`]: the physical model (epoch context + plates) behind the [`FluxModel`] trait.

pub mod confidence;
pub mod descent;
pub mod information;
pub mod init;
pub mod model;
pub mod noise;
pub mod problem;
pub mod restarts;
pub mod window;

pub use confidence::{assess, ConfidenceConfig, Doubt, Verdict};
pub use descent::{descend, Descent, DescentConfig, StopReason};
pub use information::{rotation_jacobian, Bound, Information};
pub use init::{initial_attitude, InitConfig, InitGeometry, Initial};
pub use model::PlateModel;
pub use noise::{Loss, NoiseModel};
pub use problem::{Evaluation, FluxModel, Observability, Problem, MAX_SENSORS};
pub use restarts::{
    qualify, solve, solve_faithful, solve_faithful_into, Candidate, Policy, RestartConfig, Solution,
    IRLS_WEIGHT_TOLERANCE, MAX_CANDIDATES, MAX_IRLS_PASSES,
};
pub use window::{Frame, Motion, Window, WindowConfig, WindowEpoch, WindowError, WindowFit, MAX_EPOCHS};

use core::fmt;

/// Errors of the attitude solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AttitudeError {
    /// Fewer than three sensors: three angles need at least three equations.
    TooFewSensors {
        /// Sensors given.
        count: usize,
    },
    /// More sensors than the fixed buffers hold.
    TooManySensors {
        /// Sensors given.
        count: usize,
        /// The capacity, [`MAX_SENSORS`].
        max: usize,
    },
    /// The measurement count differs from the sensor count.
    MeasurementCount {
        /// Measurements given.
        measurements: usize,
        /// Sensors in the model.
        sensors: usize,
    },
    /// A measured flux is NaN or infinite.
    NonFiniteFlux {
        /// Sensor index.
        sensor: usize,
        /// The value (W/m²).
        value_w_m2: f64,
    },
    /// A per-sensor flux noise σ is not finite and positive.
    InvalidSigma {
        /// Sensor index.
        sensor: usize,
        /// The value (W/m²).
        value_w_m2: f64,
    },
    /// A measured flux is negative; absorbed external flux cannot be.
    NegativeFlux {
        /// Sensor index.
        sensor: usize,
        /// The value (W/m²).
        value_w_m2: f64,
    },
    /// The sensor normals span fewer than three dimensions.
    NormalsDoNotSpan {
        /// The smallest eigenvalue of Σ N Nᵀ (a rank-deficient layout gives ≈ 0).
        smallest_eigenvalue: f64,
    },
    /// The model gave a non-finite flux, cost or gradient at an attitude.
    NonFiniteModel {
        /// Pitch (rad).
        pitch_rad: f64,
        /// Yaw (rad).
        yaw_rad: f64,
        /// Roll (rad).
        roll_rad: f64,
    },
    /// A step produced non-finite angles.
    NonFiniteStep,
    /// The physical flux model rejected its input.
    Flux(crate::flux::FluxError),
    /// Another flux model reported an error.
    Model {
        /// A static description from the model.
        what: &'static str,
    },
    /// No start was given and zero random restarts were requested.
    NoStarts,
    /// The closed-form initializer cannot run here (see [`init`]); the `Smart` policy falls back to random
    /// restarts.
    InitUnavailable {
        /// What is missing or degenerate.
        what: &'static str,
        /// The offending value (a count or a norm, as `what` says).
        value: f64,
    },
    /// A configuration parameter is out of its domain.
    InvalidParameter {
        /// Which parameter and its domain.
        what: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The Fisher information is singular over the determined angles: the measurement does not determine them.
    SingularInformation {
        /// Its condition number (infinite when an eigenvalue is zero).
        condition: f64,
    },
}

impl fmt::Display for AttitudeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            AttitudeError::TooFewSensors { count } => {
                write!(f, "{count} sensors given; at least 3 are needed for three angles")
            }
            AttitudeError::TooManySensors { count, max } => write!(f, "{count} sensors given; at most {max} supported"),
            AttitudeError::MeasurementCount { measurements, sensors } => {
                write!(f, "{measurements} measurements given for {sensors} sensors")
            }
            AttitudeError::NonFiniteFlux { sensor, value_w_m2 } => {
                write!(f, "measured flux of sensor {sensor} is not finite ({value_w_m2} W/m²)")
            }
            AttitudeError::InvalidSigma { sensor, value_w_m2 } => {
                write!(
                    f,
                    "flux noise sigma of sensor {sensor} must be finite and > 0 ({value_w_m2} W/m²)"
                )
            }
            AttitudeError::NegativeFlux { sensor, value_w_m2 } => {
                write!(f, "measured flux of sensor {sensor} is negative ({value_w_m2} W/m²)")
            }
            AttitudeError::NormalsDoNotSpan { smallest_eigenvalue } => write!(
                f,
                "sensor normals span fewer than 3 dimensions (smallest eigenvalue of ΣNNᵀ = {smallest_eigenvalue})"
            ),
            AttitudeError::NonFiniteModel {
                pitch_rad,
                yaw_rad,
                roll_rad,
            } => write!(
                f,
                "flux model is not finite at pitch {pitch_rad} rad, yaw {yaw_rad} rad, roll {roll_rad} rad"
            ),
            AttitudeError::NonFiniteStep => f.write_str("descent step produced non-finite angles"),
            AttitudeError::Flux(e) => write!(f, "flux model: {e}"),
            AttitudeError::Model { what } => write!(f, "flux model error: {what}"),
            AttitudeError::NoStarts => f.write_str("no starting point and zero restarts requested"),
            AttitudeError::InitUnavailable { what, value } => write!(f, "initializer unavailable: {what} ({value})"),
            AttitudeError::InvalidParameter { what, value } => write!(f, "{what} (got {value})"),
            AttitudeError::SingularInformation { condition } => {
                write!(f, "Fisher information is singular (condition number {condition})")
            }
        }
    }
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_init;
#[cfg(test)]
mod tests_weighted;
