//! Reference frames, the attitude angles (ϑ, ψ, γ) and their DCM and quaternion forms (§1.1–1.2).
//!
//! ## Frames
//!
//! * **Equatorial XYZ** (planetocentric): X toward the vernal equinox, Z along the planet's spin axis.
//! * **Orbital n r b**: r radial (along the radius vector), n transversal (in the orbit plane, toward the
//!   motion), b = n × r. Note that b is *minus* the orbit angular momentum direction.
//! * **Body X_C Y_C Z_C**: X_C longitudinal, Y_C normal, Z_C completing the right-handed set.
//!
//! ## The matrices
//!
//! * [`equatorial_to_orbital`] is the dissertation's **B** (1.20): its rows are n, r, b written in XYZ, so that
//!   `v_orb = B · v_eq` and `v_eq = Bᵀ · v_orb` (1.21).
//! * [`Attitude::matrix_a`] is the dissertation's **A** (1.14): its rows are the body axes X_C, Y_C, Z_C written in
//!   (n, r, b), so that `v_body = A · v_orb` and `v_orb = Aᵀ · v_body` (1.15–1.16). In direction-cosine-matrix
//!   language A is the DCM that takes orbital-frame components to body-frame components; the issue text calls it
//!   "body → orbital" because it carries a body vector's components into the orbital frame through its
//!   transpose.
//!
//! A is the product of three elementary (passive) rotations, yaw ψ about r, then pitch ϑ about the new Z, then
//! roll γ about X_C:
//!
//! ```text
//! A = R_x(γ) · R_z(ϑ) · R_y(ψ)
//! ```
//!
//! ## Quaternion convention
//!
//! [`Attitude::quaternion`] returns the **Hamilton** unit quaternion `q = (w, x, y, z)` (scalar first) of the
//! active rotation that carries body-frame components to orbital-frame components: `v_orb = q ⊗ v_body ⊗ q*`,
//! i.e. its rotation matrix is `Aᵀ`. The sign is fixed so that `w ≥ 0`.
//!
//! ## Definition ranges and the pitch equivalence
//!
//! Pitch ϑ ∈ [−90°, 90°], yaw ψ ∈ (−180°, 180°], roll γ ∈ (−180°, 180°]. The triples (ϑ, ψ, γ) and
//! (180° − ϑ, ψ + 180°, γ + 180°) give the same A, so [`Attitude::reduced`] maps any triple into the definition
//! ranges through that equivalence (Fig. 2.1) without changing the rotation.

use core::fmt;
use nalgebra::{convert, Matrix3, RealField, Rotation3, UnitQuaternion, Vector3};

/// Errors of the frames module.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FramesError {
    /// An attitude angle is NaN or infinite.
    NonFiniteAngle {
        /// Pitch ϑ (rad) as given.
        pitch_rad: f64,
        /// Yaw ψ (rad) as given.
        yaw_rad: f64,
        /// Roll γ (rad) as given.
        roll_rad: f64,
    },
    /// A quaternion has a zero or non-finite norm.
    DegenerateQuaternion {
        /// The squared norm of the quaternion as given.
        norm_squared: f64,
    },
    /// A matrix is not a proper rotation (orthonormal with determinant +1) within tolerance.
    NotARotation {
        /// The largest element of |MᵀM − I|.
        orthogonality_error: f64,
        /// The determinant.
        determinant: f64,
    },
}

impl fmt::Display for FramesError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            FramesError::NonFiniteAngle {
                pitch_rad,
                yaw_rad,
                roll_rad,
            } => write!(
                f,
                "non-finite attitude angle: pitch {pitch_rad} rad, yaw {yaw_rad} rad, roll {roll_rad} rad"
            ),
            FramesError::DegenerateQuaternion { norm_squared } => {
                write!(f, "degenerate quaternion: squared norm {norm_squared}")
            }
            FramesError::NotARotation {
                orthogonality_error,
                determinant,
            } => write!(
                f,
                "matrix is not a rotation: max |MᵀM − I| = {orthogonality_error}, det = {determinant}"
            ),
        }
    }
}

fn as_f64<T: RealField + Copy>(x: T) -> f64 {
    // `to_subset` never fails for f32/f64; NaN maps to NaN.
    x.to_subset().unwrap_or(f64::NAN)
}

