//! Recursive attitude estimation: a multiplicative extended Kalman filter (MEKF) on the flux measurements
//! (issue 12).
//!
//! **State.** The reference attitude is kept as the matrix A (1.14) of the current epoch (`v_body = A v_orb`); the
//! filter's error state is the body-frame rotation vector δθ of [`crate::attitude::rotation_jacobian`]'s
//! convention, A_true = exp(−[δθ×]) Â, and, when a gyro is used, the gyro bias error δb (rad/s). The covariance is
//! 6×6 internally; without a gyro only its attitude block is used and the bias block stays zero.
//!
//! **Prediction** from epoch k−1 to k (Δt = t_k − t_{k−1}, orbital frames B_{k−1}, B_k):
//!
//! * without a gyro the attitude is held constant in the chosen [`Frame`]: Â_k = Â_{k−1} M with
//!   M = B_{k−1} B_kᵀ (inertial) or I (orbital); P_θθ += q Δt I ([`FilterConfig::process_noise_rad2_s`]);
//! * with a gyro reading ω_m (body axes, rad/s, relative to the inertial frame) the body turns by
//!   Φ = exp(−[ω̂ Δt]×), ω̂ = ω_m − b̂: Â_k = Φ Â_{k−1} B_{k−1} B_kᵀ, and the error propagates as
//!   δθ_k = Φ δθ_{k−1} − Δt δb (from δθ̇ = −[ω̂×] δθ − δb), with angle-random-walk and bias-random-walk noise.
//!
//! **Update.** The flux model gives each sensor's flux and its Jacobian with respect to δθ
//! ([`crate::attitude::window::rotation_flux_jacobian`]). Each sensor's innovation ν_m = q_m^exp − q_m(Â) is
//! gated on its own: with S_m = H_m P H_mᵀ + σ_m², a sensor with ν_m²/S_m above the χ²₁ gate
//! ([`FilterConfig::gate_chi2`], default 10.83, the 99.9 % point) is rejected for this epoch. The accepted
//! sensors are then applied as sequential scalar updates (Joseph form) against the same linearisation, which for
//! independent noise equals the batch update; the epoch's NIS is the sum of the sequential ν̃²/S̃, distributed
//! as χ² with as many degrees of freedom as accepted sensors when the filter is consistent. The error state is
//! then folded into Â (and b̂) and reset to zero.

use crate::attitude::window::{rotation_flux_jacobian, Frame, WindowError};
use crate::attitude::{rotation_jacobian, AttitudeError, Bound, FluxModel, MAX_SENSORS};
use crate::frames::Attitude;
use nalgebra::{convert, Matrix3, Matrix6, RealField, Rotation3, UnitQuaternion, Vector3, Vector6};

/// Gyro noise model (continuous-time densities).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GyroNoise<T> {
    /// Angle random walk σ_v² (rad²/s).
    pub angle_random_walk_rad2_s: T,
    /// Bias random walk σ_u² (rad²/s³).
    pub bias_random_walk_rad2_s3: T,
    /// Initial 1σ of the bias (rad/s).
    pub initial_bias_sigma_rad_s: T,
}

/// Settings of the filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterConfig<T> {
    /// The frame the attitude is held in when no gyro is given.
    pub frame: Frame,
    /// Process noise q on δθ (rad²/s), added as q Δt per prediction, with or without gyro.
    pub process_noise_rad2_s: T,
    /// A gyro and its noise; `None` for the gyro-less filter.
    pub gyro: Option<GyroNoise<T>>,
    /// Per-sensor χ²₁ gate on ν²/S; 10.83 is the 99.9 % point.
    pub gate_chi2: T,
    /// The prior 1σ (rad) given to an axis the initial covariance leaves unobserved (see [`Mekf::new`]): an
    /// eigenvalue at or below √ε × the largest (rank deficit, e.g. yaw held in shadow, or rounding that makes it
    /// slightly negative) is raised to the larger of this variance and the largest eigenvalue. Default 30°, the
    /// study's start when there is no bound at all; the filter's linearisation only holds for errors of that order,
    /// so an axis that is truly unknown (any yaw) still needs a measurement that observes it.
    pub unobserved_sigma_rad: T,
}

