//! The Fisher information of an attitude fit and the Cramér–Rao bound it implies (issue 12).
//!
//! Near the solution each sensor's flux is linear in the angles, q_m(ξ + δξ) ≈ q_m(ξ) + j_m·δξ, with j_m the row
//! ∂q_m/∂(ϑ, ψ, γ) of the analytic Jacobian. With independent Gaussian noise σ_m the Fisher information is
//!
//! F = Σ_m j_mᵀ j_m / σ_m²,
//!
//! and any unbiased estimator has covariance ≥ F⁻¹ (the Cramér–Rao bound). A window of epochs adds the rows of
//! every epoch into one F ([`Information::merge`]). [`Information::bound`] inverts F over the determined angles and
//! also maps the covariance onto a body-frame rotation vector, whose largest eigenvector names the rotation axis
//! the measurement observes worst.

use super::AttitudeError;
use crate::frames::Attitude;
use nalgebra::{convert, Matrix3, RealField, Vector3};

/// An accumulated Fisher information matrix over (ϑ, ψ, γ) (rad⁻²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Information<T> {
    matrix: Matrix3<T>,
    rows: usize,
}

impl<T: RealField + Copy> Default for Information<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// The Cramér–Rao bound at a solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound<T> {
    /// F⁻¹ over the determined angles (rad²), in (ϑ, ψ, γ) order; rows and columns of undetermined angles are 0.
    pub covariance_rad2: Matrix3<T>,
    /// The 1σ of each angle (rad); `None` for an angle that is not determined (yaw held in shadow).
    pub sigma_rad: [Option<T>; 3],
    /// The covariance of the small body-frame rotation vector δθ (rad²) that the angle errors amount to.
    pub rotation_covariance_rad2: Matrix3<T>,
    /// The unit body-frame axis about which the rotation is least well determined (the largest eigenvector of
    /// `rotation_covariance_rad2`). Its sign is arbitrary.
    pub weak_axis_body: Vector3<T>,
    /// The 1σ of rotation about [`Bound::weak_axis_body`] (rad).
    pub weak_sigma_rad: T,
    /// The 1σ of rotation about the best-determined axis (rad).
    pub strong_sigma_rad: T,
    /// √(trace of the rotation covariance) (rad): the RMS of the total rotation error.
    pub total_sigma_rad: T,
    /// The condition number of F over the determined angles (largest over smallest eigenvalue; 1 is ideal).
    pub condition: T,
}

impl<T: RealField + Copy> Information<T> {
    /// No information yet.
    pub fn new() -> Self {
        Information {
            matrix: Matrix3::zeros(),
            rows: 0,
        }
    }

    /// Adds one measurement with Jacobian row `row` (W/m² per rad) and noise `sigma_w_m2` (W/m²).
    ///
    /// Errors: σ not finite and positive, or a non-finite row.
    pub fn add_row(&mut self, row: [T; 3], sigma_w_m2: T) -> Result<(), AttitudeError> {
        if !(sigma_w_m2.is_finite() && sigma_w_m2 > T::zero()) {
            return Err(AttitudeError::InvalidParameter {
                what: "flux noise sigma (W/m^2) must be finite and > 0",
                value: super::problem::to_f64(sigma_w_m2),
            });
        }
        self.add_weighted_row(row, T::one() / (sigma_w_m2 * sigma_w_m2))
    }

    /// Adds one row with weight `weight` (1/σ² times any robust-loss weight, per W²/m⁴).
    ///
    /// Errors: a weight that is not finite and ≥ 0, or a non-finite row.
    pub fn add_weighted_row(&mut self, row: [T; 3], weight: T) -> Result<(), AttitudeError> {
        if !(weight.is_finite() && weight >= T::zero()) {
            return Err(AttitudeError::InvalidParameter {
                what: "information weight must be finite and >= 0",
                value: super::problem::to_f64(weight),
            });
        }
        if let Some(bad) = row.iter().find(|v| !v.is_finite()) {
            return Err(AttitudeError::InvalidParameter {
                what: "Jacobian row must be finite",
                value: super::problem::to_f64(*bad),
            });
        }
        let j = Vector3::new(row[0], row[1], row[2]);
        self.matrix += j * j.transpose() * weight;
        self.rows += 1;
        Ok(())
    }

