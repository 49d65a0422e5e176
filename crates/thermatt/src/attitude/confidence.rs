//! When an attitude may be called *confident* (issue 12).
//!
//! A snapshot (or a window) of fluxes can be genuinely ambiguous: a distinct attitude may fit the noisy fluxes
//! about as well as the truth. The verdict therefore looks at three things, all in the noise-weighted cost J_w
//! (the sum of squared whitened residuals, [`super::noise`]):
//!
//! 1. **Rivals.** Each distinct candidate minimum k gets its likelihood ratio against the best,
//!    Λ_k = exp(−(J_w,k − J_w,best)/2). A candidate is *plausible* when Λ_k ≥ `min_likelihood_ratio`.
//! 2. **Fit.** The best J_w must be consistent with the noise model: J_w,best ≤ `max_cost_per_dof` · (N − n),
//!    with N measurements and n determined angles. A fit far worse than the noise predicts means the model or the
//!    noise level is wrong, and then no ratio can be trusted.
//! 3. **Precision.** The predicted total 1σ ([`super::information::Bound::total_sigma_rad`]) must be at most
//!    `max_sigma_rad`.
//!
//! The estimate is confident only if no rival is plausible, the fit is consistent and the precision is enough.

use super::information::Bound;
use super::{AttitudeError, MAX_CANDIDATES};
use nalgebra::{convert, RealField};

/// The thresholds of the verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConfidenceConfig<T> {
    /// A rival with likelihood ratio at or above this is plausible (dimensionless, in (0, 1)).
    pub min_likelihood_ratio: T,
    /// The largest J_w per degree of freedom accepted as consistent with the noise model.
    pub max_cost_per_dof: T,
    /// The largest predicted total 1σ for a confident estimate (rad).
    pub max_sigma_rad: T,
}

impl<T: RealField + Copy> Default for ConfidenceConfig<T> {
    /// Λ ≥ 10⁻³ (ΔJ_w ≤ 13.8) is plausible; J_w/dof ≤ 4; total 1σ ≤ 5°.
    ///
    /// Calibrated by `thermatt montecarlo --confidence` (docs/ACCURACY.md, "Weighted fit, information bound and
    /// confidence"). The first threshold, 10⁻², let 3 of 12 784 sunlit snapshots (seed 2026, 4000 random
    /// geometries) through as confident and wrong, each with its rival on the table at Λ = 1.6–9.2·10⁻³; on a fresh
    /// campaign (seed 2027, the same size) 10⁻³ left none at 1, 3 and 5 % noise (0 of 3155 sunlit snapshots each:
    /// 95 % upper bound 0.095 %), at the price of 6.2 / 17.7 / 29.4 % of sunlit snapshots not confident.
    /// J_w/dof ≤ 4 rejects a correct model with probability P(χ²₃ > 12) = 0.7 % (six sensors, three angles) and
    /// catches a noise model that understates the noise by half or more. 5° total 1σ is the precision below which
    /// an answer is worth calling confident against the dissertation's 1–8° accuracy.
    fn default() -> Self {
        ConfidenceConfig {
            min_likelihood_ratio: convert(1e-3),
            max_cost_per_dof: convert(4.0),
            max_sigma_rad: convert(5.0_f64.to_radians()),
        }
    }
}

impl<T: RealField + Copy> ConfidenceConfig<T> {
    /// Checks every threshold: the ratio in (0, 1), the others finite and positive.
    pub fn validate(&self) -> Result<(), AttitudeError> {
        let r = self.min_likelihood_ratio;
        if !(r > T::zero() && r < T::one()) {
            return Err(AttitudeError::InvalidParameter {
                what: "minimum likelihood ratio must be in (0, 1)",
                value: super::problem::to_f64(r),
            });
        }
        for (what, v) in [
            (
                "maximum cost per degree of freedom must be finite and > 0",
                self.max_cost_per_dof,
            ),
            ("maximum 1-sigma (rad) must be finite and > 0", self.max_sigma_rad),
        ] {
            if !(v.is_finite() && v > T::zero()) {
                return Err(AttitudeError::InvalidParameter {
                    what,
                    value: super::problem::to_f64(v),
                });
            }
        }
        Ok(())
    }
}

/// Why an estimate is not confident (the first reason that applies, in this order).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Doubt {
    /// Confident: none applies.
    None,
    /// The information matrix is singular or no bound was available.
    NoBound,
    /// The best fit is worse than the noise model allows.
    PoorFit,
    /// A distinct candidate is plausible.
    Rival,
    /// The predicted 1σ exceeds the bound.
    Imprecise,
}

impl Doubt {
    /// A short lower-case name (`none`, `no-bound`, `poor-fit`, `rival`, `imprecise`), for logs and tables.
    pub fn name(self) -> &'static str {
        match self {
            Doubt::None => "none",
            Doubt::NoBound => "no-bound",
            Doubt::PoorFit => "poor-fit",
            Doubt::Rival => "rival",
            Doubt::Imprecise => "imprecise",
        }
    }
}