/// Wraps an angle into (−π, π]. Values already inside the interval are returned bit-for-bit unchanged.
pub fn wrap_pi<T: RealField + Copy>(x: T) -> T {
    let pi = T::pi();
    if x <= pi && x > -pi {
        return x;
    }
    let two_pi = T::two_pi();
    let mut r = x - two_pi * ((x + pi) / two_pi).floor();
    // r ∈ [−π, π) up to rounding; move the closed end to +π.
    if r <= -pi {
        r += two_pi;
    }
    if r > pi {
        r -= two_pi;
    }
    if !(r <= pi && r > -pi) && x.is_finite() {
        // |x| so large (≳ 1e16 in f64, ≳ 3e7 in f32) that the rounding of 2π·k exceeds 2π: the exact remainder
        // `%` (fmod) instead. Only such x take this branch, so every other result is unchanged bit for bit.
        // (Found by the `attitude` fuzz target: a dissertation-faithful vector step of ≈ 1e30 rad at gimbal lock.)
        r = x % two_pi;
        if r > pi {
            r -= two_pi;
        } else if r <= -pi {
            r += two_pi;
        }
    }
    r
}

/// The attitude of the body frame relative to the orbital frame, as the dissertation's angle triple.
///
/// All angles are in radians. Construct with [`Attitude::new`], which rejects non-finite angles; the triple is
/// kept as given until [`Attitude::reduced`] is called.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attitude<T> {
    /// Pitch ϑ (rad), rotation about the intermediate Z axis.
    pub pitch: T,
    /// Yaw ψ (rad), rotation about the radial axis r.
    pub yaw: T,
    /// Roll γ (rad), rotation about the body X_C axis.
    pub roll: T,
}

impl<T: RealField + Copy> Attitude<T> {
    /// Builds an attitude from pitch ϑ, yaw ψ and roll γ in radians.
    pub fn new(pitch_rad: T, yaw_rad: T, roll_rad: T) -> Result<Self, FramesError> {
        if !(pitch_rad.is_finite() && yaw_rad.is_finite() && roll_rad.is_finite()) {
            return Err(FramesError::NonFiniteAngle {
                pitch_rad: as_f64(pitch_rad),
                yaw_rad: as_f64(yaw_rad),
                roll_rad: as_f64(roll_rad),
            });
        }
        Ok(Attitude {
            pitch: pitch_rad,
            yaw: yaw_rad,
            roll: roll_rad,
        })
    }

    /// Builds an attitude from angles in degrees.
    pub fn from_degrees(pitch_deg: T, yaw_deg: T, roll_deg: T) -> Result<Self, FramesError> {
        let k = T::pi() / convert(180.0);
        Self::new(pitch_deg * k, yaw_deg * k, roll_deg * k)
    }

    /// The angles (ϑ, ψ, γ) in degrees.
    pub fn to_degrees(&self) -> [T; 3] {
        let k: T = convert::<f64, T>(180.0) / T::pi();
        [self.pitch * k, self.yaw * k, self.roll * k]
    }

    /// The angles as an array `[ϑ, ψ, γ]` (rad).
    pub fn as_array(&self) -> [T; 3] {
        [self.pitch, self.yaw, self.roll]
    }

    /// Returns `true` when the triple already lies in the definition ranges ϑ ∈ [−π/2, π/2],
    /// ψ, γ ∈ (−π, π].
    pub fn is_reduced(&self) -> bool {
        let pi = T::pi();
        let half = T::frac_pi_2();
        self.pitch >= -half
            && self.pitch <= half
            && self.yaw > -pi
            && self.yaw <= pi
            && self.roll > -pi
            && self.roll <= pi
    }

    /// Maps the triple into the definition ranges through the pitch equivalence
    /// (ϑ, ψ, γ) ≡ (π − ϑ, ψ + π, γ + π), then wraps yaw and roll into (−π, π] (Fig. 2.1).
    ///
    /// The rotation (the matrix A) is unchanged up to rounding, and the operation is idempotent: a reduced
    /// triple is returned bit-for-bit unchanged.
    pub fn reduced(&self) -> Self {
        if self.is_reduced() {
            return *self;
        }
        let pi = T::pi();
        let half = T::frac_pi_2();
        let mut pitch = wrap_pi(self.pitch);
        let mut yaw = self.yaw;
        let mut roll = self.roll;
        if pitch > half {
            pitch = pi - pitch;
            yaw += pi;
            roll += pi;
        } else if pitch < -half {
            pitch = -pi - pitch;
            yaw += pi;
            roll += pi;
        }
        // Rounding in π − ϑ can overshoot the closed end by an ulp.
        pitch = pitch.clamp(-half, half);
        Attitude {
            pitch,
            yaw: wrap_pi(yaw),
            roll: wrap_pi(roll),
        }
    }