impl<T: RealField + Copy> Default for FilterConfig<T> {
    /// Inertially held, q = 1e-10 rad²/s (10 µrad/√s), no gyro, gate 10.83.
    fn default() -> Self {
        FilterConfig {
            frame: Frame::Inertial,
            process_noise_rad2_s: convert(1e-10),
            gyro: None,
            gate_chi2: convert(10.83),
            unobserved_sigma_rad: convert(30f64.to_radians()),
        }
    }
}

impl<T: RealField + Copy> FilterConfig<T> {
    /// Checks the parameters' domains.
    pub fn validate(&self) -> Result<(), WindowError> {
        let check = |what: &'static str, v: T, strict: bool| {
            let ok = v.is_finite() && if strict { v > T::zero() } else { v >= T::zero() };
            if ok {
                Ok(())
            } else {
                Err(WindowError::InvalidParameter { what, value: to_f64(v) })
            }
        };
        check(
            "process noise (rad^2/s) must be finite and >= 0",
            self.process_noise_rad2_s,
            false,
        )?;
        check("gate (chi^2) must be finite and > 0", self.gate_chi2, true)?;
        check(
            "unobserved-axis prior sigma (rad) must be finite and > 0",
            self.unobserved_sigma_rad,
            true,
        )?;
        if let Some(g) = self.gyro {
            check(
                "angle random walk (rad^2/s) must be finite and >= 0",
                g.angle_random_walk_rad2_s,
                false,
            )?;
            check(
                "bias random walk (rad^2/s^3) must be finite and >= 0",
                g.bias_random_walk_rad2_s3,
                false,
            )?;
            check(
                "initial bias sigma (rad/s) must be finite and > 0",
                g.initial_bias_sigma_rad_s,
                true,
            )?;
        }
        Ok(())
    }
}

/// What one measurement update did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpdateReport<T> {
    /// Sensors in the epoch.
    pub sensors: usize,
    /// Sensors accepted by the gate.
    pub accepted: usize,
    /// Per sensor: `true` if rejected by the gate.
    pub rejected: [bool; MAX_SENSORS],
    /// Per sensor: the prior ν²/S used by the gate.
    pub gate_statistic: [T; MAX_SENSORS],
    /// The epoch's NIS over the accepted sensors (χ² with `accepted` degrees of freedom if consistent).
    pub nis: T,
}

/// The multiplicative EKF.
#[derive(Debug, Clone, Copy)]
pub struct Mekf<T> {
    /// Unit quaternion whose rotation matrix is Â (orbital → body at the current epoch).
    a: UnitQuaternion<T>,
    bias: Vector3<T>,
    p: Matrix6<T>,
    time_s: T,
    b_matrix: Matrix3<T>,
    config: FilterConfig<T>,
    last: Option<UpdateReport<T>>,
    prior_axes: usize,
}

fn to_f64<T: RealField + Copy>(x: T) -> f64 {
    crate::attitude::problem::to_f64(x)
}

fn check_b<T: RealField + Copy>(b: &Matrix3<T>, epoch: usize) -> Result<(), WindowError> {
    let e = b * b.transpose() - Matrix3::identity();
    let worst = e.iter().fold(0.0f64, |m, v| {
        let a = to_f64(v.abs());
        if a <= m {
            m
        } else {
            a
        }
    });
    let tol = to_f64(T::default_epsilon().sqrt()) * 8.0;
    if !(worst <= tol) || !(to_f64(b.determinant()) > 0.0) {
        return Err(WindowError::NotARotation {
            epoch,
            orthogonality_error: worst,
        });
    }
    Ok(())
}