/// The verdict on one estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict<T> {
    /// Confident: no plausible rival, a consistent fit and enough precision.
    pub confident: bool,
    /// Why not, or [`Doubt::None`].
    pub doubt: Doubt,
    /// Λ_k of each candidate against the best, best first (the best has 1); `count` are valid.
    pub likelihood_ratio: [T; MAX_CANDIDATES],
    /// Valid entries of `likelihood_ratio`.
    pub count: usize,
    /// Candidates other than the best with Λ_k ≥ the threshold.
    pub plausible_rivals: usize,
    /// J_w of the best over its degrees of freedom (N − n); infinite when N ≤ n.
    pub cost_per_dof: T,
}

/// The verdict, from the weighted costs of the candidates (best first: `weighted_costs[0]` is the estimate), the
/// number of measurements and determined angles, and the bound at the best (if it could be computed).
pub fn assess<T: RealField + Copy>(
    weighted_costs: &[T],
    measurements: usize,
    determined_angles: usize,
    bound: Option<&Bound<T>>,
    config: &ConfidenceConfig<T>,
) -> Verdict<T> {
    let mut v = Verdict {
        confident: false,
        doubt: Doubt::NoBound,
        likelihood_ratio: [T::zero(); MAX_CANDIDATES],
        count: 0,
        plausible_rivals: 0,
        cost_per_dof: T::max_value().unwrap_or(T::one()),
    };
    let Some(&best) = weighted_costs.first() else {
        return v;
    };
    let half: T = convert(0.5);
    for (slot, &c) in v.likelihood_ratio.iter_mut().zip(weighted_costs) {
        let d = (c - best).max(T::zero());
        *slot = if d.is_finite() { (-d * half).exp() } else { T::zero() };
        v.count += 1;
    }
    v.plausible_rivals = v
        .likelihood_ratio
        .iter()
        .take(v.count)
        .skip(1)
        .filter(|&&l| l >= config.min_likelihood_ratio)
        .count();
    if measurements > determined_angles && best.is_finite() {
        let dof: T = convert((measurements - determined_angles) as f64);
        v.cost_per_dof = best / dof;
    }
    v.doubt = match bound {
        None => Doubt::NoBound,
        Some(_) if !(v.cost_per_dof <= config.max_cost_per_dof) => Doubt::PoorFit,
        Some(_) if v.plausible_rivals > 0 => Doubt::Rival,
        Some(b) if !(b.total_sigma_rad <= config.max_sigma_rad) => Doubt::Imprecise,
        Some(_) => Doubt::None,
    };
    v.confident = v.doubt == Doubt::None;
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::Information;
    use crate::frames::Attitude;

    fn bound(sigma: f64) -> Bound<f64> {
        let mut info = Information::new();
        for i in 0..3 {
            let mut row = [0.0; 3];
            row[i] = 1.0;
            info.add_row(row, sigma).unwrap();
        }
        info.bound(&Attitude::new(0.1, 0.2, 0.3).unwrap(), [true; 3]).unwrap()
    }

    #[test]
    fn each_doubt_is_reported() {
        let c = ConfidenceConfig::<f64>::default();
        let b = bound(0.01);
        // 6 measurements, 3 angles: dof 3. J_w = 3 is a typical fit.
        let ok = assess(&[3.0, 40.0], 6, 3, Some(&b), &c);
        assert!(ok.confident, "{ok:?}");
        assert_eq!(ok.plausible_rivals, 0);
        assert!((ok.likelihood_ratio[1] - (-37.0_f64 / 2.0).exp()).abs() < 1e-15);
        assert_eq!(assess(&[3.0, 5.0], 6, 3, Some(&b), &c).doubt, Doubt::Rival);
        assert_eq!(assess(&[30.0, 90.0], 6, 3, Some(&b), &c).doubt, Doubt::PoorFit);
        assert_eq!(assess(&[3.0], 6, 3, None, &c).doubt, Doubt::NoBound);
        assert_eq!(assess(&[3.0], 6, 3, Some(&bound(1.0)), &c).doubt, Doubt::Imprecise);
        assert!(!assess::<f64>(&[], 6, 3, Some(&b), &c).confident);
    }

    #[test]
    fn thresholds_are_validated() {
        let mut c = ConfidenceConfig::<f64>::default();
        assert!(c.validate().is_ok());
        c.min_likelihood_ratio = 1.0;
        assert!(matches!(c.validate(), Err(AttitudeError::InvalidParameter { value, .. }) if value == 1.0));
        c = ConfidenceConfig::default();
        c.max_sigma_rad = f64::NAN;
        assert!(c.validate().is_err());
    }
}
