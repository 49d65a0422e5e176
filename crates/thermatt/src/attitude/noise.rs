//! The measurement-noise model and the loss of the weighted fit (issue 12).
//!
//! The unweighted functional J (3.5) treats every sensor alike. Under the noise model σ_m = δ·q_m + σ₀ the
//! maximum-likelihood functional is the weighted one,
//!
//! J_w(ξ) = Σ_m ρ(z_m),  z_m = (q_Σm(ξ) − q_m^exp) / σ_m,
//!
//! with ρ(z) = z² for least squares. A robust ρ ([`Loss::Huber`], [`Loss::Cauchy`]) grows slower than z² for large
//! |z|, so one disturbed sensor cannot drag the solution (SPEC §7(e)). Robust losses are minimised by iteratively
//! reweighted least squares: each pass weights residual m by [`Loss::weight`] of its whitened residual.

use super::AttitudeError;
use nalgebra::{convert, RealField};

/// The per-sensor flux noise σ_m = δ·|q_m| + σ₀ (W/m²).
///
/// δ is the relative part (calibration, A_S/ε uncertainty), σ₀ the floor (the inverse solver's flux noise at zero
/// flux). Where the inverse heat-conduction solver reports its own σ_q, use that per sensor instead
/// ([`NoiseModel::sigma_with`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseModel<T> {
    /// δ, the relative part (dimensionless, e.g. 0.03 for 3 %).
    pub relative: T,
    /// σ₀, the floor (W/m²).
    pub floor_w_m2: T,
}

impl<T: RealField + Copy> NoiseModel<T> {
    /// Builds the model. Both parts must be finite and non-negative, and the floor positive: a zero floor would give
    /// an infinite weight to a sensor that reads zero (a face in shadow).
    pub fn new(relative: T, floor_w_m2: T) -> Result<Self, AttitudeError> {
        if !(relative.is_finite() && relative >= T::zero()) {
            return Err(AttitudeError::InvalidParameter {
                what: "relative flux noise must be finite and >= 0",
                value: super::problem::to_f64(relative),
            });
        }
        if !(floor_w_m2.is_finite() && floor_w_m2 > T::zero()) {
            return Err(AttitudeError::InvalidParameter {
                what: "flux noise floor (W/m^2) must be finite and > 0",
                value: super::problem::to_f64(floor_w_m2),
            });
        }
        Ok(NoiseModel { relative, floor_w_m2 })
    }

    /// σ_m (W/m²) for a measured flux q_m (W/m²).
    pub fn sigma(&self, measured_w_m2: T) -> T {
        self.relative * measured_w_m2.abs() + self.floor_w_m2
    }

    /// σ_m combining the model with an inverse solver's own flux uncertainty `solver_sigma_w_m2` (W/m²): the two
    /// are independent, so their variances add. A non-finite or negative solver σ is ignored.
    pub fn sigma_with(&self, measured_w_m2: T, solver_sigma_w_m2: T) -> T {
        let model = self.sigma(measured_w_m2);
        if solver_sigma_w_m2.is_finite() && solver_sigma_w_m2 > T::zero() {
            (model * model + solver_sigma_w_m2 * solver_sigma_w_m2).sqrt()
        } else {
            model
        }
    }
}

/// The loss ρ applied to each whitened residual z = r/σ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Loss<T> {
    /// ρ(z) = z²: maximum likelihood under Gaussian noise.
    LeastSquares,
    /// Huber: ρ(z) = z² for |z| ≤ k, 2k|z| − k² beyond. k = 1.345 gives 95 % efficiency under Gaussian noise.
    Huber {
        /// The threshold k (in σ).
        k: T,
    },
    /// Cauchy: ρ(z) = c² ln(1 + z²/c²). c = 2.385 gives 95 % efficiency under Gaussian noise; redescending, so a
    /// gross outlier's pull goes to zero.
    Cauchy {
        /// The scale c (in σ).
        c: T,
    },
}

