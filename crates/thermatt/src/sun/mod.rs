//! The Sun direction and distance (§1.4.1): the dissertation's equinox model and a dated almanac model.
//!
//! Two models answer the same question — where is the Sun, seen from the planet's centre, in the planet's
//! equatorial frame XYZ (X toward the vernal equinox, Z along the spin axis), and how far away is it?
//!
//! | model | input | frame of the result | module |
//! |---|---|---|---|
//! | dissertation (1.43)–(1.49), corrected | days Δt since the vernal equinox | the planet's equator and equinox, fixed axes | [`equinox`] |
//! | almanac (Earth only) | Julian date, TT | Earth's **mean equator and mean equinox of date** | [`almanac`] |
//!
//! [`SunModel`] selects one of the two; both return a [`SunGeometry`].
//!
//! ## The date model's frame
//!
//! The almanac model gives the *apparent* direction (light-time and annual aberration included, −20.5″ in
//! longitude) referred to the **mean equator and mean equinox of date**: precession is applied, nutation is not.
//! SGP4's output frame TEME is nearly the same: it is the true equator of date with its X axis rotated back from
//! the true equinox by the equation of the equinoxes (≈ Δψ cos ε), so TEME and the mean equator and equinox of
//! date differ only by the nutation rotation less that Z rotation — a small tilt with components Δψ sin ε and Δε,
//! at most 10″ (0.003°) over 1950–2100 (evaluated with ERFA's `num06a` and `ee06a`). An SGP4 radius vector and
//! this Sun vector can therefore be combined directly for the shadow test and the flux geometry.
//!
//! ## Solar flux
//!
//! [`SunGeometry::solar_flux_w_m2`] scales S₀ by the inverse square of a distance chosen explicitly with
//! [`FluxDistance`]: the dissertation's replay uses the planet's **mean** distance L, S = S₀/L² (1.41), while a
//! dated model naturally uses the **instantaneous** Sun–planet distance d, S = S₀ (1 AU/d)², which varies by
//! ±3.3 % over the year for the Earth.

use core::fmt;
use nalgebra::Vector3;

use crate::planet::{self, Planet};

pub mod almanac;
pub mod equinox;

pub use almanac::{
    days_since_march_equinox, march_equinox_jd_tt, sun_of_date, DATE_MODEL_JD_TT_MAX, DATE_MODEL_JD_TT_MIN, J2000_JD_TT,
};
pub use equinox::EquinoxOrbit;

/// Errors of the Sun models.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SunError {
    /// An input is NaN or infinite.
    NonFinite {
        /// Which input (e.g. `"days_since_vernal_equinox"`, `"jd_tt"`).
        quantity: &'static str,
        /// The value as given.
        value: f64,
    },
    /// An orbit eccentricity outside [0, 1).
    InvalidEccentricity {
        /// The eccentricity as given.
        eccentricity: f64,
    },
    /// A non-positive semi-major axis (AU).
    InvalidSemiMajorAxis {
        /// The semi-major axis (AU) as given.
        semi_major_axis_au: f64,
    },
    /// A non-positive orbital period (days).
    InvalidPeriod {
        /// The period (days) as given.
        period_days: f64,
    },
    /// Kepler's equation did not converge within the iteration bound (not expected for e < 1).
    KeplerNoConvergence {
        /// Mean anomaly M (rad), reduced to (−π, π].
        mean_anomaly_rad: f64,
        /// Eccentricity e.
        eccentricity: f64,
    },
    /// The dated almanac model is only defined for the Earth.
    DateModelEarthOnly {
        /// The planet that was asked for.
        planet: Planet,
    },
    /// A Julian date outside the range the almanac series are accepted for.
    DateOutOfRange {
        /// The Julian date (TT) as given.
        jd_tt: f64,
        /// The earliest accepted Julian date (TT).
        min_jd_tt: f64,
        /// The latest accepted Julian date (TT).
        max_jd_tt: f64,
    },
    /// The solar constant or the distance cannot give a flux (negative or non-finite S₀, non-positive distance).
    InvalidFlux {
        /// The solar constant S₀ (W/m²) as given.
        solar_constant_w_m2: f64,
        /// The distance (AU) used.
        distance_au: f64,
    },
}