    /// The matrix A (1.14): rows are the body axes X_C, Y_C, Z_C in orbital (n, r, b) components.
    /// `v_body = A · v_orb`.
    pub fn matrix_a(&self) -> Matrix3<T> {
        let (st, ct) = self.pitch.sin_cos();
        let (sp, cp) = self.yaw.sin_cos();
        let (sg, cg) = self.roll.sin_cos();
        #[rustfmt::skip]
        let a = Matrix3::new(
            ct * cp,                     st,       -ct * sp,
            sp * sg - st * cp * cg,      ct * cg,   cp * sg + st * sp * cg,
            sp * cg + st * cp * sg,     -ct * sg,   cp * cg - st * sp * sg,
        );
        a
    }

    /// The partial derivatives of A with respect to (ϑ, ψ, γ), in that order.
    ///
    /// They follow from A = R_x(γ) R_z(ϑ) R_y(ψ) by the product rule.
    pub fn matrix_a_partials(&self) -> [Matrix3<T>; 3] {
        let (st, ct) = self.pitch.sin_cos();
        let (sp, cp) = self.yaw.sin_cos();
        let (sg, cg) = self.roll.sin_cos();
        let o = T::zero();
        let l = T::one();
        #[rustfmt::skip]
        let (rx, drx) = (
            Matrix3::new(l, o, o,  o, cg, sg,  o, -sg, cg),
            Matrix3::new(o, o, o,  o, -sg, cg,  o, -cg, -sg),
        );
        #[rustfmt::skip]
        let (rz, drz) = (
            Matrix3::new(ct, st, o,  -st, ct, o,  o, o, l),
            Matrix3::new(-st, ct, o,  -ct, -st, o,  o, o, o),
        );
        #[rustfmt::skip]
        let (ry, dry) = (
            Matrix3::new(cp, o, -sp,  o, l, o,  sp, o, cp),
            Matrix3::new(-sp, o, -cp,  o, o, o,  cp, o, -sp),
        );
        [rx * drz * ry, rx * rz * dry, drx * rz * ry]
    }

    /// The rotation matrix `Aᵀ` that takes body components to orbital components: `v_orb = Aᵀ · v_body`.
    pub fn body_to_orbital(&self) -> Matrix3<T> {
        self.matrix_a().transpose()
    }

    /// Recovers the angle triple from the matrix A, in the definition ranges.
    ///
    /// At gimbal lock (ϑ = ±90°) only ψ ± γ is determined; yaw is then set to 0 and the rotation carried by roll.
    /// The input is checked to be a rotation within `1e-6` (f64) or `1e-3`-ish for f32 via
    /// `T::default_epsilon().sqrt()` scaled; see [`FramesError::NotARotation`].
    pub fn from_matrix_a(a: &Matrix3<T>) -> Result<Self, FramesError> {
        check_rotation(a)?;
        Ok(Self::from_matrix_a_unchecked(a))
    }

    /// As [`Attitude::from_matrix_a`] without the orthonormality check (the input must be a rotation).
    pub fn from_matrix_a_unchecked(a: &Matrix3<T>) -> Self {
        let c_pitch = a.m11.hypot(a.m13);
        let pitch = a.m12.atan2(c_pitch);
        let eps: T = T::default_epsilon().sqrt();
        let (yaw, roll) = if c_pitch > eps {
            ((-a.m13).atan2(a.m11), (-a.m32).atan2(a.m22))
        } else {
            // Gimbal lock: with ψ = 0, Z_C = (sϑ sγ, −cϑ sγ, cγ), so γ = atan2(sign(sϑ)·A₂₀, A₂₂).
            let s = if a.m12 >= T::zero() { a.m31 } else { -a.m31 };
            (T::zero(), s.atan2(a.m33))
        };
        Attitude { pitch, yaw, roll }.reduced()
    }

    /// The Hamilton unit quaternion (scalar first, `w ≥ 0`) of the rotation `v_orb = q ⊗ v_body ⊗ q*`.
    pub fn quaternion(&self) -> UnitQuaternion<T> {
        let r = Rotation3::from_matrix_unchecked(self.body_to_orbital());
        canonical(UnitQuaternion::from_rotation_matrix(&r))
    }

