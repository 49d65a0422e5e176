//! Orbits (§1.3): Keplerian elements from the dissertation's inputs, Kepler's equation, and TLE orbits via SGP4.
//!
//! Both orbit kinds produce the same [`OrbitState`], which is what the flux geometry consumes: the matrix B
//! (rows n, r, b in equatorial components, (1.20)), the radial unit vector, the radius and the altitude.
//!
//! * [`kepler`]: Kepler's equation (1.33–1.37) and [`KeplerOrbit`], the two-body orbit the dissertation uses,
//!   built from perigee and apogee altitudes, Ω, i and ω, positioned by argument of latitude u or by time since
//!   the ascending node.
//! * [`tle`]: [`TleOrbit`], an SGP4 orbit from a two-line element set at a UTC epoch.
//!
//! ## Symbols
//!
//! | identifier | symbol | meaning (units) |
//! |---|---|---|
//! | `perigee_altitude_m`, `apogee_altitude_m` | H_π, H_a | altitudes above the mean radius R (m) |
//! | `perigee_radius_m`, `apogee_radius_m` | r_p, r_a | R + H_π, R + H_a (m) |
//! | `semi_major_axis_m` | a | (r_p + r_a)/2 (m) |
//! | `eccentricity` | e | (r_a − r_p)/(r_a + r_p) |
//! | `semi_latus_rectum_m` | p | a(1 − e²) (m) |
//! | `mean_motion_rad_s` | n | √(μ/a³) (rad/s) |
//! | `raan_rad` | Ω | right ascension of the ascending node (rad) |
//! | `inclination_rad` | i | inclination (rad) |
//! | `arg_perigee_rad` | ω | argument of perigee (rad) |
//! | `true_anomaly_rad` | ν | true anomaly (rad) |
//! | `arg_latitude_rad` | u | ω + ν (rad) |
//! | `eccentric_anomaly_rad`, `mean_anomaly_rad` | E, M | M = E − e sin E (rad) |
//!
//! Departures from the printed equations are listed in `docs/DEVIATIONS.orbit.md`.

use core::fmt;
use nalgebra::{Matrix3, Vector3};

use crate::planet::Planet;
use crate::time::TimeError;

pub mod kepler;
pub mod tle;

pub use kepler::{eccentric_anomaly, KeplerOrbit, OrbitElements};
pub use tle::TleOrbit;

/// The spacecraft's position on its orbit, in the planet's equatorial frame XYZ (for a TLE orbit: TEME, see
/// [`tle`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitState {
    /// Position vector (m).
    pub position_m: Vector3<f64>,
    /// Velocity vector (m/s).
    pub velocity_m_s: Vector3<f64>,
    /// Orbit radius |r| (m).
    pub radius_m: f64,
    /// Altitude above the planet's mean radius, |r| − R (m).
    pub altitude_m: f64,
    /// Radial unit vector r̂ (row 1 of B).
    pub radial_eq: Vector3<f64>,
    /// Transversal unit vector n̂: in the orbit plane, perpendicular to r̂, toward the motion (row 0 of B).
    pub transversal_eq: Vector3<f64>,
    /// The matrix B (1.20): rows n, r, b = n × r in equatorial components; `v_orb = B · v_eq`.
    pub b_matrix: Matrix3<f64>,
    /// Argument of latitude u = ω + ν (rad, [0, 2π)); `None` for a TLE orbit.
    pub arg_latitude_rad: Option<f64>,
    /// True anomaly ν (rad, [0, 2π)); `None` for a TLE orbit.
    pub true_anomaly_rad: Option<f64>,
}

/// The input that an [`OrbitError::NonFinite`] names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OrbitInput {
    /// Perigee altitude H_π.
    PerigeeAltitude,
    /// Apogee altitude H_a.
    ApogeeAltitude,
    /// Right ascension of the ascending node Ω.
    Raan,
    /// Inclination i.
    Inclination,
    /// Argument of perigee ω.
    ArgPerigee,
    /// Argument of latitude u.
    ArgLatitude,
    /// True anomaly ν.
    TrueAnomaly,
    /// Mean anomaly M.
    MeanAnomaly,
    /// Eccentric anomaly E.
    EccentricAnomaly,
    /// Time since the ascending node.
    TimeSinceNode,
    /// Minutes since a TLE epoch.
    MinutesSinceEpoch,
}