impl fmt::Display for SunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            SunError::NonFinite { quantity, value } => write!(f, "non-finite {quantity}: {value}"),
            SunError::InvalidEccentricity { eccentricity } => {
                write!(f, "orbit eccentricity {eccentricity} is outside [0, 1)")
            }
            SunError::InvalidSemiMajorAxis { semi_major_axis_au } => {
                write!(f, "semi-major axis {semi_major_axis_au} AU is not positive")
            }
            SunError::InvalidPeriod { period_days } => write!(f, "orbital period {period_days} d is not positive"),
            SunError::KeplerNoConvergence {
                mean_anomaly_rad,
                eccentricity,
            } => write!(
                f,
                "Kepler's equation did not converge for M = {mean_anomaly_rad} rad, e = {eccentricity}"
            ),
            SunError::DateModelEarthOnly { planet } => write!(
                f,
                "the dated Sun model is defined for the Earth only, not {}; use the equinox model",
                planet.name()
            ),
            SunError::DateOutOfRange {
                jd_tt,
                min_jd_tt,
                max_jd_tt,
            } => write!(
                f,
                "Julian date {jd_tt} (TT) is outside the almanac model's range [{min_jd_tt}, {max_jd_tt}]"
            ),
            SunError::InvalidFlux {
                solar_constant_w_m2,
                distance_au,
            } => write!(
                f,
                "no solar flux for S₀ = {solar_constant_w_m2} W/m² at distance {distance_au} AU"
            ),
        }
    }
}

/// Which Sun–planet distance scales the solar flux.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FluxDistance {
    /// The planet's mean distance L: S = S₀/L² (1.41). This is what the dissertation's replay uses.
    Mean,
    /// The instantaneous Sun–planet distance d of the model: S = S₀ (1 AU/d)².
    Instantaneous,
}

/// Where the Sun is, seen from the planet's centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SunGeometry {
    /// Unit vector toward the Sun in the planet's equatorial frame XYZ (see the module docs for which
    /// equator and equinox each model uses).
    pub direction_eq: Vector3<f64>,
    /// The Sun's ecliptic longitude Φ (rad, in [0, 2π)), measured from the vernal equinox in the direction of the
    /// planet's orbital motion. For the almanac model it is the apparent longitude of date.
    pub ecliptic_longitude_rad: f64,
    /// The obliquity ε used to tilt the ecliptic into the equator (rad): ε_pl for the equinox model, the mean
    /// obliquity of date ε_A for the almanac model.
    pub obliquity_rad: f64,
    /// The instantaneous Sun–planet distance d (AU).
    pub distance_au: f64,
    /// The planet's mean Sun distance L (AU), Table 4.2.
    pub mean_distance_au: f64,
}

impl SunGeometry {
    /// The distance (AU) selected by `which`.
    pub fn flux_distance_au(&self, which: FluxDistance) -> f64 {
        match which {
            FluxDistance::Mean => self.mean_distance_au,
            FluxDistance::Instantaneous => self.distance_au,
        }
    }

    /// The solar flux at the planet (W/m²) for solar constant S₀ (W/m² at 1 AU): S = S₀ (1 AU / d)², with d the
    /// mean distance L (1.41) or the instantaneous distance, as chosen by `which`.
    pub fn solar_flux_w_m2(&self, solar_constant_w_m2: f64, which: FluxDistance) -> Result<f64, SunError> {
        let distance_au = self.flux_distance_au(which);
        planet::solar_flux_w_m2(solar_constant_w_m2, distance_au).ok_or(SunError::InvalidFlux {
            solar_constant_w_m2,
            distance_au,
        })
    }
}

/// The unit Sun vector from an ecliptic longitude Φ and an obliquity ε, with the Sun on the ecliptic:
/// S = (cos Φ, sin Φ cos ε, sin Φ sin ε) (1.43).
pub fn direction_from_longitude(longitude_rad: f64, obliquity_rad: f64) -> Vector3<f64> {
    let (s, c) = (libm::sin(longitude_rad), libm::cos(longitude_rad));
    Vector3::new(c, s * libm::cos(obliquity_rad), s * libm::sin(obliquity_rad))
}

/// Which Sun model to evaluate, with its time argument.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SunModel {
    /// The dissertation's model (1.43)–(1.49), corrected: the planet's two-body heliocentric orbit, timed from
    /// the vernal equinox. Works for every planet in [`Planet::ALL`].
    Equinox {
        /// Days Δt since the vernal equinox (any finite value; negative is before it).
        days_since_vernal_equinox: f64,
    },
    /// The almanac model for a date (Earth only).
    Dated {
        /// Julian date in Terrestrial Time (TT), e.g. 2451545.0 for J2000.0.
        jd_tt: f64,
    },
}

