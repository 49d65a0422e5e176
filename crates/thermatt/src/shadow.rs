//! The shadow test (1.79): a cylindrical umbra behind the planet, penumbra neglected.
//!
//! The spacecraft is in shadow iff γ_S > π − θ₀, where γ_S is the angle between the radius vector r and the Sun
//! direction S (1.61), and θ₀ is the planet's angular radius seen from the spacecraft, sin θ₀ = R̄/(R + H).

use core::fmt;
use nalgebra::Vector3;

/// Errors of the shadow geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ShadowError {
    /// The orbit radius is not above the planet's reflecting radius, so θ₀ is undefined.
    InsidePlanet {
        /// Orbit radius r = R + H (m).
        radius_m: f64,
        /// Reflecting radius R̄ (m).
        reflecting_radius_m: f64,
    },
    /// A direction vector is zero or non-finite.
    DegenerateDirection {
        /// Its Euclidean norm.
        norm: f64,
    },
}

impl fmt::Display for ShadowError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ShadowError::InsidePlanet {
                radius_m,
                reflecting_radius_m,
            } => write!(
                f,
                "orbit radius {radius_m} m is not above the planet's reflecting radius {reflecting_radius_m} m"
            ),
            ShadowError::DegenerateDirection { norm } => write!(f, "degenerate direction vector (norm {norm})"),
        }
    }
}

/// The planet's angular radius θ₀ (rad) seen from orbit radius `radius_m`: sin θ₀ = R̄ / r.
pub fn angular_radius(reflecting_radius_m: f64, radius_m: f64) -> Result<f64, ShadowError> {
    if !(radius_m.is_finite()
        && reflecting_radius_m.is_finite()
        && reflecting_radius_m > 0.0
        && radius_m > reflecting_radius_m)
    {
        return Err(ShadowError::InsidePlanet {
            radius_m,
            reflecting_radius_m,
        });
    }
    Ok(libm::asin(reflecting_radius_m / radius_m))
}

/// The angle γ_S (rad, in [0, π]) between the radius vector and the Sun direction (1.61).
///
/// Computed as atan2(|r × S|, r · S), which stays accurate near 0 and π. Neither vector needs to be unit.
pub fn sun_zenith_angle(radial: &Vector3<f64>, sun: &Vector3<f64>) -> Result<f64, ShadowError> {
    for v in [radial, sun] {
        let n = v.norm();
        if !(n.is_finite() && n > 0.0) {
            return Err(ShadowError::DegenerateDirection { norm: n });
        }
    }
    Ok(libm::atan2(radial.cross(sun).norm(), radial.dot(sun)))
}

/// The shadow test (1.79): `true` iff γ_S > π − θ₀.
pub fn in_shadow(gamma_s_rad: f64, theta0_rad: f64) -> bool {
    gamma_s_rad > core::f64::consts::PI - theta0_rad
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    #[test]
    fn angular_radius_at_500_km() {
        let t = angular_radius(6_377e3, 6_871e3).unwrap();
        assert!((t.sin() - 6_377.0 / 6_871.0).abs() < 1e-15);
        assert!(matches!(
            angular_radius(6_377e3, 6_371e3),
            Err(ShadowError::InsidePlanet { .. })
        ));
        assert!(angular_radius(6_377e3, f64::NAN).is_err());
    }

    #[test]
    fn shadow_boundary() {
        let theta0 = angular_radius(6_377e3, 6_871e3).unwrap();
        assert!(!in_shadow(0.0, theta0));
        assert!(!in_shadow(PI - theta0 - 1e-9, theta0));
        assert!(in_shadow(PI - theta0 + 1e-9, theta0));
        assert!(in_shadow(PI, theta0));
    }

    #[test]
    fn cylinder_geometry_agrees_with_distance_from_axis() {
        // Independent form of the umbra test: behind the planet (r·S < 0) and within R̄ of the Sun line.
        let rbar = 6_377e3;
        for k in 0..=360 {
            let a = f64::from(k) * PI / 180.0;
            let r = Vector3::new(a.cos(), a.sin(), 0.0) * 6_871e3;
            let s = Vector3::new(1.0, 0.0, 0.0);
            let g = sun_zenith_angle(&r, &s).unwrap();
            let theta0 = angular_radius(rbar, r.norm()).unwrap();
            let behind = r.dot(&s) < 0.0 && r.cross(&s).norm() < rbar;
            assert_eq!(in_shadow(g, theta0), behind, "angle {k}°");
        }
    }

    #[test]
    fn degenerate_direction() {
        assert!(sun_zenith_angle(&Vector3::zeros(), &Vector3::x()).is_err());
        assert!(sun_zenith_angle(&Vector3::x(), &Vector3::new(f64::NAN, 0.0, 0.0)).is_err());
    }
}