    /// Adds another accumulation (e.g. another epoch of a window).
    pub fn merge(&mut self, other: &Self) {
        self.matrix += other.matrix;
        self.rows += other.rows;
    }

    /// F (rad⁻²).
    pub fn matrix(&self) -> &Matrix3<T> {
        &self.matrix
    }

    /// Rows added.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The Cramér–Rao bound at `attitude`, over the angles marked `determined` (pitch, yaw, roll).
    ///
    /// Errors: no determined angle, or F singular over the determined angles
    /// ([`AttitudeError::SingularInformation`], with the condition number, infinite when an eigenvalue is 0).
    pub fn bound(&self, attitude: &Attitude<T>, determined: [bool; 3]) -> Result<Bound<T>, AttitudeError> {
        let k = determined.iter().filter(|&&d| d).count();
        if k == 0 {
            return Err(AttitudeError::InvalidParameter {
                what: "at least one angle must be determined",
                value: 0.0,
            });
        }
        // D selects the determined angles; F is inverted over them by padding the rest with the identity.
        let flag = |d: bool| if d { T::one() } else { T::zero() };
        let mask = Matrix3::from_diagonal(&Vector3::new(
            flag(determined[0]),
            flag(determined[1]),
            flag(determined[2]),
        ));
        let masked = mask * self.matrix * mask;
        let padded = masked + (Matrix3::identity() - mask);
        // The undetermined angles contribute exact zeros to the masked spectrum; keep the k largest.
        let e = masked.symmetric_eigenvalues();
        let mut all = [e.x, e.y, e.z];
        all.sort_unstable_by(|a, b| b.partial_cmp(a).unwrap_or(core::cmp::Ordering::Equal));
        let largest = all.first().copied().unwrap_or(T::zero());
        let smallest = all.get(k.saturating_sub(1)).copied().unwrap_or(T::zero());
        // Relative to the largest eigenvalue, anything below ~1/ε is numerically singular.
        let floor = largest * T::default_epsilon() * convert(1e3);
        if !(largest > T::zero() && smallest > floor) {
            let condition = if smallest > T::zero() {
                super::problem::to_f64(largest / smallest)
            } else {
                f64::INFINITY
            };
            return Err(AttitudeError::SingularInformation { condition });
        }
        let condition = largest / smallest;
        let inverse = padded
            .cholesky()
            .map(|c| c.inverse())
            .ok_or(AttitudeError::SingularInformation {
                condition: super::problem::to_f64(condition),
            })?;
        let cov = mask * inverse * mask;
        let diag = cov.diagonal();
        let sd = |i: bool, v: T| if i { Some(v.max(T::zero()).sqrt()) } else { None };
        let sigma_rad = [
            sd(determined[0], diag.x),
            sd(determined[1], diag.y),
            sd(determined[2], diag.z),
        ];
        let e = rotation_jacobian(attitude);
        let rot = e * cov * e.transpose();
        let se = rot.symmetric_eigen();
        let mut imax = 0;
        let (mut vmax, mut vmin) = (T::min_value().unwrap_or(-T::one()), T::max_value().unwrap_or(T::one()));
        for (i, &v) in se.eigenvalues.iter().enumerate() {
            if v > vmax {
                (imax, vmax) = (i, v);
            }
            if v < vmin {
                vmin = v;
            }
        }
        let axis: Vector3<T> = se.eigenvectors.column(imax).into_owned();
        let norm = axis.norm();
        let weak_axis_body = if norm > T::zero() { axis / norm } else { Vector3::x() };
        let bound = Bound {
            covariance_rad2: cov,
            sigma_rad,
            rotation_covariance_rad2: rot,
            weak_axis_body,
            weak_sigma_rad: vmax.max(T::zero()).sqrt(),
            strong_sigma_rad: vmin.max(T::zero()).sqrt(),
            total_sigma_rad: rot.trace().max(T::zero()).sqrt(),
            condition,
        };
        let finite = bound.covariance_rad2.iter().all(|v| v.is_finite())
            && bound.rotation_covariance_rad2.iter().all(|v| v.is_finite())
            && bound.weak_axis_body.iter().all(|v| v.is_finite());
        if finite {
            Ok(bound)
        } else {
            Err(AttitudeError::SingularInformation {
                condition: super::problem::to_f64(condition),
            })
        }
    }
}