impl OrbitInput {
    fn name(self) -> &'static str {
        match self {
            OrbitInput::PerigeeAltitude => "perigee altitude",
            OrbitInput::ApogeeAltitude => "apogee altitude",
            OrbitInput::Raan => "RAAN",
            OrbitInput::Inclination => "inclination",
            OrbitInput::ArgPerigee => "argument of perigee",
            OrbitInput::ArgLatitude => "argument of latitude",
            OrbitInput::TrueAnomaly => "true anomaly",
            OrbitInput::MeanAnomaly => "mean anomaly",
            OrbitInput::EccentricAnomaly => "eccentric anomaly",
            OrbitInput::TimeSinceNode => "time since the ascending node",
            OrbitInput::MinutesSinceEpoch => "minutes since the TLE epoch",
        }
    }
}

/// What was wrong with a TLE, as reported by the `sgp4` parser (mirrors `sgp4::TleErrorWhat`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TleErrorKind {
    /// The line's checksum digit (column 69) does not match.
    BadChecksum,
    /// A line is not 69 characters long.
    BadLength,
    /// Line 1 does not start with `1`, or line 2 with `2`.
    BadFirstCharacter,
    /// A float field does not parse.
    ExpectedFloat,
    /// A float field with an assumed decimal point does not parse.
    ExpectedFloatWithAssumedDecimalPoint,
    /// An integer field does not parse.
    ExpectedInteger,
    /// The catalogue number is neither numeric nor Alpha-5.
    ExpectedAlpha5,
    /// A separator column is not a space.
    ExpectedSpace,
    /// A string field does not parse.
    ExpectedString,
    /// An assumed-decimal-point float field is too long.
    FloatWithAssumedDecimalPointTooLong,
    /// The two lines carry different catalogue numbers.
    NoradIdMismatch,
    /// The classification character is not U, C or S.
    UnknownClassification,
    /// The epoch year/day do not form a date.
    InvalidEpochDate,
    /// The epoch day fraction does not form a time of day.
    InvalidEpochTime,
    /// A kind this crate does not know (a newer `sgp4`).
    Other,
}

/// Which TLE line an error was found on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TleLine {
    /// Line 1.
    Line1,
    /// Line 2.
    Line2,
    /// The lines disagree with each other.
    Both,
    /// Not reported.
    Unknown,
}

/// Why SGP4 could not build its constants from the elements (mirrors `sgp4::ElementsError`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TleElementsError {
    /// The Kozai mean motion derived from the elements is negative.
    NegativeKozaiMeanMotion,
    /// The Brouwer mean motion derived from the elements is negative.
    NegativeBrouwerMeanMotion,
    /// The epoch eccentricity is outside [0, 1).
    OutOfRangeEpochEccentricity {
        /// The eccentricity.
        eccentricity: f64,
    },
}

/// Why SGP4 propagation failed (mirrors `sgp4::Error`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TlePropagationError {
    /// The propagated eccentricity left [0, 1) before third-body perturbations.
    OutOfRangeEccentricity {
        /// The eccentricity.
        eccentricity: f64,
    },
    /// The propagated eccentricity left [0, 1) after third-body perturbations.
    OutOfRangePerturbedEccentricity {
        /// The eccentricity.
        eccentricity: f64,
    },
    /// The propagated semi-latus rectum is negative (the orbit has decayed).
    NegativeSemiLatusRectum,
}