impl SunModel {
    /// Evaluates the model for `planet`.
    ///
    /// # Errors
    /// [`SunError::DateModelEarthOnly`] for [`SunModel::Dated`] with any planet but the Earth, and the errors of
    /// [`EquinoxOrbit::sun`] and [`sun_of_date`].
    pub fn geometry(&self, planet: Planet) -> Result<SunGeometry, SunError> {
        match *self {
            SunModel::Equinox {
                days_since_vernal_equinox,
            } => EquinoxOrbit::for_planet(planet).sun(days_since_vernal_equinox),
            SunModel::Dated { jd_tt } => match planet {
                Planet::Earth => sun_of_date(jd_tt),
                other => Err(SunError::DateModelEarthOnly { planet: other }),
            },
        }
    }
}

/// Reduces an angle to [0, 2π).
pub(crate) fn wrap_two_pi(x: f64) -> f64 {
    let two_pi = core::f64::consts::TAU;
    if (0.0..two_pi).contains(&x) {
        return x;
    }
    let r = x - two_pi * libm::floor(x / two_pi);
    // Rounding can land exactly on 2π (for tiny negative x); fold it back.
    if r >= two_pi || r < 0.0 {
        0.0
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_two_pi_range() {
        use core::f64::consts::{PI, TAU};
        assert_eq!(wrap_two_pi(0.0), 0.0);
        assert_eq!(wrap_two_pi(1.0), 1.0);
        assert!((wrap_two_pi(-PI / 2.0) - 1.5 * PI).abs() < 1e-15);
        assert!((wrap_two_pi(7.0 * PI) - PI).abs() < 1e-14);
        let tiny = wrap_two_pi(-1e-300);
        assert!((0.0..TAU).contains(&tiny), "{tiny}");
        assert_eq!(wrap_two_pi(TAU), 0.0);
    }

    #[test]
    fn direction_is_unit_and_follows_1_43() {
        let eps = 23.44_f64.to_radians();
        for k in 0..24 {
            let phi = f64::from(k) * 15.0_f64.to_radians();
            let s = direction_from_longitude(phi, eps);
            assert!((s.norm() - 1.0).abs() < 1e-15);
            assert!((s.x - phi.cos()).abs() < 1e-15);
            assert!((s.z - phi.sin() * eps.sin()).abs() < 1e-15);
        }
    }

    #[test]
    fn dated_model_is_earth_only() {
        let m = SunModel::Dated { jd_tt: J2000_JD_TT };
        assert!(m.geometry(Planet::Earth).is_ok());
        for p in [Planet::Moon, Planet::Venus, Planet::Mars, Planet::Mercury] {
            assert_eq!(m.geometry(p), Err(SunError::DateModelEarthOnly { planet: p }));
        }
    }

    #[test]
    fn flux_uses_the_chosen_distance() {
        // Perihelion-like geometry: d = 0.9833 AU, L = 1 AU.
        let g = SunGeometry {
            direction_eq: Vector3::x(),
            ecliptic_longitude_rad: 0.0,
            obliquity_rad: 0.0,
            distance_au: 0.9833,
            mean_distance_au: 1.0,
        };
        let mean = g.solar_flux_w_m2(1398.0, FluxDistance::Mean).unwrap();
        assert_eq!(mean, 1398.0);
        let inst = g.solar_flux_w_m2(1361.0, FluxDistance::Instantaneous).unwrap();
        assert!((inst - 1361.0 / (0.9833 * 0.9833)).abs() < 1e-9);
        assert!(matches!(
            g.solar_flux_w_m2(f64::NAN, FluxDistance::Mean),
            Err(SunError::InvalidFlux { .. })
        ));
    }

    #[test]
    fn errors_display() {
        extern crate std;
        use std::string::ToString;
        let e = SunError::DateModelEarthOnly { planet: Planet::Mars };
        assert!(e.to_string().contains("mars"));
        let e = SunError::NonFinite {
            quantity: "jd_tt",
            value: f64::NAN,
        };
        assert!(e.to_string().contains("jd_tt"));
    }
}
