//! The geometry of one epoch: where the spacecraft is, where the Sun is, and what follows (§1.3–1.4).
//!
//! [`EpochGeometry`] joins an [`OrbitState`] and a [`SunGeometry`] into everything that depends only on the epoch:
//! the B matrix, the radial and Sun unit vectors, γ_S (1.61), θ₀, the shadow flag (1.79) and the solar flux S
//! (1.41). The flux models' per-epoch context is built from it once; the attitude solver then only rotates.

use crate::orbit::OrbitState;
use crate::planet::{Planet, PlanetConstants};
use crate::shadow::{self, ShadowError};
use crate::sun::{FluxDistance, SunError, SunGeometry};
use core::fmt;
use nalgebra::{Matrix3, Vector3};

/// Errors joining an orbit state and a Sun geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EpochError {
    /// The shadow geometry is undefined (the orbit radius is inside the reflecting radius, or a vector is
    /// degenerate).
    Shadow(ShadowError),
    /// The solar flux could not be formed (bad S₀ or distance).
    Sun(SunError),
}

impl fmt::Display for EpochError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EpochError::Shadow(e) => write!(f, "epoch geometry: {e}"),
            EpochError::Sun(e) => write!(f, "epoch geometry: {e}"),
        }
    }
}

impl From<ShadowError> for EpochError {
    fn from(e: ShadowError) -> Self {
        EpochError::Shadow(e)
    }
}

impl From<SunError> for EpochError {
    fn from(e: SunError) -> Self {
        EpochError::Sun(e)
    }
}

/// Everything about one epoch that does not depend on the attitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpochGeometry {
    /// The planet.
    pub planet: Planet,
    /// The planet's constants (albedo, radii, IR model) in force for this epoch.
    pub planet_constants: PlanetConstants,
    /// B (1.20): rows n, r, b in equatorial components; `v_orb = B · v_eq`.
    pub b_matrix: Matrix3<f64>,
    /// Radial unit vector r̂ (equatorial).
    pub radial_eq: Vector3<f64>,
    /// Sun unit vector Ŝ (equatorial).
    pub sun_eq: Vector3<f64>,
    /// Sun unit vector in the orbital frame (n, r, b): `B · Ŝ`.
    pub sun_orb: Vector3<f64>,
    /// Orbit radius r = R + H (m).
    pub radius_m: f64,
    /// Altitude H above the mean radius (m).
    pub altitude_m: f64,
    /// γ_S, the angle between r̂ and Ŝ (rad) (1.61).
    pub gamma_s_rad: f64,
    /// θ₀, the planet's angular radius from the spacecraft, sin θ₀ = R̄/r (rad).
    pub theta0_rad: f64,
    /// The shadow flag (1.79): γ_S > π − θ₀.
    pub in_shadow: bool,
    /// Solar flux S at the planet (W/m²).
    pub solar_flux_w_m2: f64,
    /// Sun–planet distance used for S (AU).
    pub sun_distance_au: f64,
}

impl EpochGeometry {
    /// Joins an orbit state and the Sun geometry.
    ///
    /// `solar_constant_w_m2` is S₀ at 1 AU (the dissertation uses
    /// [`crate::planet::SOLAR_CONSTANT_DISSERTATION_W_M2`]); `flux_distance` chooses between the mean distance L
    /// of (1.41) and the instantaneous one.
    pub fn new(
        planet: Planet,
        orbit: &OrbitState,
        sun: &SunGeometry,
        solar_constant_w_m2: f64,
        flux_distance: FluxDistance,
    ) -> Result<Self, EpochError> {
        Self::with_constants(
            planet,
            planet.constants(),
            orbit,
            sun,
            solar_constant_w_m2,
            flux_distance,
        )
    }

    /// As [`EpochGeometry::new`], with planet constants overridden (e.g. a different albedo).
    pub fn with_constants(
        planet: Planet,
        planet_constants: PlanetConstants,
        orbit: &OrbitState,
        sun: &SunGeometry,
        solar_constant_w_m2: f64,
        flux_distance: FluxDistance,
    ) -> Result<Self, EpochError> {
        let gamma_s_rad = shadow::sun_zenith_angle(&orbit.radial_eq, &sun.direction_eq)?;
        let theta0_rad = shadow::angular_radius(planet_constants.reflecting_radius_m, orbit.radius_m)?;
        let solar_flux_w_m2 = sun.solar_flux_w_m2(solar_constant_w_m2, flux_distance)?;
        Ok(EpochGeometry {
            planet,
            planet_constants,
            b_matrix: orbit.b_matrix,
            radial_eq: orbit.radial_eq,
            sun_eq: sun.direction_eq,
            sun_orb: orbit.b_matrix * sun.direction_eq,
            radius_m: orbit.radius_m,
            altitude_m: orbit.altitude_m,
            gamma_s_rad,
            theta0_rad,
            in_shadow: shadow::in_shadow(gamma_s_rad, theta0_rad),
            solar_flux_w_m2,
            sun_distance_au: sun.flux_distance_au(flux_distance),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::orbit::{KeplerOrbit, OrbitElements};
    use crate::sun::SunModel;

    fn case(hp: f64, ha: f64, raan: f64, inc: f64, argp: f64, u: f64, dt: f64) -> EpochGeometry {
        let orbit = KeplerOrbit::new(
            OrbitElements::from_km_deg(hp, ha, raan, inc, argp),
            &Planet::Earth.constants(),
        )
        .unwrap()
        .state_at_arg_latitude(u.to_radians())
        .unwrap();
        let sun = SunModel::Equinox {
            days_since_vernal_equinox: dt,
        }
        .geometry(Planet::Earth)
        .unwrap();
        EpochGeometry::new(Planet::Earth, &orbit, &sun, 1398.0, FluxDistance::Mean).unwrap()
    }

    #[test]
    fn case_1_geometry() {
        // Case 1: u = 0 puts r̂ at the node (cos Ω, sin Ω, 0) and Δt = 0 puts Ŝ at X, so γ_S = Ω = 30°.
        let g = case(500.0, 500.0, 30.0, 20.0, 0.0, 0.0, 0.0);
        assert!((g.gamma_s_rad.to_degrees() - 30.0).abs() < 1e-12);
        assert!((g.theta0_rad.sin() - 6377.0 / 6871.0).abs() < 1e-14);
        assert!(!g.in_shadow);
        assert_eq!(g.solar_flux_w_m2, 1398.0);
        // Ŝ in the orbital frame has the same angle to r = (0, 1, 0).
        assert!((g.sun_orb.y - g.gamma_s_rad.cos()).abs() < 1e-14);
    }

    #[test]
    fn case_2_2_is_in_shadow() {
        let g = case(400.0, 600.0, 40.0, 50.0, 60.0, 147.0, 0.0);
        assert!(g.in_shadow);
        assert!(g.gamma_s_rad > core::f64::consts::PI - g.theta0_rad);
    }
}