/// Errors of the orbit module.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OrbitError {
    /// An input is NaN or infinite.
    NonFinite {
        /// Which input.
        input: OrbitInput,
        /// Its value.
        value: f64,
    },
    /// The perigee is not above the planet's surface (H_π ≤ 0, i.e. r_p ≤ R).
    PerigeeBelowSurface {
        /// Perigee altitude H_π (m).
        perigee_altitude_m: f64,
        /// Planet mean radius R (m).
        mean_radius_m: f64,
    },
    /// The apogee altitude is below the perigee altitude.
    ApogeeBelowPerigee {
        /// Apogee altitude H_a (m).
        apogee_altitude_m: f64,
        /// Perigee altitude H_π (m).
        perigee_altitude_m: f64,
    },
    /// The inclination is outside [0, π].
    InclinationOutOfRange {
        /// Inclination i (rad).
        inclination_rad: f64,
    },
    /// The planet's μ or mean radius is not a positive finite number.
    InvalidPlanet {
        /// μ (m³/s²).
        mu_m3_s2: f64,
        /// Mean radius R (m).
        mean_radius_m: f64,
    },
    /// The eccentricity is outside [0, 1) (or NaN).
    EccentricityOutOfRange {
        /// Eccentricity e.
        eccentricity: f64,
    },
    /// Kepler's equation did not converge within the iteration bound (never observed; kept as a guard).
    KeplerNotConverged {
        /// Mean anomaly M (rad).
        mean_anomaly_rad: f64,
        /// Eccentricity e.
        eccentricity: f64,
        /// Iterations spent.
        iterations: u32,
    },
    /// A TLE does not parse.
    TleParse {
        /// What was wrong.
        kind: TleErrorKind,
        /// On which line.
        line: TleLine,
        /// First column (0-based) of the offending field.
        start: usize,
        /// One past its last column.
        end: usize,
    },
    /// The TLE epoch is not a valid UTC epoch for this crate.
    TleEpoch {
        /// The time error.
        error: TimeError,
    },
    /// SGP4 could not initialise from the elements.
    TleElements {
        /// The SGP4 error.
        error: TleElementsError,
    },
    /// SGP4 propagation failed.
    TlePropagation {
        /// The SGP4 error.
        error: TlePropagationError,
        /// Minutes since the TLE epoch.
        minutes_since_epoch: f64,
    },
    /// The requested time is further from the TLE epoch than [`tle::MAX_MINUTES_FROM_EPOCH`].
    TleTooFarFromEpoch {
        /// Minutes since the TLE epoch.
        minutes_since_epoch: f64,
        /// The limit (minutes).
        limit_minutes: f64,
    },
    /// SGP4 returned a position inside the planet (a decayed or garbage element set).
    TleInsidePlanet {
        /// Orbit radius |r| (m).
        radius_m: f64,
        /// Planet mean radius (m).
        mean_radius_m: f64,
        /// Minutes since the TLE epoch.
        minutes_since_epoch: f64,
    },
    /// SGP4 returned a non-finite state, or a velocity along the radius, so n̂ is undefined.
    TleDegenerateState {
        /// Minutes since the TLE epoch.
        minutes_since_epoch: f64,
    },
    /// TLE orbits are Earth orbits; another planet was requested.
    TleRequiresEarth {
        /// The planet requested.
        planet: Planet,
    },
}