/// The initial covariance the filter starts from, and how many of its axes were given the prior: the symmetric
/// part of `covariance_rad2` with every eigenvalue λ ≤ √ε · λ_max (ε the type's epsilon: 1.5e-8 in f64, 3.5e-4 in
/// f32, so a condition number above 1/√ε counts as rank-deficient) raised to max(σ_u², λ_max), σ_u =
/// `unobserved_sigma_rad`. Such an axis is unobserved (a bound with yaw held in shadow has rank 2) or lost to
/// rounding, which can leave its eigenvalue slightly negative; the eigenvectors are kept. Errors, with the
/// offending value: a non-finite element, or an eigenvalue below −√ε · max(λ_max, 0) (a covariance that is not
/// positive semi-definite, e.g. a negative variance), or a non-positive or non-finite σ_u.
pub fn regularised_covariance<T: RealField + Copy>(
    covariance_rad2: &Matrix3<T>,
    unobserved_sigma_rad: T,
) -> Result<(Matrix3<T>, usize), WindowError> {
    if !(unobserved_sigma_rad.is_finite() && unobserved_sigma_rad > T::zero()) {
        return Err(WindowError::InvalidParameter {
            what: "unobserved-axis prior sigma (rad) must be finite and > 0",
            value: to_f64(unobserved_sigma_rad),
        });
    }
    if let Some(bad) = covariance_rad2.iter().find(|v| !v.is_finite()) {
        return Err(WindowError::InvalidParameter {
            what: "initial covariance must be finite",
            value: to_f64(*bad),
        });
    }
    let sym = (covariance_rad2 + covariance_rad2.transpose()) * convert::<f64, T>(0.5);
    let eigen = sym.symmetric_eigen();
    let values = eigen.eigenvalues;
    let largest = values.iter().copied().fold(T::zero(), |m, v| if v > m { v } else { m });
    let smallest = values.iter().copied().fold(largest, |m, v| if v < m { v } else { m });
    let tol = largest * T::default_epsilon().sqrt();
    if smallest < -tol {
        return Err(WindowError::InvalidParameter {
            what: "initial covariance must be positive semi-definite (an eigenvalue is negative)",
            value: to_f64(smallest),
        });
    }
    let prior = unobserved_sigma_rad * unobserved_sigma_rad;
    let raised = if prior > largest { prior } else { largest };
    let mut axes = 0;
    let mut diag = Vector3::zeros();
    for (d, &v) in diag.iter_mut().zip(values.iter()) {
        if v <= tol {
            *d = raised;
            axes += 1;
        } else {
            *d = v;
        }
    }
    let v = eigen.eigenvectors;
    let p = v * Matrix3::from_diagonal(&diag) * v.transpose();
    let p = (p + p.transpose()) * convert::<f64, T>(0.5);
    if !p.iter().all(|x| x.is_finite()) || p.cholesky().is_none() {
        // Unreachable for finite input: every eigenvalue is now ≥ √ε · λ_max > 0 or the prior.
        return Err(WindowError::InvalidParameter {
            what: "initial covariance could not be made positive definite",
            value: to_f64(smallest),
        });
    }
    Ok((p, axes))
}