/// The 3×3 matrix E with δθ_body = E · δξ: the body-frame rotation vector of a small change of (ϑ, ψ, γ).
///
/// With `v_body = A · v_orb`, a small body-frame rotation δθ changes A to (I − [δθ×]) A, so
/// [δθ×] = −(∂A/∂ξ_i) Aᵀ δξ_i; column i is the axial vector of −(∂A/∂ξ_i) Aᵀ.
pub fn rotation_jacobian<T: RealField + Copy>(attitude: &Attitude<T>) -> Matrix3<T> {
    let a = attitude.matrix_a();
    let partials = attitude.matrix_a_partials();
    let mut e = Matrix3::zeros();
    for (i, d) in partials.iter().enumerate() {
        let s = -(d * a.transpose());
        let half: T = convert(0.5);
        // Average the two off-diagonal entries of each pair: exact for a skew matrix, robust to rounding.
        let axial = Vector3::new((s.m32 - s.m23) * half, (s.m13 - s.m31) * half, (s.m21 - s.m12) * half);
        e.set_column(i, &axial);
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_jacobian_matches_the_rotation_between_nearby_attitudes() {
        // The rotation angle between ξ and ξ + h·e_i must equal h·|E e_i| to first order. h = 1e-4 rad: the
        // second-order term is ~h² (relative 1e-4) and acos rounding ~ε/h (relative 1e-12), so 1e-3 relative holds.
        let att = Attitude::new(0.3_f64, -1.1, 2.0).unwrap();
        let e = rotation_jacobian(&att);
        let h = 1e-4;
        for i in 0..3 {
            let mut x = att.as_array();
            x[i] += h;
            let other = Attitude::new(x[0], x[1], x[2]).unwrap();
            let angle = att.rotation_angle_to(&other);
            let predicted = h * e.column(i).norm();
            assert!(
                (angle - predicted).abs() < 1e-3 * predicted,
                "{i}: {angle} vs {predicted}"
            );
        }
    }

    #[test]
    fn bound_inverts_a_known_information_and_names_the_weak_axis() {
        // Three rows along the angle axes with σ = 1, 2, 10 give F = diag(1, 1/4, 1/100): σ = (1, 2, 10) rad.
        let mut info = Information::<f64>::new();
        info.add_row([1.0, 0.0, 0.0], 1.0).unwrap();
        info.add_row([0.0, 1.0, 0.0], 2.0).unwrap();
        info.add_row([0.0, 0.0, 1.0], 10.0).unwrap();
        let att = Attitude::new(0.0, 0.0, 0.0).unwrap();
        let b = info.bound(&att, [true; 3]).unwrap();
        let s = b.sigma_rad;
        assert!((s[0].unwrap() - 1.0).abs() < 1e-12 && (s[1].unwrap() - 2.0).abs() < 1e-12);
        assert!((s[2].unwrap() - 10.0).abs() < 1e-12);
        assert!((b.condition - 100.0).abs() < 1e-9);
        // At ξ = 0 roll is rotation about body X (A = R_x(γ)…), so the weak axis is ±X.
        assert!((b.weak_axis_body.x.abs() - 1.0).abs() < 1e-9, "{:?}", b.weak_axis_body);
        assert!((b.weak_sigma_rad - 10.0).abs() < 1e-9);
        assert!((b.total_sigma_rad - (1.0_f64 + 4.0 + 100.0).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn undetermined_angles_are_excluded_and_singular_information_is_an_error() {
        let mut info = Information::<f64>::new();
        info.add_row([1.0, 0.0, 0.0], 1.0).unwrap();
        info.add_row([0.0, 0.0, 1.0], 1.0).unwrap();
        let att = Attitude::new(0.2, 0.0, 0.1).unwrap();
        assert!(matches!(
            info.bound(&att, [true; 3]),
            Err(AttitudeError::SingularInformation { .. })
        ));
        let b = info.bound(&att, [true, false, true]).unwrap();
        assert!(b.sigma_rad[1].is_none());
        assert!((b.sigma_rad[0].unwrap() - 1.0).abs() < 1e-12);
        assert!(info.add_row([1.0, 0.0, 0.0], 0.0).is_err());
        assert!(info.add_row([f64::NAN, 0.0, 0.0], 1.0).is_err());
    }
}