    /// Builds the attitude from a quaternion in the convention of [`Attitude::quaternion`]. The quaternion
    /// `[w, x, y, z]` need not be normalised, but must have a finite, non-zero norm.
    pub fn from_quaternion(wxyz: [T; 4]) -> Result<Self, FramesError> {
        let [w, x, y, z] = wxyz;
        let n2 = w * w + x * x + y * y + z * z;
        if !(n2.is_finite() && n2 > T::default_epsilon()) {
            return Err(FramesError::DegenerateQuaternion {
                norm_squared: as_f64(n2),
            });
        }
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
        let a = q.to_rotation_matrix().into_inner().transpose();
        Ok(Self::from_matrix_a_unchecked(&a))
    }

    /// The rotation angle (rad, in [0, π]) between this attitude and another: the angle of `A₁ A₂ᵀ`.
    ///
    /// This compares rotations, not raw angles, so equivalent triples are at distance 0.
    pub fn rotation_angle_to(&self, other: &Self) -> T {
        let d = self.quaternion().inverse() * other.quaternion();
        let v = d.imag().norm();
        let w = d.scalar().abs();
        convert::<f64, T>(2.0) * v.atan2(w)
    }
}

/// Forces `w ≥ 0`, so that each rotation has one quaternion.
fn canonical<T: RealField + Copy>(q: UnitQuaternion<T>) -> UnitQuaternion<T> {
    if q.scalar() < T::zero() {
        UnitQuaternion::new_unchecked(-q.into_inner())
    } else {
        q
    }
}

fn check_rotation<T: RealField + Copy>(m: &Matrix3<T>) -> Result<(), FramesError> {
    let e = m.transpose() * m - Matrix3::identity();
    let mut worst = T::zero();
    for v in e.iter() {
        let a = v.abs();
        // NaN compares false, so propagate it explicitly.
        if !(a <= worst) {
            worst = a;
        }
    }
    let det = m.determinant();
    let tol: T = T::default_epsilon().sqrt() * convert(8.0);
    if !(worst <= tol) || !((det - T::one()).abs() <= tol) {
        return Err(FramesError::NotARotation {
            orthogonality_error: as_f64(worst),
            determinant: as_f64(det),
        });
    }
    Ok(())
}

/// The matrix B (1.20): rows are the orbital axes n, r, b in equatorial XYZ components, for right ascension of
/// the ascending node Ω, inclination i and argument of latitude u (all rad). `v_orb = B · v_eq`.
pub fn equatorial_to_orbital<T: RealField + Copy>(raan: T, inclination: T, arg_latitude: T) -> Matrix3<T> {
    let (so, co) = raan.sin_cos();
    let (si, ci) = inclination.sin_cos();
    let (su, cu) = arg_latitude.sin_cos();
    #[rustfmt::skip]
    let b = Matrix3::new(
        -su * co - cu * so * ci,   -su * so + cu * co * ci,   cu * si,
         cu * co - su * so * ci,    cu * so + su * co * ci,   su * si,
        -so * si,                   co * si,                 -ci,
    );
    b
}

/// Builds B from the orbital axes themselves: rows n, r and b = n × r, each in equatorial components.
///
/// `radial` and `transversal` must be orthonormal; this is how a TLE orbit (whose axes come from the position
/// and velocity vectors) supplies its frame.
pub fn orbital_frame_from_axes<T: RealField + Copy>(transversal: &Vector3<T>, radial: &Vector3<T>) -> Matrix3<T> {
    let b = transversal.cross(radial);
    Matrix3::from_rows(&[transversal.transpose(), radial.transpose(), b.transpose()])
}

