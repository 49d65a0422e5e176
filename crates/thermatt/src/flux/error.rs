//! The flux module's error type.

use core::fmt;

/// Errors of the flux models. Every variant carries the offending values (as f64).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FluxError {
    /// The quadrature albedo model was asked of an epoch context without room for its node table.
    QuadratureUnavailable {
        /// The context's table capacity.
        capacity: usize,
        /// The nodes the rule needs.
        needed: usize,
    },
    /// A plate normal is zero, NaN or infinite.
    DegenerateNormal {
        /// Euclidean norm of the normal as given (NaN if a component is NaN).
        norm: f64,
    },
    /// The cosines of the direction angles (α_N, β_N, γ_N) (1.13) do not form a unit vector within
    /// [`super::plate::DIRECTION_COSINE_TOLERANCE`].
    DirectionCosinesNotUnit {
        /// ‖(cos α_N, cos β_N, cos γ_N)‖.
        norm: f64,
    },
    /// A_S is not in [0, 1].
    AbsorptivityOutOfRange {
        /// The solar absorptivity A_S as given.
        absorptivity: f64,
    },
    /// ε is not in [0, 1].
    EmissivityOutOfRange {
        /// The infrared emissivity ε as given.
        emissivity: f64,
    },
    /// The sensor list is empty.
    EmptySensorList,
    /// The output slice does not have one element per sensor.
    LengthMismatch {
        /// Number of sensors.
        sensors: usize,
        /// Number of output slots.
        outputs: usize,
    },
    /// The Sun direction is zero, NaN or infinite.
    DegenerateSunVector {
        /// Its Euclidean norm.
        norm: f64,
    },
    /// The equatorial-to-orbital matrix B is not orthonormal within 1e-9 (or holds NaN).
    NotARotation {
        /// The largest element of |BBᵀ − I|.
        orthogonality_error: f64,
    },
    /// The orbit radius is not above the reflecting radius R̄, or a radius is not finite and positive.
    InsidePlanet {
        /// Orbit radius r = R + H (m).
        radius_m: f64,
        /// Reflecting radius R̄ (m).
        reflecting_radius_m: f64,
    },
    /// The solar flux S is negative, NaN or infinite.
    InvalidSolarFlux {
        /// S as given (W/m²).
        solar_flux_w_m2: f64,
    },
    /// The planet's albedo A_α is not in [0, 1].
    AlbedoOutOfRange {
        /// A_α as given.
        albedo: f64,
    },
    /// The Mars-type IR constants C₁, C₂ (1.82) are negative or not finite.
    InvalidIrConstants {
        /// C₁ (W/m²).
        night_w_m2: f64,
        /// C₂ (W/m²).
        day_w_m2: f64,
    },
    /// An attitude angle is NaN or infinite.
    NonFiniteAttitude {
        /// Pitch ϑ (rad).
        pitch_rad: f64,
        /// Yaw ψ (rad).
        yaw_rad: f64,
        /// Roll γ (rad).
        roll_rad: f64,
    },
}

impl fmt::Display for FluxError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            FluxError::QuadratureUnavailable { capacity, needed } => write!(
                f,
                "quadrature albedo needs a {needed}-node table; this epoch context holds {capacity} (use EpochContext, not CompactEpochContext)"
            ),
            FluxError::DegenerateNormal { norm } => write!(f, "degenerate plate normal (norm {norm})"),
            FluxError::DirectionCosinesNotUnit { norm } => write!(
                f,
                "direction cosines (cos α_N, cos β_N, cos γ_N) have norm {norm}, not 1"
            ),
            FluxError::AbsorptivityOutOfRange { absorptivity } => {
                write!(f, "absorptivity A_S = {absorptivity} is not in [0, 1]")
            }
            FluxError::EmissivityOutOfRange { emissivity } => {
                write!(f, "emissivity ε = {emissivity} is not in [0, 1]")
            }
            FluxError::EmptySensorList => f.write_str("the sensor list is empty"),
            FluxError::LengthMismatch { sensors, outputs } => {
                write!(f, "{sensors} sensors but {outputs} output slots")
            }
            FluxError::DegenerateSunVector { norm } => write!(f, "degenerate Sun direction (norm {norm})"),
            FluxError::NotARotation { orthogonality_error } => write!(
                f,
                "the equatorial-to-orbital matrix is not a rotation (max |BBᵀ − I| = {orthogonality_error})"
            ),
            FluxError::InsidePlanet {
                radius_m,
                reflecting_radius_m,
            } => write!(
                f,
                "orbit radius {radius_m} m is not above the reflecting radius {reflecting_radius_m} m"
            ),
            FluxError::InvalidSolarFlux { solar_flux_w_m2 } => {
                write!(f, "solar flux {solar_flux_w_m2} W/m² is negative or not finite")
            }
            FluxError::AlbedoOutOfRange { albedo } => write!(f, "albedo A_α = {albedo} is not in [0, 1]"),
            FluxError::InvalidIrConstants { night_w_m2, day_w_m2 } => write!(
                f,
                "planet-IR constants C₁ = {night_w_m2} W/m², C₂ = {day_w_m2} W/m² must be finite and ≥ 0"
            ),
            FluxError::NonFiniteAttitude {
                pitch_rad,
                yaw_rad,
                roll_rad,
            } => write!(
                f,
                "non-finite attitude: pitch {pitch_rad} rad, yaw {yaw_rad} rad, roll {roll_rad} rad"
            ),
        }
    }
}