impl<T: RealField + Copy> Loss<T> {
    /// Huber with the 95 %-efficiency threshold k = 1.345.
    pub fn huber() -> Self {
        Loss::Huber { k: convert(1.345) }
    }

    /// Cauchy with the 95 %-efficiency scale c = 2.385.
    pub fn cauchy() -> Self {
        Loss::Cauchy { c: convert(2.385) }
    }

    /// Checks the parameter: finite and positive.
    pub fn validate(&self) -> Result<(), AttitudeError> {
        let (what, v) = match *self {
            Loss::LeastSquares => return Ok(()),
            Loss::Huber { k } => ("Huber threshold k must be finite and > 0", k),
            Loss::Cauchy { c } => ("Cauchy scale c must be finite and > 0", c),
        };
        if v.is_finite() && v > T::zero() {
            Ok(())
        } else {
            Err(AttitudeError::InvalidParameter {
                what,
                value: super::problem::to_f64(v),
            })
        }
    }

    /// ρ(z).
    pub fn rho(&self, z: T) -> T {
        match *self {
            Loss::LeastSquares => z * z,
            Loss::Huber { k } => {
                let a = z.abs();
                if a <= k {
                    z * z
                } else {
                    let two: T = convert(2.0);
                    two * k * a - k * k
                }
            }
            Loss::Cauchy { c } => c * c * (z * z / (c * c)).ln_1p(),
        }
    }

    /// The IRLS weight w(z) = ρ'(z) / (2z), in (0, 1]: a residual's share of the least-squares pull.
    pub fn weight(&self, z: T) -> T {
        match *self {
            Loss::LeastSquares => T::one(),
            Loss::Huber { k } => {
                let a = z.abs();
                if a <= k {
                    T::one()
                } else {
                    k / a
                }
            }
            Loss::Cauchy { c } => T::one() / (T::one() + z * z / (c * c)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weight_is_the_derivative_of_rho_over_2z() {
        // Central differences of ρ; h = 1e-6 in σ gives truncation ~h² ≈ 1e-12 and rounding ~1e-10/h ≈ 1e-10.
        for loss in [Loss::LeastSquares, Loss::huber(), Loss::cauchy()] {
            for i in -40..=40 {
                let z = f64::from(i) * 0.17 + 0.013;
                let h = 1e-6;
                let d = (loss.rho(z + h) - loss.rho(z - h)) / (2.0 * h);
                let w = loss.weight(z);
                assert!((d / (2.0 * z) - w).abs() < 1e-6, "{loss:?} z={z}: {d} vs {w}");
                assert!(w > 0.0 && w <= 1.0);
            }
        }
    }

    #[test]
    fn rho_is_quadratic_near_zero_and_robust_far_away() {
        for loss in [Loss::huber(), Loss::cauchy()] {
            assert!((loss.rho(0.5_f64) - 0.25).abs() < 0.02, "{loss:?}");
            assert!(
                loss.rho(100.0_f64) < 100.0 * 100.0 / 10.0,
                "{loss:?} must grow slower than z²"
            );
        }
    }

    #[test]
    fn bad_parameters_are_typed_errors_with_the_value() {
        assert!(matches!(
            NoiseModel::new(-0.1_f64, 1.0),
            Err(AttitudeError::InvalidParameter { value, .. }) if value == -0.1
        ));
        assert!(NoiseModel::new(0.03_f64, 0.0).is_err());
        assert!(NoiseModel::new(0.03_f64, f64::NAN).is_err());
        assert!(Loss::Huber { k: 0.0_f64 }.validate().is_err());
        assert!(Loss::Cauchy { c: f64::INFINITY }.validate().is_err());
        let n = NoiseModel::new(0.03_f64, 2.0).unwrap();
        assert!((n.sigma(100.0) - 5.0).abs() < 1e-12);
        assert!((n.sigma_with(100.0, 12.0) - 13.0).abs() < 1e-12);
        assert!((n.sigma_with(100.0, f64::NAN) - 5.0).abs() < 1e-12);
    }
}