impl<T: RealField + Copy> crate::integrity::Visit for Attitude<T> {
    fn visit<V: crate::integrity::Visitor>(&mut self, v: &mut V) {
        let Attitude { pitch, yaw, roll } = self;
        v.real(pitch);
        v.real(yaw);
        v.real(roll);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const DEG: f64 = core::f64::consts::PI / 180.0;

    fn max_abs_diff(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
        (a - b).iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }

    #[test]
    fn a_is_product_of_elementary_rotations_and_orthonormal() {
        let att = Attitude::from_degrees(20.0, 70.0, 10.0).unwrap();
        let a = att.matrix_a();
        assert!(max_abs_diff(&(a * a.transpose()), &Matrix3::identity()) < 1e-15);
        assert!((a.determinant() - 1.0).abs() < 1e-15);
        // Row X_C of (1.14) written independently.
        let (t, p) = (20.0 * DEG, 70.0 * DEG);
        assert!((a.m11 - t.cos() * p.cos()).abs() < 1e-15);
        assert!((a.m12 - t.sin()).abs() < 1e-15);
        assert!((a.m13 + t.cos() * p.sin()).abs() < 1e-15);
    }

    #[test]
    fn zero_attitude_is_identity() {
        let a = Attitude::new(0.0, 0.0, 0.0).unwrap().matrix_a();
        assert!(max_abs_diff(&a, &Matrix3::identity()) == 0.0);
    }

    #[test]
    fn b_rows_are_orthonormal_and_b_is_minus_angular_momentum() {
        let bm = equatorial_to_orbital(40.0 * DEG, 50.0 * DEG, 81.0 * DEG);
        assert!(max_abs_diff(&(bm * bm.transpose()), &Matrix3::identity()) < 1e-15);
        let n: Vector3<f64> = bm.row(0).transpose();
        let r: Vector3<f64> = bm.row(1).transpose();
        let b: Vector3<f64> = bm.row(2).transpose();
        assert!((n.cross(&r) - b).norm() < 1e-15);
        // Angular momentum h ∝ r × v ∝ r × n = −b; for i < 90° its Z component is positive.
        assert!(b.z < 0.0);
        // At u = 0 the radial axis points at the ascending node (cos Ω, sin Ω, 0).
        let b0 = equatorial_to_orbital(40.0 * DEG, 50.0 * DEG, 0.0);
        assert!((b0.m21 - (40.0 * DEG).cos()).abs() < 1e-15);
        assert!((b0.m22 - (40.0 * DEG).sin()).abs() < 1e-15);
        assert!(b0.m23.abs() < 1e-15);
    }

    #[test]
    fn non_finite_angles_are_rejected_with_values() {
        let e = Attitude::new(f64::NAN, 1.0, 2.0).unwrap_err();
        match e {
            FramesError::NonFiniteAngle { yaw_rad, roll_rad, .. } => {
                assert_eq!(yaw_rad, 1.0);
                assert_eq!(roll_rad, 2.0);
            }
            other => panic!("unexpected {other:?}"),
        }
        assert!(Attitude::new(0.0f32, f32::INFINITY, 0.0).is_err());
    }

    #[test]
    fn degenerate_quaternion_rejected() {
        assert!(matches!(
            Attitude::<f64>::from_quaternion([0.0, 0.0, 0.0, 0.0]),
            Err(FramesError::DegenerateQuaternion { .. })
        ));
        assert!(Attitude::<f64>::from_quaternion([f64::NAN, 0.0, 0.0, 1.0]).is_err());
    }

    #[test]
    fn non_rotation_rejected() {
        let m = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0);
        assert!(matches!(
            Attitude::from_matrix_a(&m),
            Err(FramesError::NotARotation { .. })
        ));
        let m2 = Matrix3::from_element(f64::NAN);
        assert!(Attitude::from_matrix_a(&m2).is_err());
    }

    #[test]
    fn published_equivalence_holds() {
        // SPEC §2: (ϑ, ψ, γ) and (180° − ϑ, ψ + 180°, γ + 180°) give the same A.
        let a1 = Attitude::from_degrees(74.0, 27.0, 89.0).unwrap().matrix_a();
        let a2 = Attitude::from_degrees(106.0, 207.0, 269.0).unwrap().matrix_a();
        assert!(max_abs_diff(&a1, &a2) < 1e-15);
    }

    #[test]
    fn wrap_pi_closed_end() {
        let pi = core::f64::consts::PI;
        assert_eq!(wrap_pi(pi), pi);
        assert_eq!(wrap_pi(-pi), pi);
        assert!((wrap_pi(3.0 * pi) - pi).abs() < 1e-15);
        assert!((wrap_pi(-0.5 * pi - 4.0 * pi) + 0.5 * pi).abs() < 1e-12);
    }

    #[test]
    fn gimbal_lock_round_trip() {
        for &pitch in &[90.0, -90.0] {
            for &(yaw, roll) in &[(30.0, 40.0), (-170.0, 120.0), (0.0, 0.0), (180.0, -45.0)] {
                let att = Attitude::from_degrees(pitch, yaw, roll).unwrap();
                let back = Attitude::from_matrix_a(&att.matrix_a()).unwrap();
                assert!(back.is_reduced());
                assert!(
                    max_abs_diff(&back.matrix_a(), &att.matrix_a()) < 1e-7,
                    "{pitch} {yaw} {roll}"
                );
                let q = att.quaternion();
                let qa = Attitude::from_quaternion([q.w, q.i, q.j, q.k]).unwrap();
                assert!(max_abs_diff(&qa.matrix_a(), &att.matrix_a()) < 1e-7);
            }
        }
    }

