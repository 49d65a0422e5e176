//! The least-squares problem (3.5): J(ξ) = Σ_m (q_Σm(ξ) − q_m^exp)², ξ = (ϑ, ψ, γ).
//!
//! **Weighted form (issue 12).** [`Problem::with_noise`] (per-sensor σ_m) or [`Problem::with_noise_model`]
//! (σ_m = δ·q_m + σ₀) whiten the problem: the residuals and the Jacobian rows that [`Problem::evaluate`] returns are
//! divided by σ_m (and multiplied by √w_m, the robust-loss weight of the current IRLS pass, 1 otherwise), so that
//! [`Evaluation::cost`] is J_w = Σ_m w_m z_m², z_m = (q_Σm − q_m^exp)/σ_m, and the descent runs unchanged on it.
//! [`Evaluation::flux`] stays the modelled flux in W/m². A problem built with [`Problem::new`] is unweighted and
//! evaluates exactly as before (no scaling is applied at all).

use super::AttitudeError;
use crate::frames::Attitude;
use nalgebra::{convert, RealField, Vector3};

/// The most sensors a problem can hold. Fixed so that every buffer lives on the stack.
pub const MAX_SENSORS: usize = 16;

/// A forward flux model: absorbed flux per sensor and its analytic Jacobian at an attitude.
///
/// `flux::FluxModel` implements this for the physical model; tests implement it with synthetic models.
pub trait FluxModel<T: RealField + Copy> {
    /// The number of sensors M.
    fn sensor_count(&self) -> usize;

    /// Writes the absorbed flux q_Σm (W/m²) of each sensor into `flux[m]` and its partial derivatives
    /// ∂q_Σm/∂(ϑ, ψ, γ) (W/m² per rad) into `jacobian[m]`. Both slices have length [`FluxModel::sensor_count`].
    fn evaluate(&self, attitude: &Attitude<T>, flux: &mut [T], jacobian: &mut [[T; 3]]) -> Result<(), AttitudeError>;

    /// The body-frame unit normals of the sensors, used for the span check. `None` if unknown.
    fn normal(&self, sensor: usize) -> Option<Vector3<T>>;

    /// The orbital-frame geometry the closed-form initializer needs ([`super::init`]). The default, `None`, means
    /// the model cannot say; [`super::Policy::Smart`] then falls back to random restarts.
    fn init_geometry(&self) -> Option<super::init::InitGeometry<T>> {
        None
    }

    /// Which angles the measurement can determine at this epoch. The default says all of them.
    fn observability(&self) -> Observability {
        Observability {
            yaw_observable: true,
            planet_negligible: false,
        }
    }
}

/// What the measurement geometry can determine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Observability {
    /// `false` in shadow: only planet IR remains, which depends on the angle to nadir alone, so rotation about
    /// the radial axis (yaw ψ) is invisible. The solver then holds yaw at 0, as the dissertation does (§2.3).
    pub yaw_observable: bool,
    /// `true` far from the planet, where albedo and planet IR are negligible against direct sunlight: only the Sun
    /// vector is seen and rotation about it is unobservable. The solver still runs; the flag warns.
    pub planet_negligible: bool,
}

/// Residuals, cost and gradient at one attitude.
#[derive(Debug, Clone, Copy)]
pub struct Evaluation<T> {
    /// Number of sensors M (the used prefix of the arrays).
    pub count: usize,
    /// Modelled absorbed flux per sensor (W/m²).
    pub flux: [T; MAX_SENSORS],
    /// Residual q_Σm − q_m^exp per sensor (W/m²); whitened, √w_m (q_Σm − q_m^exp)/σ_m (dimensionless), for a
    /// weighted problem.
    pub residual: [T; MAX_SENSORS],
    /// Jacobian rows ∂q_Σm/∂(ϑ, ψ, γ) (W/m² per rad); whitened (× √w_m/σ_m, per rad) for a weighted problem.
    pub jacobian: [[T; 3]; MAX_SENSORS],
    /// J (W²/m⁴), or J_w (dimensionless) for a weighted problem: the sum of squared `residual`.
    pub cost: T,
    /// ∇J = 2 Σ_m r_m ∂q_m/∂ξ (W²/m⁴ per rad), in the same (whitened) units as `cost`.
    pub gradient: Vector3<T>,
}

impl<T: RealField + Copy> Evaluation<T> {
    /// An all-zero record, for [`Problem::evaluate_into`] to fill.
    pub fn empty() -> Self {
        Evaluation {
            count: 0,
            flux: [T::zero(); MAX_SENSORS],
            residual: [T::zero(); MAX_SENSORS],
            jacobian: [[T::zero(); 3]; MAX_SENSORS],
            cost: T::zero(),
            gradient: Vector3::zeros(),
        }
    }
}

/// The problem: a flux model and the measured absorbed fluxes.
#[derive(Debug)]
pub struct Problem<'a, T, M> {
    model: &'a M,
    measured: [T; MAX_SENSORS],
    count: usize,
    /// σ_m (W/m²) of a weighted problem; `None` for the unweighted functional (3.5).
    sigma: Option<[T; MAX_SENSORS]>,
    /// The IRLS weights w_m (1 unless a robust pass set them).
    weight: [T; MAX_SENSORS],
    /// √w_m / σ_m, the whitening factor of each residual and Jacobian row.
    scale: [T; MAX_SENSORS],
}

