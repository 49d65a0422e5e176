//! Sensor plates: a body-frame unit normal, solar absorptivity A_S and IR emissivity ε (§1.1, §4.2).

use super::FluxError;
use nalgebra::{convert, RealField, Vector3};

/// How far ‖(cos α_N, cos β_N, cos γ_N)‖ may be from 1 before direction angles are rejected.
///
/// 1e-3 admits direction angles rounded to about 0.05° (and every f32 rounding), and still catches angles that
/// do not describe a direction at all, e.g. (0°, 0°, 90°). Accepted cosines are then normalised.
pub const DIRECTION_COSINE_TOLERANCE: f64 = 1e-3;

/// Solar absorptivity A_S of the ЭКОМ-2 black enamel used in all the dissertation's simulations (§4.4).
pub const EKOM2_ABSORPTIVITY: f64 = 0.96;
/// IR emissivity ε of ЭКОМ-2 (§4.4).
pub const EKOM2_EMISSIVITY: f64 = 0.92;

/// The six face normals of the dissertation's CubeSat (SPEC §7) as direction angles (α_N, β_N, γ_N) in degrees:
/// +X, +Y, +Z, −X, −Y, −Z.
#[rustfmt::skip]
pub const CUBESAT6_DIRECTION_ANGLES_DEG: [[f64; 3]; 6] = [
    [0.0, 90.0, 90.0],
    [90.0, 0.0, 90.0],
    [90.0, 90.0, 0.0],
    [180.0, 90.0, 90.0],
    [90.0, 180.0, 90.0],
    [90.0, 90.0, 180.0],
];

/// Face names of [`cubesat6`], in order.
pub const CUBESAT6_NAMES: [&str; 6] = ["+X", "+Y", "+Z", "-X", "-Y", "-Z"];

/// One flat sensor plate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plate<T> {
    normal_body: Vector3<T>,
    absorptivity: T,
    emissivity: T,
}

fn as_f64<T: RealField + Copy>(x: T) -> f64 {
    x.to_subset().unwrap_or(f64::NAN)
}

fn check_coating<T: RealField + Copy>(absorptivity: T, emissivity: T) -> Result<(), FluxError> {
    let (zero, one) = (T::zero(), T::one());
    if !(absorptivity >= zero && absorptivity <= one) {
        return Err(FluxError::AbsorptivityOutOfRange {
            absorptivity: as_f64(absorptivity),
        });
    }
    if !(emissivity >= zero && emissivity <= one) {
        return Err(FluxError::EmissivityOutOfRange {
            emissivity: as_f64(emissivity),
        });
    }
    Ok(())
}

impl<T: RealField + Copy> Plate<T> {
    /// A plate with body-frame normal `normal_body` (any non-zero finite length; normalised here), absorptivity
    /// A_S and emissivity ε, both in [0, 1].
    pub fn new(normal_body: Vector3<T>, absorptivity: T, emissivity: T) -> Result<Self, FluxError> {
        let norm = normal_body.norm();
        if !(norm.is_finite() && norm > T::zero() && normal_body.iter().all(|v| v.is_finite())) {
            return Err(FluxError::DegenerateNormal { norm: as_f64(norm) });
        }
        check_coating(absorptivity, emissivity)?;
        Ok(Plate {
            normal_body: normal_body / norm,
            absorptivity,
            emissivity,
        })
    }

    /// A plate whose normal has direction angles (α_N, β_N, γ_N) (rad) to the body axes:
    /// N_C = (cos α_N, cos β_N, cos γ_N) (1.13).
    ///
    /// The three cosines must form a unit vector within [`DIRECTION_COSINE_TOLERANCE`]; they are then
    /// normalised.
    pub fn from_direction_angles(
        alpha_rad: T,
        beta_rad: T,
        gamma_rad: T,
        absorptivity: T,
        emissivity: T,
    ) -> Result<Self, FluxError> {
        let n = Vector3::new(alpha_rad.cos(), beta_rad.cos(), gamma_rad.cos());
        let norm = n.norm();
        if !norm.is_finite() {
            return Err(FluxError::DegenerateNormal { norm: as_f64(norm) });
        }
        let tol: T = convert(DIRECTION_COSINE_TOLERANCE);
        if !((norm - T::one()).abs() <= tol) {
            return Err(FluxError::DirectionCosinesNotUnit { norm: as_f64(norm) });
        }
        Self::new(n, absorptivity, emissivity)
    }