    #[test]
    fn quaternion_convention_rotates_body_to_orbital() {
        let att = Attitude::from_degrees(10.0, -40.0, 130.0).unwrap();
        let q = att.quaternion();
        assert!(q.w >= 0.0);
        let v_body = Vector3::new(0.3, -0.2, 0.9);
        let v_orb = att.body_to_orbital() * v_body;
        assert!((q * v_body - v_orb).norm() < 1e-14);
    }

    #[test]
    fn a_partials_match_central_differences() {
        let att = Attitude::from_degrees(33.0, -121.0, 57.0).unwrap();
        let d = att.matrix_a_partials();
        let h = 1e-6;
        for (k, dk) in d.iter().enumerate() {
            let mut p = att.as_array();
            let mut m = att.as_array();
            p[k] += h;
            m[k] -= h;
            let ap = Attitude::new(p[0], p[1], p[2]).unwrap().matrix_a();
            let am = Attitude::new(m[0], m[1], m[2]).unwrap().matrix_a();
            let fd = (ap - am) / (2.0 * h);
            // Central-difference truncation error is O(h²) ≈ 1e-12; rounding is ε/h ≈ 1e-10.
            assert!(max_abs_diff(&fd, dk) < 1e-8, "partial {k}");
        }
    }

    #[test]
    fn f32_matches_f64() {
        let a64 = Attitude::from_degrees(45.5, -63.0, 7.0).unwrap().matrix_a();
        let a32 = Attitude::from_degrees(45.5f32, -63.0, 7.0).unwrap().matrix_a();
        let a32_64: Matrix3<f64> = a32.cast();
        // f32 trig on O(1) arguments is within a few ulp (≈ 1e-7).
        assert!(max_abs_diff(&a64, &a32_64) < 1e-6);
    }

    fn any_angle() -> impl Strategy<Value = f64> {
        -20.0f64..20.0
    }

    proptest! {
        #[test]
        fn reduction_preserves_dcm(p in any_angle(), y in any_angle(), r in any_angle()) {
            let att = Attitude::new(p, y, r).unwrap();
            let red = att.reduced();
            prop_assert!(red.is_reduced());
            // Reduction adds multiples of π; each adds ≈ 1 ulp of |angle| ≤ 20 to the argument.
            prop_assert!(max_abs_diff(&att.matrix_a(), &red.matrix_a()) < 1e-13);
        }

        #[test]
        fn reduction_is_idempotent(p in any_angle(), y in any_angle(), r in any_angle()) {
            let red = Attitude::new(p, y, r).unwrap().reduced();
            prop_assert_eq!(red.reduced(), red);
        }

        #[test]
        fn dcm_quaternion_angles_round_trip(
            p in -core::f64::consts::FRAC_PI_2..=core::f64::consts::FRAC_PI_2,
            y in -3.2f64..3.2,
            r in -3.2f64..3.2,
        ) {
            let att = Attitude::new(p, y, r).unwrap().reduced();
            let a = att.matrix_a();
            let from_a = Attitude::from_matrix_a(&a).unwrap();
            prop_assert!(from_a.is_reduced());
            // Away from gimbal lock the angles themselves come back; near it, only the rotation is defined.
            prop_assert!(max_abs_diff(&from_a.matrix_a(), &a) < 1e-7);
            let q = att.quaternion();
            let from_q = Attitude::from_quaternion([q.w, q.i, q.j, q.k]).unwrap();
            prop_assert!(max_abs_diff(&from_q.matrix_a(), &a) < 1e-7);
            prop_assert!(att.rotation_angle_to(&from_q) < 1e-7);
            if p.cos() > 1e-3 {
                prop_assert!((from_a.pitch - att.pitch).abs() < 1e-9);
                prop_assert!(wrap_pi(from_a.yaw - att.yaw).abs() < 1e-9);
                prop_assert!(wrap_pi(from_a.roll - att.roll).abs() < 1e-9);
            }
        }

        #[test]
        fn rotation_angle_is_a_metric_on_equivalents(p in any_angle(), y in any_angle(), r in any_angle()) {
            let att = Attitude::new(p, y, r).unwrap();
            prop_assert!(att.rotation_angle_to(&att.reduced()) < 1e-7);
            let tilted = Attitude::new(p, y, r + 0.1).unwrap();
            // A pure roll increment of 0.1 rad is a rotation by exactly 0.1 rad.
            prop_assert!((att.rotation_angle_to(&tilted) - 0.1).abs() < 1e-7);
        }
    }
}