// Manual impls: the model is held by reference, so the problem is `Copy` whatever `M` is.
impl<T: Copy, M> Clone for Problem<'_, T, M> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T: Copy, M> Copy for Problem<'_, T, M> {}

impl<'a, T: RealField + Copy, M: FluxModel<T>> Problem<'a, T, M> {
    /// Builds the problem, validating the measurement.
    ///
    /// Errors: fewer than three sensors, more than [`MAX_SENSORS`], a measurement count that differs from the
    /// sensor count, NaN/infinite or negative fluxes, and sensor normals that span fewer than three dimensions.
    #[inline(never)]
    pub fn new(model: &'a M, measured_w_m2: &[T]) -> Result<Self, AttitudeError> {
        let count = model.sensor_count();
        if count < 3 {
            return Err(AttitudeError::TooFewSensors { count });
        }
        if count > MAX_SENSORS {
            return Err(AttitudeError::TooManySensors {
                count,
                max: MAX_SENSORS,
            });
        }
        if measured_w_m2.len() != count {
            return Err(AttitudeError::MeasurementCount {
                measurements: measured_w_m2.len(),
                sensors: count,
            });
        }
        let mut measured = [T::zero(); MAX_SENSORS];
        for (index, (slot, &q)) in measured.iter_mut().zip(measured_w_m2).enumerate() {
            let v = to_f64(q);
            if !q.is_finite() {
                return Err(AttitudeError::NonFiniteFlux {
                    sensor: index,
                    value_w_m2: v,
                });
            }
            if q < T::zero() {
                return Err(AttitudeError::NegativeFlux {
                    sensor: index,
                    value_w_m2: v,
                });
            }
            *slot = q;
        }
        check_span(model, count)?;
        Ok(Problem {
            model,
            measured,
            count,
            sigma: None,
            weight: [T::one(); MAX_SENSORS],
            scale: [T::one(); MAX_SENSORS],
        })
    }

    /// The weighted problem: [`Problem::new`]'s checks, and per-sensor flux noise `sigma_w_m2` (W/m², one per
    /// sensor, e.g. the inverse solver's σ_q combined with a [`super::NoiseModel`] by
    /// [`super::NoiseModel::sigma_with`]). Residuals and Jacobian rows are divided by σ_m (see the module docs).
    ///
    /// Errors: those of [`Problem::new`]; a σ count that differs from the sensor count
    /// ([`AttitudeError::MeasurementCount`]); a σ that is not finite and positive ([`AttitudeError::InvalidSigma`]).
    pub fn with_noise(model: &'a M, measured_w_m2: &[T], sigma_w_m2: &[T]) -> Result<Self, AttitudeError> {
        let mut p = Self::new(model, measured_w_m2)?;
        if sigma_w_m2.len() != p.count {
            return Err(AttitudeError::MeasurementCount {
                measurements: sigma_w_m2.len(),
                sensors: p.count,
            });
        }
        let mut sigma = [T::one(); MAX_SENSORS];
        for (index, ((slot, scale), &s)) in sigma.iter_mut().zip(p.scale.iter_mut()).zip(sigma_w_m2).enumerate() {
            if !(s.is_finite() && s > T::zero()) {
                return Err(AttitudeError::InvalidSigma {
                    sensor: index,
                    value_w_m2: to_f64(s),
                });
            }
            *slot = s;
            *scale = T::one() / s;
        }
        p.sigma = Some(sigma);
        Ok(p)
    }

    /// The weighted problem with σ_m = δ·q_m + σ₀ from the measured fluxes ([`super::NoiseModel::sigma`]).
    pub fn with_noise_model(
        model: &'a M,
        measured_w_m2: &[T],
        noise: &super::NoiseModel<T>,
    ) -> Result<Self, AttitudeError> {
        Self::new(model, measured_w_m2)?.weighted_by(noise)
    }

    /// This problem weighted by a noise model (σ_m from its measured fluxes); an already weighted problem is
    /// re-weighted.
    pub fn weighted_by(&self, noise: &super::NoiseModel<T>) -> Result<Self, AttitudeError> {
        let mut sigma = [T::one(); MAX_SENSORS];
        for (slot, &q) in sigma.iter_mut().zip(self.measured()) {
            *slot = noise.sigma(q);
        }
        Self::with_noise(self.model, self.measured(), sigma.get(..self.count).unwrap_or(&[]))
    }

    /// Whether the problem is weighted (built by [`Problem::with_noise`] or [`Problem::with_noise_model`]).
    pub fn is_weighted(&self) -> bool {
        self.sigma.is_some()
    }

    /// σ_m per sensor (W/m²) of a weighted problem.
    pub fn sigmas(&self) -> Option<&[T]> {
        self.sigma.as_ref().and_then(|s| s.get(..self.count))
    }