impl<T: RealField + Copy> Mekf<T> {
    /// Starts the filter at an attitude with the covariance of δθ (body frame, rad²), e.g.
    /// [`Bound::rotation_covariance_rad2`] of a snapshot or window solution, at time `time_s` with the epoch's
    /// B (1.20). A singular covariance (an axis left unobserved, e.g. yaw held in shadow) or one made slightly
    /// indefinite by rounding is regularised by [`regularised_covariance`]: each such axis starts with the prior
    /// [`FilterConfig::unobserved_sigma_rad`]; [`Mekf::initial_prior_axes`] says how many. Errors: invalid
    /// settings, a non-finite time, a B that is not a rotation, a covariance with a non-finite element or a
    /// negative eigenvalue (beyond rounding).
    pub fn new(
        attitude: &Attitude<T>,
        covariance_rad2: &Matrix3<T>,
        time_s: T,
        equatorial_to_orbital: &Matrix3<T>,
        config: FilterConfig<T>,
    ) -> Result<Self, WindowError> {
        config.validate()?;
        if !time_s.is_finite() {
            return Err(WindowError::TimeNotIncreasing {
                epoch: 0,
                previous_s: f64::NAN,
                time_s: to_f64(time_s),
            });
        }
        check_b(equatorial_to_orbital, 0)?;
        let (sym, prior_axes) = regularised_covariance(covariance_rad2, config.unobserved_sigma_rad)?;
        let mut p = Matrix6::zeros();
        p.fixed_view_mut::<3, 3>(0, 0).copy_from(&sym);
        if let Some(g) = config.gyro {
            let s2 = g.initial_bias_sigma_rad_s * g.initial_bias_sigma_rad_s;
            p.fixed_view_mut::<3, 3>(3, 3).copy_from(&(Matrix3::identity() * s2));
        }
        Ok(Mekf {
            a: UnitQuaternion::from_matrix(&attitude.matrix_a()),
            bias: Vector3::zeros(),
            p,
            time_s,
            b_matrix: *equatorial_to_orbital,
            config,
            last: None,
            prior_axes,
        })
    }

    /// Starts from a solution's attitude and its Cramér–Rao bound.
    pub fn from_bound(
        attitude: &Attitude<T>,
        bound: &Bound<T>,
        time_s: T,
        equatorial_to_orbital: &Matrix3<T>,
        config: FilterConfig<T>,
    ) -> Result<Self, WindowError> {
        Self::new(
            attitude,
            &bound.rotation_covariance_rad2,
            time_s,
            equatorial_to_orbital,
            config,
        )
    }