    /// As [`Plate::from_direction_angles`] with the angles in degrees.
    pub fn from_direction_angles_deg(
        alpha_deg: T,
        beta_deg: T,
        gamma_deg: T,
        absorptivity: T,
        emissivity: T,
    ) -> Result<Self, FluxError> {
        let k = T::pi() / convert(180.0);
        Self::from_direction_angles(alpha_deg * k, beta_deg * k, gamma_deg * k, absorptivity, emissivity)
    }

    /// The body-frame unit normal N_C.
    pub fn normal_body(&self) -> Vector3<T> {
        self.normal_body
    }

    /// Solar absorptivity A_S.
    pub fn absorptivity(&self) -> T {
        self.absorptivity
    }

    /// IR emissivity ε.
    pub fn emissivity(&self) -> T {
        self.emissivity
    }
}

/// The dissertation's six-sensor CubeSat (SPEC §7): one plate per face, normals ±X_C, ±Y_C, ±Z_C in the order of
/// [`CUBESAT6_DIRECTION_ANGLES_DEG`], coated with ЭКОМ-2 (A_S = 0.96, ε = 0.92).
pub fn cubesat6<T: RealField + Copy>() -> [Plate<T>; 6] {
    let (o, l) = (T::zero(), T::one());
    let a: T = convert(EKOM2_ABSORPTIVITY);
    let e: T = convert(EKOM2_EMISSIVITY);
    let p = |x: T, y: T, z: T| Plate {
        normal_body: Vector3::new(x, y, z),
        absorptivity: a,
        emissivity: e,
    };
    [
        p(l, o, o),
        p(o, l, o),
        p(o, o, l),
        p(-l, o, o),
        p(o, -l, o),
        p(o, o, -l),
    ]
}

impl<T: RealField + Copy> crate::integrity::Visit for Plate<T> {
    fn visit<V: crate::integrity::Visitor>(&mut self, v: &mut V) {
        let Plate {
            normal_body,
            absorptivity,
            emissivity,
        } = self;
        crate::integrity::vector3(normal_body, v);
        v.real(absorptivity);
        v.real(emissivity);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cubesat6_matches_its_direction_angles() {
        let preset = cubesat6::<f64>();
        for (plate, ang) in preset.iter().zip(CUBESAT6_DIRECTION_ANGLES_DEG) {
            let q = Plate::from_direction_angles_deg(ang[0], ang[1], ang[2], 0.96, 0.92).unwrap();
            assert!((q.normal_body() - plate.normal_body()).norm() < 1e-15);
            assert_eq!(plate.absorptivity(), 0.96);
            assert_eq!(plate.emissivity(), 0.92);
        }
    }

    #[test]
    fn bad_plates_are_rejected_with_values() {
        assert_eq!(
            Plate::new(Vector3::<f64>::zeros(), 0.5, 0.5),
            Err(FluxError::DegenerateNormal { norm: 0.0 })
        );
        assert!(matches!(
            Plate::new(Vector3::new(f64::NAN, 0.0, 1.0), 0.5, 0.5),
            Err(FluxError::DegenerateNormal { .. })
        ));
        assert!(matches!(
            Plate::new(Vector3::new(f64::INFINITY, 0.0, 1.0), 0.5, 0.5),
            Err(FluxError::DegenerateNormal { .. })
        ));
        assert_eq!(
            Plate::new(Vector3::new(0.0, 0.0, 2.0), 1.5, 0.5),
            Err(FluxError::AbsorptivityOutOfRange { absorptivity: 1.5 })
        );
        assert_eq!(
            Plate::new(Vector3::new(0.0, 0.0, 2.0), 0.5, -0.1),
            Err(FluxError::EmissivityOutOfRange { emissivity: -0.1 })
        );
        assert!(Plate::new(Vector3::new(0.0, 0.0, 2.0), f64::NAN, 0.5).is_err());
        match Plate::from_direction_angles_deg(0.0, 0.0, 90.0, 0.5, 0.5) {
            Err(FluxError::DirectionCosinesNotUnit { norm }) => assert!((norm - 2f64.sqrt()).abs() < 1e-12),
            other => panic!("{other:?}"),
        }
        // A non-unit vector is normalised.
        let p = Plate::new(Vector3::new(0.0, 3.0, 4.0), 0.5, 0.5).unwrap();
        assert!((p.normal_body() - Vector3::new(0.0, 0.6, 0.8)).norm() < 1e-15);
        // f32 direction angles pass.
        assert!(Plate::<f32>::from_direction_angles_deg(90.0, 90.0, 180.0, 0.96, 0.92).is_ok());
    }
}