impl fmt::Display for OrbitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            OrbitError::NonFinite { input, value } => write!(f, "{} is not finite ({value})", input.name()),
            OrbitError::PerigeeBelowSurface {
                perigee_altitude_m,
                mean_radius_m,
            } => write!(
                f,
                "perigee altitude {perigee_altitude_m} m is not above the surface (mean radius {mean_radius_m} m)"
            ),
            OrbitError::ApogeeBelowPerigee {
                apogee_altitude_m,
                perigee_altitude_m,
            } => write!(
                f,
                "apogee altitude {apogee_altitude_m} m is below the perigee altitude {perigee_altitude_m} m"
            ),
            OrbitError::InclinationOutOfRange { inclination_rad } => {
                write!(f, "inclination {inclination_rad} rad is outside [0, π]")
            }
            OrbitError::InvalidPlanet {
                mu_m3_s2,
                mean_radius_m,
            } => write!(
                f,
                "planet constants must be positive: μ = {mu_m3_s2} m³/s², mean radius {mean_radius_m} m"
            ),
            OrbitError::EccentricityOutOfRange { eccentricity } => {
                write!(f, "eccentricity {eccentricity} is outside [0, 1)")
            }
            OrbitError::KeplerNotConverged {
                mean_anomaly_rad,
                eccentricity,
                iterations,
            } => write!(
                f,
                "Kepler's equation did not converge in {iterations} iterations (M = {mean_anomaly_rad} rad, \
                 e = {eccentricity})"
            ),
            OrbitError::TleParse { kind, line, start, end } => {
                write!(f, "TLE parse error: {kind:?} on {line:?}, columns {start}..{end}")
            }
            OrbitError::TleEpoch { error } => write!(f, "TLE epoch: {error}"),
            OrbitError::TleElements { error } => write!(f, "SGP4 cannot initialise from the TLE: {error:?}"),
            OrbitError::TlePropagation {
                error,
                minutes_since_epoch,
            } => write!(
                f,
                "SGP4 propagation failed {minutes_since_epoch} min from the TLE epoch: {error:?}"
            ),
            OrbitError::TleTooFarFromEpoch {
                minutes_since_epoch,
                limit_minutes,
            } => write!(
                f,
                "{minutes_since_epoch} min from the TLE epoch is beyond the {limit_minutes} min limit"
            ),
            OrbitError::TleInsidePlanet {
                radius_m,
                mean_radius_m,
                minutes_since_epoch,
            } => write!(
                f,
                "SGP4 position {minutes_since_epoch} min from the TLE epoch is inside the planet \
                 (radius {radius_m} m < {mean_radius_m} m)"
            ),
            OrbitError::TleDegenerateState { minutes_since_epoch } => write!(
                f,
                "SGP4 state {minutes_since_epoch} min from the TLE epoch is non-finite or radial"
            ),
            OrbitError::TleRequiresEarth { planet } => {
                write!(f, "TLE orbits are Earth orbits; {} was requested", planet.name())
            }
        }
    }
}

/// Checks that `value` is finite.
pub(crate) fn finite(input: OrbitInput, value: f64) -> Result<f64, OrbitError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(OrbitError::NonFinite { input, value })
    }
}

/// Wraps a finite angle into [0, 2π). `fmod` is exact, so this stays in range even for huge arguments.
pub(crate) fn wrap_two_pi(x: f64) -> f64 {
    let two_pi = core::f64::consts::TAU;
    let mut r = libm::fmod(x, two_pi); // r ∈ (−2π, 2π), exact
    if r < 0.0 {
        r += two_pi;
    }
    // Rounding of r + 2π can land exactly on 2π for tiny negative r.
    if r >= two_pi {
        0.0
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_two_pi_stays_in_range() {
        use core::f64::consts::TAU;
        for x in [
            0.0,
            1.0,
            -1.0,
            TAU,
            -TAU,
            -1e-300,
            1e300,
            -1e300,
            7.0 * TAU + 0.5,
            f64::MAX,
            -f64::MAX,
        ] {
            let r = wrap_two_pi(x);
            assert!((0.0..TAU).contains(&r), "{x} → {r}");
        }
        // Exact for moderate arguments: 7·2π + 0.5 ↦ 0.5 up to the rounding of 7·2π (~1e-15).
        assert!((wrap_two_pi(7.0 * TAU + 0.5) - 0.5).abs() < 1e-14);
        assert!((wrap_two_pi(-0.5) - (TAU - 0.5)).abs() < 1e-15);
    }

    #[test]
    fn errors_display_their_values() {
        extern crate std;
        use std::string::ToString;
        let msg = OrbitError::TlePropagation {
            error: TlePropagationError::NegativeSemiLatusRectum,
            minutes_since_epoch: 25.0,
        }
        .to_string();
        assert!(msg.contains("25") && msg.contains("NegativeSemiLatusRectum"), "{msg}");
        let msg = OrbitError::NonFinite {
            input: OrbitInput::Raan,
            value: f64::NAN,
        }
        .to_string();
        assert!(msg.contains("RAAN") && msg.contains("NaN"), "{msg}");
    }
}