    /// Predicts to a new epoch at `time_s` (after the current one) with its B, using the gyro reading (body rate,
    /// rad/s, relative to inertial) when the filter has a gyro. Errors: time not after the current one, a B that
    /// is not a rotation, a missing or non-finite gyro reading when the filter has a gyro.
    pub fn predict(
        &mut self,
        time_s: T,
        equatorial_to_orbital: &Matrix3<T>,
        gyro_rad_s: Option<Vector3<T>>,
    ) -> Result<(), WindowError> {
        if !(time_s.is_finite() && time_s > self.time_s) {
            return Err(WindowError::TimeNotIncreasing {
                epoch: 1,
                previous_s: to_f64(self.time_s),
                time_s: to_f64(time_s),
            });
        }
        check_b(equatorial_to_orbital, 1)?;
        let dt = time_s - self.time_s;
        let to_ref_orbit = self.b_matrix * equatorial_to_orbital.transpose();
        let mut q = Matrix6::zeros();
        q.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * (self.config.process_noise_rad2_s * dt)));
        let (phi_rot, frame_map) = match (self.config.gyro, gyro_rad_s) {
            (Some(g), Some(w)) => {
                if let Some(bad) = w.iter().find(|v| !v.is_finite()) {
                    return Err(WindowError::NonFiniteRate {
                        value_rad_s: to_f64(*bad),
                    });
                }
                let rate = w - self.bias;
                let phi = Rotation3::from_scaled_axis(-(rate * dt)).into_inner();
                let mut f = Matrix6::identity();
                f.fixed_view_mut::<3, 3>(0, 0).copy_from(&phi);
                f.fixed_view_mut::<3, 3>(0, 3).copy_from(&(Matrix3::identity() * -dt));
                let arw = g.angle_random_walk_rad2_s * dt;
                let brw = g.bias_random_walk_rad2_s3;
                let dt2: T = dt * dt;
                let dt3: T = dt2 * dt;
                let three: T = convert(3.0);
                let two: T = convert(2.0);
                let i3 = Matrix3::<T>::identity();
                let qa = q.fixed_view::<3, 3>(0, 0).into_owned();
                q.fixed_view_mut::<3, 3>(0, 0)
                    .copy_from(&(qa + i3 * (arw + brw * dt3 / three)));
                q.fixed_view_mut::<3, 3>(0, 3).copy_from(&(i3 * (-brw * dt2 / two)));
                q.fixed_view_mut::<3, 3>(3, 0).copy_from(&(i3 * (-brw * dt2 / two)));
                q.fixed_view_mut::<3, 3>(3, 3).copy_from(&(i3 * (brw * dt)));
                self.p = f * self.p * f.transpose() + q;
                (phi, to_ref_orbit)
            }
            (Some(_), None) => {
                return Err(WindowError::InvalidParameter {
                    what: "the filter has a gyro: predict needs a gyro reading",
                    value: f64::NAN,
                })
            }
            (None, _) => {
                self.p += q;
                let m = match self.config.frame {
                    Frame::Inertial => to_ref_orbit,
                    Frame::Orbital => Matrix3::identity(),
                };
                (Matrix3::identity(), m)
            }
        };
        let a = phi_rot * self.a.to_rotation_matrix().into_inner() * frame_map;
        self.a = UnitQuaternion::from_matrix(&a);
        self.p = (self.p + self.p.transpose()) * convert::<f64, T>(0.5);
        self.time_s = time_s;
        self.b_matrix = *equatorial_to_orbital;
        Ok(())
    }

    /// Updates with one epoch's measured fluxes and their 1σ (W/m²), from a flux model of the current epoch.
    /// Errors: counts that differ from the model's sensor count, non-finite measurements, σ not finite and
    /// positive, a model error or a non-finite model output.
    pub fn update<M: FluxModel<T>>(
        &mut self,
        model: &M,
        measured_w_m2: &[T],
        sigma_w_m2: &[T],
    ) -> Result<UpdateReport<T>, WindowError> {
        let n = model.sensor_count();
        if measured_w_m2.len() != n || sigma_w_m2.len() != n || n > MAX_SENSORS {
            return Err(WindowError::Count {
                epoch: 0,
                measurements: measured_w_m2.len(),
                sigmas: sigma_w_m2.len(),
                sensors: n,
            });
        }
        for (m, (&q, &s)) in measured_w_m2.iter().zip(sigma_w_m2).enumerate() {
            if !q.is_finite() {
                return Err(WindowError::NonFiniteMeasurement {
                    epoch: 0,
                    sensor: m,
                    value_w_m2: to_f64(q),
                });
            }
            if !(s.is_finite() && s > T::zero()) {
                return Err(WindowError::BadSigma {
                    epoch: 0,
                    sensor: m,
                    value_w_m2: to_f64(s),
                });
            }
        }
        let a = self.a.to_rotation_matrix().into_inner();
        let mut flux = [T::zero(); MAX_SENSORS];
        let mut jac = [[T::zero(); 3]; MAX_SENSORS];
        let att = rotation_flux_jacobian(model, &a, &mut flux, &mut jac)?;
        let mut report = UpdateReport {
            sensors: n,
            accepted: 0,
            rejected: [false; MAX_SENSORS],
            gate_statistic: [T::zero(); MAX_SENSORS],
            nis: T::zero(),
        };
        let row6 = |r: &[T; 3]| Vector6::new(r[0], r[1], r[2], T::zero(), T::zero(), T::zero());
        // Gate each sensor against the prior.
        for (m, ((&q, r), (&meas, &s))) in flux
            .iter()
            .zip(jac.iter())
            .zip(measured_w_m2.iter().zip(sigma_w_m2))
            .enumerate()
        {
            let h = row6(r);
            let nu = meas - q;
            let s2 = (h.transpose() * self.p * h).x + s * s;
            let stat = nu * nu / s2;
            if let Some(slot) = report.gate_statistic.get_mut(m) {
                *slot = stat;
            }
            let reject = !(stat <= self.config.gate_chi2);
            if let Some(slot) = report.rejected.get_mut(m) {
                *slot = reject;
            }
        }
        // Sequential scalar updates of the accepted sensors against the same linearisation.
        let mut x = Vector6::<T>::zeros();
        let mut p = self.p;
        let active = if self.config.gyro.is_some() { 6 } else { 3 };
        for ((r, (&q, (&meas, &s))), &rejected) in jac
            .iter()
            .zip(flux.iter().zip(measured_w_m2.iter().zip(sigma_w_m2)))
            .zip(report.rejected.iter())
        {
            if rejected {
                continue;
            }
            let h = row6(r);
            let nu = meas - q - (h.transpose() * x).x;
            let ph = p * h;
            let s2 = (h.transpose() * ph).x + s * s;
            if !(s2 > T::zero() && s2.is_finite()) {
                continue;
            }
            let mut k = ph / s2;
            for (i, v) in k.iter_mut().enumerate() {
                if i >= active {
                    *v = T::zero();
                }
            }
            x += k * nu;
            let ikh = Matrix6::identity() - k * h.transpose();
            p = ikh * p * ikh.transpose() + k * k.transpose() * (s * s);
            report.nis += nu * nu / s2;
            report.accepted += 1;
        }
        let dtheta: Vector3<T> = x.fixed_rows::<3>(0).into_owned();
        let dbias: Vector3<T> = x.fixed_rows::<3>(3).into_owned();
        let finite = x.iter().all(|v| v.is_finite()) && p.iter().all(|v| v.is_finite()) && report.nis.is_finite();
        if !finite {
            return Err(WindowError::Attitude(AttitudeError::NonFiniteModel {
                pitch_rad: to_f64(att.pitch),
                yaw_rad: to_f64(att.yaw),
                roll_rad: to_f64(att.roll),
            }));
        }
        self.a = UnitQuaternion::from_scaled_axis(-dtheta) * self.a;
        self.bias += dbias;
        self.p = (p + p.transpose()) * convert::<f64, T>(0.5);
        self.last = Some(report);
        Ok(report)
    }

    /// The attitude estimate at the current epoch.
    pub fn attitude(&self) -> Attitude<T> {
        Attitude::from_matrix_a_unchecked(&self.a.to_rotation_matrix().into_inner())
    }

    /// The estimated gyro bias (rad/s); zero without a gyro.
    pub fn bias(&self) -> Vector3<T> {
        self.bias
    }

    /// The covariance of δθ (body frame, rad²).
    pub fn covariance(&self) -> Matrix3<T> {
        self.p.fixed_view::<3, 3>(0, 0).into_owned()
    }

    /// The full 6×6 covariance (δθ, δb); the bias block is zero without a gyro.
    pub fn full_covariance(&self) -> Matrix6<T> {
        self.p
    }

    /// The 1σ of the rotation error (rad): √trace of the δθ covariance.
    pub fn total_sigma_rad(&self) -> T {
        self.covariance().trace().max(T::zero()).sqrt()
    }

    /// Per-angle 1σ (ϑ, ψ, γ) (rad), mapping the δθ covariance by E⁻¹; `None` at gimbal lock.
    pub fn sigma_rad(&self) -> Option<[T; 3]> {
        let e = rotation_jacobian(&self.attitude());
        let ei = e.try_inverse()?;
        let c = ei * self.covariance() * ei.transpose();
        let d = c.diagonal();
        let out = [
            d.x.max(T::zero()).sqrt(),
            d.y.max(T::zero()).sqrt(),
            d.z.max(T::zero()).sqrt(),
        ];
        out.iter().all(|v| v.is_finite()).then_some(out)
    }

    /// The current time (s).
    pub fn time_s(&self) -> T {
        self.time_s
    }

    /// How many axes of the initial covariance were unobserved (or lost to rounding) and started with the prior
    /// [`FilterConfig::unobserved_sigma_rad`] (0 for a positive-definite start).
    pub fn initial_prior_axes(&self) -> usize {
        self.prior_axes
    }

    /// The last update's report, if any.
    pub fn last_update(&self) -> Option<&UpdateReport<T>> {
        self.last.as_ref()
    }
}

#[cfg(test)]
mod tests;