    /// The IRLS weights w_m of the current robust pass (all 1 unless set by [`Problem::reweighted`]).
    pub fn weights(&self) -> &[T] {
        self.weight.get(..self.count).unwrap_or(&[])
    }

    /// A copy with IRLS weights `weights` (one per sensor, each finite and ≥ 0; missing entries count as 1).
    /// Only a weighted problem is reweighted; an unweighted one is returned unchanged.
    pub fn reweighted(&self, weights: &[T]) -> Self {
        let mut p = *self;
        if let Some(sigma) = self.sigma.as_ref() {
            for (m, (w, s)) in p.weight.iter_mut().zip(p.scale.iter_mut()).enumerate().take(self.count) {
                let new = weights.get(m).copied().unwrap_or(T::one());
                *w = if new.is_finite() && new >= T::zero() {
                    new
                } else {
                    T::one()
                };
                *s = w.sqrt() / sigma.get(m).copied().unwrap_or(T::one());
            }
        }
        p
    }

    /// The number of sensors.
    pub fn sensor_count(&self) -> usize {
        self.count
    }

    /// The measured fluxes (W/m²).
    pub fn measured(&self) -> &[T] {
        self.measured.get(..self.count).unwrap_or(&[])
    }

    /// The model.
    pub fn model(&self) -> &'a M {
        self.model
    }

    /// Evaluates residuals, J and ∇J at an attitude.
    pub fn evaluate(&self, attitude: &Attitude<T>) -> Result<Evaluation<T>, AttitudeError> {
        let mut e = Evaluation::empty();
        self.evaluate_into(attitude, &mut e)?;
        Ok(e)
    }

    /// [`Problem::evaluate`] into an existing record, which it overwrites whole (on an error its contents are
    /// unspecified). Lets a caller reuse one buffer instead of holding returned copies (a microcontroller's
    /// stack).
    pub fn evaluate_into(&self, attitude: &Attitude<T>, e: &mut Evaluation<T>) -> Result<(), AttitudeError> {
        let n = self.count;
        e.count = n;
        e.flux.fill(T::zero());
        e.residual.fill(T::zero());
        e.jacobian.fill([T::zero(); 3]);
        e.cost = T::zero();
        e.gradient = Vector3::zeros();
        let (flux, jac) = match (e.flux.get_mut(..n), e.jacobian.get_mut(..n)) {
            (Some(f), Some(j)) => (f, j),
            _ => {
                return Err(AttitudeError::TooManySensors {
                    count: n,
                    max: MAX_SENSORS,
                })
            }
        };
        self.model.evaluate(attitude, flux, jac)?;
        let two: T = convert(2.0);
        for m in 0..n {
            let (Some(&q), Some(&meas), Some(row)) = (e.flux.get(m), self.measured.get(m), e.jacobian.get(m)) else {
                break;
            };
            let mut r = q - meas;
            let mut g = Vector3::new(row[0], row[1], row[2]);
            if self.sigma.is_some() {
                let s = self.scale.get(m).copied().unwrap_or(T::one());
                r *= s;
                g *= s;
                if let Some(slot) = e.jacobian.get_mut(m) {
                    *slot = [g.x, g.y, g.z];
                }
            }
            if let Some(slot) = e.residual.get_mut(m) {
                *slot = r;
            }
            e.cost += r * r;
            e.gradient += g * (two * r);
        }
        if !(e.cost.is_finite() && e.gradient.iter().all(|g| g.is_finite())) {
            return Err(AttitudeError::NonFiniteModel {
                pitch_rad: to_f64(attitude.pitch),
                yaw_rad: to_f64(attitude.yaw),
                roll_rad: to_f64(attitude.roll),
            });
        }
        Ok(())
    }
}

/// Checks that the sensor normals span three dimensions: the smallest eigenvalue of Σ N Nᵀ must exceed a
/// tolerance (normals are unit, so the trace is M).
#[inline(never)]
fn check_span<T: RealField + Copy, M: FluxModel<T>>(model: &M, count: usize) -> Result<(), AttitudeError> {
    let mut scatter = nalgebra::Matrix3::<T>::zeros();
    let mut known = 0usize;
    for m in 0..count {
        if let Some(n) = model.normal(m) {
            scatter += n * n.transpose();
            known += 1;
        }
    }
    if known < count {
        // The model cannot say; the solver's singular-step guard still protects the descent.
        return Ok(());
    }
    let eig = scatter.symmetric_eigenvalues();
    let smallest = eig.iter().fold(T::max_value().unwrap_or(T::one()), |a, &b| a.min(b));
    // A rank-2 layout has smallest eigenvalue 0 up to rounding; 1e-4 of a single normal's weight is far above
    // f32 rounding (≈1e-7 · M) and far below any real three-axis layout (a cube gives 2).
    let tol: T = convert(1e-4);
    if !(smallest > tol) {
        return Err(AttitudeError::NormalsDoNotSpan {
            smallest_eigenvalue: to_f64(smallest),
        });
    }
    Ok(())
}

pub(crate) fn to_f64<T: RealField + Copy>(x: T) -> f64 {
    x.to_subset().unwrap_or(f64::NAN)
}
