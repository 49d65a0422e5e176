//! Joint fit of one attitude over a window of epochs (issue 12, multi-epoch estimation).
//!
//! Over K epochs (at most [`MAX_EPOCHS`]), each with its own flux model (anything implementing [`FluxModel`],
//! e.g. [`super::PlateModel`] over that epoch's [`crate::flux::EpochContext`]) and its measured fluxes with a 1σ
//! per sensor, the attitude follows a known [`Motion`] from a reference epoch. The fit minimises
//!
//! ```text
//! J_w = Σ_k Σ_m ρ(z_km),   z_km = (q_km(A_k) − q_km^exp) / σ_km
//! ```
//!
//! over the three rotation parameters of the reference attitude, by Gauss–Newton with Levenberg–Marquardt
//! damping (3×3 normal equations accumulated epoch by epoch; no per-row storage) and, for a robust [`Loss`],
//! iteratively reweighted least squares.
//!
//! ## The mapping to each epoch
//!
//! Write A_k for the matrix A (1.14) at epoch k (`v_body = A_k v_orb,k`) and B_k for that epoch's
//! equatorial → orbital matrix (1.20) (`v_orb,k = B_k v_eq`, [`crate::epoch::EpochGeometry::b_matrix`]). The
//! body attitude in the inertial (equatorial) frame is then C_k = A_k B_k. With the reference epoch r:
//!
//! * **Inertially fixed** ([`Frame::Inertial`]): C_k = C_r, so A_k = A_r · M_k with M_k = B_r B_kᵀ (the rotation
//!   from epoch k's orbital frame to the reference's orbital frame).
//! * **Fixed in the orbital frame** ([`Frame::Orbital`]): A_k = A_r, M_k = I.
//! * **Known body rate** ω (constant in the body frame, rad/s, relative to the chosen frame): the body turns by
//!   P_k = exp(−[ω (t_k − t_r)]×) (the solution of Ċ = −[ω×] C), so A_k = P_k · A_r · M_k.
//!
//! ## The perturbation and the Jacobian chain
//!
//! The unknown is a multiplicative rotation-vector error δθ (reference body frame) on the reference DCM,
//! A_r ← exp(−[δθ×]) A_r, the convention of [`super::rotation_jacobian`] (A(ξ + δξ) ≈ (I − [E δξ ×]) A(ξ)).
//! Because P exp(−[δθ×]) = exp(−[(P δθ)×]) P, the same perturbation is δθ_k = P_k δθ in epoch k's body frame.
//! Each epoch's model gives ∂q/∂ξ_k at its own angles ξ_k = (ϑ, ψ, γ)_k; with δξ_k = E_k⁻¹ δθ_k:
//!
//! ```text
//! ∂q_km/∂δθ = (∂q_km/∂ξ_k) · E_k⁻¹ · P_k
//! ```
//!
//! E_k is singular at gimbal lock (ϑ_k = ±90°, det E = ±cos ϑ): when cos ϑ_k < ε^¼ (1.2e-4 in f64, 1.9e-2 in f32;
//! E⁻¹ then amplifies the analytic Jacobian's rounding by at most 1/ε^¼) the rotation Jacobian of that epoch is
//! taken by central differences of the flux under body-frame rotations of ±h, h = ε^⅓ (6e-6 rad in f64, 5e-3 rad
//! in f32, the step that balances truncation h² against rounding ε/h).
//!
//! ## Starts, minima and the verdict
//!
//! Candidate basins come from snapshot determinations ([`super::solve`]) at a few epochs spread across the window,
//! each candidate propagated to the reference epoch (A_r = P_kᵀ A_k M_kᵀ), plus caller starts and a few uniform
//! random starts (as many as the weighted snapshot solver makes, 100, for a window of one epoch). Distinct minima (farther apart than the merge angle) are kept in a table with their J_w. The
//! Fisher information is merged over all epochs at the best minimum (rows ∂z/∂ξ_r = ∂z/∂δθ · E_r, in the
//! reference epoch's angles) and gives the [`Bound`]; [`super::assess`] gives the [`Verdict`] with N = K·M
//! measurements. The bound is over the reference epoch's angles, so a reference attitude at gimbal lock has no
//! bound (the verdict says so); [`WindowFit::rotation_information`] (over δθ) is regular there, and another
//! reference epoch can be chosen.
//!
//! ## Observability
//!
//! An epoch in shadow contributes only planet IR, which sees the body-frame nadir direction alone, so on its own
//! it says nothing about rotation about the radial axis. It still constrains the other two axes, and in an
//! inertially fixed window the radial axis turns in the body frame between epochs, so sunlit and shadowed epochs
//! together can determine all three. Only when every epoch is in shadow and the attitude is fixed in the orbital
//! frame without rate (the radial axis then never moves in the body), or the window is a single shadowed epoch, is
//! yaw of the reference epoch reported as undetermined ([`WindowFit::determined`]); it keeps whatever value the descent left. Short windows (1 minute,
//! the radial axis turns by ≈ 4°) are weakly observable about that axis; the bound says so and the verdict turns
//! *imprecise*.

use super::confidence::{assess, ConfidenceConfig, Verdict};
use super::information::{rotation_jacobian, Bound, Information};
use super::noise::Loss;
use super::problem::{to_f64, FluxModel, Problem, MAX_SENSORS};
use super::restarts::{random_start, solve, Candidate, Policy, RestartConfig, MAX_CANDIDATES};
use super::AttitudeError;
use crate::frames::Attitude;
use core::fmt;
use nalgebra::{convert, Matrix3, RealField, Rotation3, UnitQuaternion, Vector3};
use rand_core::RngCore;

/// The most epochs in one window. Fixed so that the cost of one evaluation is bounded; buffers are per epoch.
pub const MAX_EPOCHS: usize = 64;

/// The frame in which the attitude is constant (before any known rate).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Frame {
    /// Constant in the inertial (equatorial) frame.
    Inertial,
    /// Constant in the orbital (n, r, b) frame.
    Orbital,
}

/// How the attitude moves across the window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion<T> {
    /// The frame the body is fixed in when the rate is zero.
    pub frame: Frame,
    /// A known body rate relative to `frame`, constant in body axes (rad/s).
    pub body_rate_rad_s: Vector3<T>,
}

impl<T: RealField + Copy> Motion<T> {
    /// Inertially fixed.
    pub fn inertial() -> Self {
        Motion {
            frame: Frame::Inertial,
            body_rate_rad_s: Vector3::zeros(),
        }
    }

    /// Fixed in the orbital frame.
    pub fn orbital() -> Self {
        Motion {
            frame: Frame::Orbital,
            body_rate_rad_s: Vector3::zeros(),
        }
    }

    /// A known body rate (rad/s, body axes) relative to the inertial frame.
    pub fn rate(body_rate_rad_s: Vector3<T>) -> Self {
        Motion {
            frame: Frame::Inertial,
            body_rate_rad_s,
        }
    }
}

/// One epoch of a window.
#[derive(Debug, Clone, Copy)]
pub struct WindowEpoch<'a, T, M> {
    /// The flux model at this epoch.
    pub model: &'a M,
    /// Measured absorbed flux per sensor (W/m²).
    pub measured_w_m2: &'a [T],
    /// 1σ of each measurement (W/m²), e.g. from [`super::NoiseModel::sigma`].
    pub sigma_w_m2: &'a [T],
    /// Time (s) on any common scale; strictly increasing along the window.
    pub time_s: T,
    /// The epoch's matrix B (1.20), `v_orb = B v_eq`.
    pub equatorial_to_orbital: Matrix3<T>,
}

/// Errors of the window fit and of the filter's input checks. Each carries the offending value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WindowError {
    /// No epochs.
    Empty,
    /// More epochs than [`MAX_EPOCHS`].
    TooManyEpochs {
        /// Epochs given.
        count: usize,
        /// The capacity.
        max: usize,
    },
    /// The reference epoch index is outside the window.
    ReferenceOutOfRange {
        /// The index given.
        index: usize,
        /// Epochs in the window.
        count: usize,
    },
    /// An epoch's measurement or σ count differs from its sensor count, or exceeds [`MAX_SENSORS`].
    Count {
        /// Epoch index.
        epoch: usize,
        /// Measurements given.
        measurements: usize,
        /// σ values given.
        sigmas: usize,
        /// Sensors in the model.
        sensors: usize,
    },
    /// A measured flux is NaN or infinite.
    NonFiniteMeasurement {
        /// Epoch index.
        epoch: usize,
        /// Sensor index.
        sensor: usize,
        /// The value (W/m²).
        value_w_m2: f64,
    },
    /// A σ is not finite and positive.
    BadSigma {
        /// Epoch index.
        epoch: usize,
        /// Sensor index.
        sensor: usize,
        /// The value (W/m²).
        value_w_m2: f64,
    },
    /// A time stamp is not finite, or not after the previous one.
    TimeNotIncreasing {
        /// Epoch index.
        epoch: usize,
        /// The previous epoch's time (s); NaN for the first.
        previous_s: f64,
        /// This epoch's time (s).
        time_s: f64,
    },
    /// An epoch's B is not a rotation.
    NotARotation {
        /// Epoch index.
        epoch: usize,
        /// The largest element of |B Bᵀ − I| (NaN if non-finite).
        orthogonality_error: f64,
    },
    /// The body rate is not finite.
    NonFiniteRate {
        /// The offending component (rad/s).
        value_rad_s: f64,
    },
    /// A configuration parameter is out of its domain.
    InvalidParameter {
        /// Which parameter and its domain.
        what: &'static str,
        /// The offending value.
        value: f64,
    },
    /// No start: no caller start, no usable snapshot seed and zero random starts.
    NoStarts,
    /// The flux model or the attitude layer failed.
    Attitude(AttitudeError),
}

impl fmt::Display for WindowError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            WindowError::Empty => f.write_str("the window has no epochs"),
            WindowError::TooManyEpochs { count, max } => write!(f, "{count} epochs given; at most {max} supported"),
            WindowError::ReferenceOutOfRange { index, count } => {
                write!(f, "reference epoch {index} outside a window of {count} epochs")
            }
            WindowError::Count {
                epoch,
                measurements,
                sigmas,
                sensors,
            } => write!(
                f,
                "epoch {epoch}: {measurements} measurements and {sigmas} sigmas for {sensors} sensors (at most {MAX_SENSORS})"
            ),
            WindowError::NonFiniteMeasurement {
                epoch,
                sensor,
                value_w_m2,
            } => write!(f, "epoch {epoch}, sensor {sensor}: measured flux is not finite ({value_w_m2} W/m²)"),
            WindowError::BadSigma {
                epoch,
                sensor,
                value_w_m2,
            } => write!(f, "epoch {epoch}, sensor {sensor}: sigma must be finite and > 0 ({value_w_m2} W/m²)"),
            WindowError::TimeNotIncreasing {
                epoch,
                previous_s,
                time_s,
            } => write!(f, "epoch {epoch}: time {time_s} s is not finite or not after {previous_s} s"),
            WindowError::NotARotation {
                epoch,
                orthogonality_error,
            } => write!(f, "epoch {epoch}: B is not a rotation (max |BBᵀ − I| = {orthogonality_error})"),
            WindowError::NonFiniteRate { value_rad_s } => write!(f, "body rate is not finite ({value_rad_s} rad/s)"),
            WindowError::InvalidParameter { what, value } => write!(f, "{what} (got {value})"),
            WindowError::NoStarts => f.write_str("no start: no caller start, no snapshot seed, zero random starts"),
            WindowError::Attitude(e) => write!(f, "{e}"),
        }
    }
}

impl From<AttitudeError> for WindowError {
    fn from(e: AttitudeError) -> Self {
        WindowError::Attitude(e)
    }
}

/// Settings of the window fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowConfig<T> {
    /// The loss ρ of the standardised residuals.
    pub loss: Loss<T>,
    /// Snapshot determinations at this many epochs spread evenly over the window seed the basins (0 for none).
    pub seed_epochs: usize,
    /// The snapshot solver's settings for those seeds.
    pub snapshot: RestartConfig<T>,
    /// Uniform random starts in addition to the seeds (a window of one epoch tops them up to
    /// `snapshot.confidence_restarts`, [`WindowConfig::random_starts_for`]).
    pub random_starts: usize,
    /// Gauss–Newton / Levenberg–Marquardt iterations per start.
    pub max_iterations: usize,
    /// Stop when a step's rotation is below this (rad).
    pub step_tolerance_rad: T,
    /// Minima closer than this rotation angle (rad) are one candidate.
    pub merge_angle_rad: T,
    /// Thresholds of the confidence verdict.
    pub confidence: ConfidenceConfig<T>,
    /// Goodness-of-fit significance α: besides `confidence.max_cost_per_dof`, the verdict requires J_w below the
    /// upper-α quantile of χ² with N − k degrees of freedom (Wilson–Hilferty), the distribution of J_w at the true
    /// attitude under the noise model for least squares. A fixed per-dof bound is loose for large windows (χ²/ν
    /// concentrates at 1 ± √(2/ν)), so a fit stuck off the true minimum could pass it. `None` keeps the fixed
    /// bound only.
    pub fit_significance: Option<T>,
}

impl<T: RealField + Copy> Default for WindowConfig<T> {
    /// Least squares; snapshot seeds at 3 epochs with the `Smart` policy (8 random restarts after the initializer,
    /// 30 if it falls back); 8 random starts (100 for a window of one epoch, [`WindowConfig::random_starts_for`]);
    /// 50 iterations; step tolerance 1e-9 rad (f64, about 1e-4 rad in f32:
    /// the tolerance is floored at √ε); merge within 1°; default confidence thresholds.
    fn default() -> Self {
        let snapshot = RestartConfig {
            restarts: 30,
            policy: Policy::Smart { restarts: 8 },
            ..RestartConfig::default()
        };
        WindowConfig {
            loss: Loss::LeastSquares,
            seed_epochs: 3,
            snapshot,
            random_starts: 8,
            max_iterations: 50,
            step_tolerance_rad: convert(1e-9),
            merge_angle_rad: T::pi() / convert(180.0),
            confidence: ConfidenceConfig::default(),
            fit_significance: Some(convert(1e-3)),
        }
    }
}

impl<T: RealField + Copy> WindowConfig<T> {
    /// The random starts of a window of `epochs` epochs: [`WindowConfig::random_starts`], except that a window of
    /// one epoch, which is a weighted snapshot with the snapshot's many minima, gets the weighted snapshot
    /// solver's search, random starts topped up to the seed solver's
    /// [`RestartConfig::confidence_restarts`] (100 by default). The verdict can only weigh the minima the search
    /// found: with one seed solve and 8 random starts, 7 of the 12 564 confident single-epoch fits of the window
    /// study (all at 5 % noise) were wrong, 5 of them because the true basin was never descended into, so no
    /// rival was on the table; with 100, 2 of 12 486 remain, both with the true basin found but fitting worse by
    /// just more than the rival threshold (docs/ACCURACY.md, window study). Longer windows keep `random_starts`:
    /// their J_w has far fewer minima (2 of 45 186 confident 1–20-minute results were wrong, both with the true
    /// basin found).
    pub fn random_starts_for(&self, epochs: usize) -> usize {
        if epochs == 1 {
            self.random_starts.max(self.snapshot.confidence_restarts)
        } else {
            self.random_starts
        }
    }

    /// Checks the parameters' domains.
    pub fn validate(&self) -> Result<(), WindowError> {
        self.loss.validate()?;
        self.confidence.validate()?;
        if self.max_iterations == 0 {
            return Err(WindowError::InvalidParameter {
                what: "max_iterations must be > 0",
                value: 0.0,
            });
        }
        if let Some(a) = self.fit_significance {
            if !(a > T::zero() && a < T::one()) {
                return Err(WindowError::InvalidParameter {
                    what: "fit significance must be in (0, 1)",
                    value: to_f64(a),
                });
            }
        }
        for (what, v) in [
            ("step tolerance (rad) must be finite and >= 0", self.step_tolerance_rad),
            ("merge angle (rad) must be finite and >= 0", self.merge_angle_rad),
        ] {
            if !(v.is_finite() && v >= T::zero()) {
                return Err(WindowError::InvalidParameter { what, value: to_f64(v) });
            }
        }
        Ok(())
    }
}

/// The result of a window fit.
#[derive(Debug, Clone, Copy)]
pub struct WindowFit<T> {
    /// The best attitude at the reference epoch.
    pub attitude: Attitude<T>,
    /// J_w at it (dimensionless; χ² for least squares).
    pub cost: T,
    /// Distinct minima at the reference epoch, best first, with J_w as their cost.
    pub candidates: [Option<Candidate<T>>; MAX_CANDIDATES],
    /// Valid entries of `candidates`.
    pub candidate_count: usize,
    /// Fisher information over the reference epoch's angles, merged over all epochs, at the best minimum.
    pub information: Information<T>,
    /// Fisher information over the rotation vector δθ (reference body frame).
    pub rotation_information: Matrix3<T>,
    /// The Cramér–Rao bound, when the information is regular over the determined angles.
    pub bound: Option<Bound<T>>,
    /// The confidence verdict.
    pub verdict: Verdict<T>,
    /// Which reference angles the window determines (yaw is not, when every epoch is in shadow and the attitude is
    /// fixed in the orbital frame, or the window is one shadowed epoch).
    pub determined: [bool; 3],
    /// Total measurements N.
    pub measurements: usize,
    /// Epochs in shadow.
    pub shadow_epochs: usize,
    /// Starts descended.
    pub starts: usize,
    /// Snapshot seeds that failed (e.g. a negative measured flux the snapshot solver rejects).
    pub seed_failures: usize,
    /// Gauss–Newton iterations over all starts.
    pub iterations: usize,
    /// Window evaluations (each is one flux-model call per epoch).
    pub evaluations: usize,
}

impl<T: RealField + Copy> WindowFit<T> {
    /// The valid candidates, best first.
    pub fn candidates(&self) -> impl Iterator<Item = &Candidate<T>> {
        self.candidates.iter().flatten()
    }
}

/// The result of one window evaluation: J_w and the Gauss–Newton normal equations in δθ.
#[derive(Debug, Clone, Copy)]
pub struct WindowEvaluation<T> {
    /// J_w = Σ ρ(z).
    pub cost: T,
    /// ∇J_w with respect to δθ (reference body frame).
    pub gradient: Vector3<T>,
    /// The IRLS Gauss–Newton matrix Σ w ∂zᵀ∂z (half the Gauss–Newton Hessian of J_w).
    pub normal: Matrix3<T>,
    /// The unweighted Σ ∂zᵀ∂z: the Fisher information over δθ.
    pub information: Matrix3<T>,
}

/// A validated window: the epochs, the motion and the reference epoch.
#[derive(Debug, Clone, Copy)]
pub struct Window<'w, 'a, T, M> {
    epochs: &'w [WindowEpoch<'a, T, M>],
    motion: Motion<T>,
    reference: usize,
}

fn orthogonality_error<T: RealField + Copy>(b: &Matrix3<T>) -> f64 {
    let e = b * b.transpose() - Matrix3::identity();
    let mut worst = 0.0f64;
    for v in e.iter() {
        let a = to_f64(v.abs());
        if !(a <= worst) {
            worst = a;
        }
    }
    if !(to_f64(b.determinant()) > 0.0) {
        return f64::NAN;
    }
    worst
}

/// ε^p for the precision `T`.
fn eps_pow<T: RealField + Copy>(p: f64) -> T {
    convert(libm::pow(to_f64(T::default_epsilon()), p))
}

/// The flux of each sensor and its Jacobian with respect to a body-frame rotation vector δθ
/// (A ← exp(−[δθ×]) A) at the attitude with matrix `a`. Returns the attitude angles used.
///
/// The analytic Jacobian ∂q/∂ξ is mapped by E⁻¹ ([`rotation_jacobian`]); near gimbal lock (cos ϑ < ε^¼) central
/// differences of h = ε^⅓ under body rotations are used instead (see the module docs).
pub fn rotation_flux_jacobian<T: RealField + Copy, M: FluxModel<T>>(
    model: &M,
    a: &Matrix3<T>,
    flux: &mut [T],
    jacobian: &mut [[T; 3]],
) -> Result<Attitude<T>, AttitudeError> {
    let n = model.sensor_count();
    let mut j_xi = [[T::zero(); 3]; MAX_SENSORS];
    let (Some(f), Some(jx), Some(jout)) = (flux.get_mut(..n), j_xi.get_mut(..n), jacobian.get_mut(..n)) else {
        return Err(AttitudeError::TooManySensors {
            count: n,
            max: MAX_SENSORS.min(flux.len()).min(jacobian.len()),
        });
    };
    let att = Attitude::from_matrix_a_unchecked(a);
    model.evaluate(&att, f, jx)?;
    let cos_pitch = a.m11.hypot(a.m13);
    let inverse = if cos_pitch > eps_pow::<T>(0.25) {
        rotation_jacobian(&att).try_inverse()
    } else {
        None
    };
    if let Some(ei) = inverse {
        for (out, row) in jout.iter_mut().zip(jx.iter()) {
            let r = nalgebra::RowVector3::new(row[0], row[1], row[2]);
            let m = r * ei;
            *out = [m.x, m.y, m.z];
        }
    } else {
        let h: T = eps_pow(1.0 / 3.0);
        let mut plus = [T::zero(); MAX_SENSORS];
        let mut minus = [T::zero(); MAX_SENSORS];
        let mut scratch = [[T::zero(); 3]; MAX_SENSORS];
        for axis in 0..3 {
            let mut d = Vector3::zeros();
            if let Some(c) = d.get_mut(axis) {
                *c = h;
            }
            for (sign, buf) in [(T::one(), &mut plus), (-T::one(), &mut minus)] {
                let ap = Rotation3::from_scaled_axis(-(d * sign)).into_inner() * a;
                let at = Attitude::from_matrix_a_unchecked(&ap);
                let (Some(bf), Some(sj)) = (buf.get_mut(..n), scratch.get_mut(..n)) else {
                    continue;
                };
                model.evaluate(&at, bf, sj)?;
            }
            let two_h = h + h;
            for ((out, p), m) in jout.iter_mut().zip(plus.iter()).zip(minus.iter()) {
                if let Some(slot) = out.get_mut(axis) {
                    *slot = (*p - *m) / two_h;
                }
            }
        }
    }
    Ok(att)
}

impl<'w, 'a, T: RealField + Copy, M: FluxModel<T>> Window<'w, 'a, T, M> {
    /// Validates and joins the epochs, the motion and the reference epoch index.
    ///
    /// Errors: an empty window, more than [`MAX_EPOCHS`], a reference outside the window, measurement or σ counts
    /// that differ from the sensor count (or exceed [`MAX_SENSORS`]), non-finite measurements, σ not finite and
    /// positive, times not finite and strictly increasing, a B that is not a rotation, a non-finite rate.
    pub fn new(epochs: &'w [WindowEpoch<'a, T, M>], motion: Motion<T>, reference: usize) -> Result<Self, WindowError> {
        if epochs.is_empty() {
            return Err(WindowError::Empty);
        }
        if epochs.len() > MAX_EPOCHS {
            return Err(WindowError::TooManyEpochs {
                count: epochs.len(),
                max: MAX_EPOCHS,
            });
        }
        if reference >= epochs.len() {
            return Err(WindowError::ReferenceOutOfRange {
                index: reference,
                count: epochs.len(),
            });
        }
        if let Some(bad) = motion.body_rate_rad_s.iter().find(|v| !v.is_finite()) {
            return Err(WindowError::NonFiniteRate {
                value_rad_s: to_f64(*bad),
            });
        }
        let mut previous: Option<T> = None;
        for (k, e) in epochs.iter().enumerate() {
            let sensors = e.model.sensor_count();
            if e.measured_w_m2.len() != sensors
                || e.sigma_w_m2.len() != sensors
                || sensors > MAX_SENSORS
                || sensors == 0
            {
                return Err(WindowError::Count {
                    epoch: k,
                    measurements: e.measured_w_m2.len(),
                    sigmas: e.sigma_w_m2.len(),
                    sensors,
                });
            }
            for (m, (&q, &s)) in e.measured_w_m2.iter().zip(e.sigma_w_m2).enumerate() {
                if !q.is_finite() {
                    return Err(WindowError::NonFiniteMeasurement {
                        epoch: k,
                        sensor: m,
                        value_w_m2: to_f64(q),
                    });
                }
                if !(s.is_finite() && s > T::zero()) {
                    return Err(WindowError::BadSigma {
                        epoch: k,
                        sensor: m,
                        value_w_m2: to_f64(s),
                    });
                }
            }
            let ok = e.time_s.is_finite() && previous.is_none_or(|p| e.time_s > p);
            if !ok {
                return Err(WindowError::TimeNotIncreasing {
                    epoch: k,
                    previous_s: previous.map_or(f64::NAN, to_f64),
                    time_s: to_f64(e.time_s),
                });
            }
            previous = Some(e.time_s);
            let err = orthogonality_error(&e.equatorial_to_orbital);
            let tol = to_f64(T::default_epsilon().sqrt()) * 8.0;
            if !(err <= tol) {
                return Err(WindowError::NotARotation {
                    epoch: k,
                    orthogonality_error: err,
                });
            }
        }
        Ok(Window {
            epochs,
            motion,
            reference,
        })
    }

    /// The epochs.
    pub fn epochs(&self) -> &'w [WindowEpoch<'a, T, M>] {
        self.epochs
    }

    /// The reference epoch index.
    pub fn reference(&self) -> usize {
        self.reference
    }

    /// Total measurements N = Σ_k M_k.
    pub fn measurements(&self) -> usize {
        self.epochs.iter().map(|e| e.measured_w_m2.len()).sum()
    }

    /// (P_k, M_k) of epoch k: A_k = P_k A_r M_k.
    fn maps(&self, k: usize) -> Option<(Matrix3<T>, Matrix3<T>)> {
        let e = self.epochs.get(k)?;
        let r = self.epochs.get(self.reference)?;
        let dt = e.time_s - r.time_s;
        let p = Rotation3::from_scaled_axis(-(self.motion.body_rate_rad_s * dt)).into_inner();
        let m = match self.motion.frame {
            Frame::Inertial => r.equatorial_to_orbital * e.equatorial_to_orbital.transpose(),
            Frame::Orbital => Matrix3::identity(),
        };
        Some((p, m))
    }

    /// The attitude at epoch k given the reference attitude (`None` if k is outside the window).
    pub fn attitude_at(&self, reference_attitude: &Attitude<T>, k: usize) -> Option<Attitude<T>> {
        let (p, m) = self.maps(k)?;
        Some(Attitude::from_matrix_a_unchecked(
            &(p * reference_attitude.matrix_a() * m),
        ))
    }

    /// The reference attitude given the attitude at epoch k (`None` if k is outside the window).
    pub fn reference_from(&self, attitude: &Attitude<T>, k: usize) -> Option<Attitude<T>> {
        let (p, m) = self.maps(k)?;
        Some(Attitude::from_matrix_a_unchecked(
            &(p.transpose() * attitude.matrix_a() * m.transpose()),
        ))
    }

    /// J_w, its gradient and the normal equations in δθ at the reference DCM `a_ref` (the matrix A).
    pub fn evaluate_matrix(&self, a_ref: &Matrix3<T>, loss: &Loss<T>) -> Result<WindowEvaluation<T>, WindowError> {
        let mut out = WindowEvaluation {
            cost: T::zero(),
            gradient: Vector3::zeros(),
            normal: Matrix3::zeros(),
            information: Matrix3::zeros(),
        };
        let two: T = convert(2.0);
        for k in 0..self.epochs.len() {
            self.epoch_rows(k, a_ref, |z, row, _sigma| {
                let w = loss.weight(z);
                out.cost += loss.rho(z);
                out.gradient += row * (two * w * z);
                let outer = row * row.transpose();
                out.normal += outer * w;
                out.information += outer;
            })?;
        }
        if !(out.cost.is_finite() && out.gradient.iter().all(|g| g.is_finite())) {
            let att = Attitude::from_matrix_a_unchecked(a_ref);
            return Err(WindowError::Attitude(AttitudeError::NonFiniteModel {
                pitch_rad: to_f64(att.pitch),
                yaw_rad: to_f64(att.yaw),
                roll_rad: to_f64(att.roll),
            }));
        }
        Ok(out)
    }

    /// [`Window::evaluate_matrix`] at a reference attitude.
    pub fn evaluate(
        &self,
        reference_attitude: &Attitude<T>,
        loss: &Loss<T>,
    ) -> Result<WindowEvaluation<T>, WindowError> {
        self.evaluate_matrix(&reference_attitude.matrix_a(), loss)
    }

    /// Calls `f(z, ∂z/∂δθ, σ)` for each sensor of epoch k at the reference DCM.
    fn epoch_rows<F: FnMut(T, Vector3<T>, T)>(
        &self,
        k: usize,
        a_ref: &Matrix3<T>,
        mut f: F,
    ) -> Result<(), WindowError> {
        let (Some(e), Some((p, m))) = (self.epochs.get(k), self.maps(k)) else {
            return Ok(());
        };
        let a_k = p * a_ref * m;
        let mut flux = [T::zero(); MAX_SENSORS];
        let mut jac = [[T::zero(); 3]; MAX_SENSORS];
        rotation_flux_jacobian(e.model, &a_k, &mut flux, &mut jac)?;
        for (((&q, row), &meas), &sigma) in flux.iter().zip(jac.iter()).zip(e.measured_w_m2).zip(e.sigma_w_m2) {
            // ∂q/∂δθ = (∂q/∂δθ_k) P_k, as a column: P_kᵀ (∂q/∂δθ_k)ᵀ.
            let g = p.transpose() * Vector3::new(row[0], row[1], row[2]) / sigma;
            f((q - meas) / sigma, g, sigma);
        }
        Ok(())
    }

    /// One Gauss–Newton / Levenberg–Marquardt descent from a reference attitude. Returns the minimum's DCM, its
    /// J_w, and the iterations and evaluations used.
    fn descend(
        &self,
        start: &Matrix3<T>,
        config: &WindowConfig<T>,
    ) -> Result<(Matrix3<T>, T, usize, usize), WindowError> {
        let mut q = UnitQuaternion::from_matrix(start);
        let mut current = self.evaluate_matrix(&q.to_rotation_matrix().into_inner(), &config.loss)?;
        let mut evaluations = 1;
        let mut lambda: T = convert(1e-3);
        let ten: T = convert(10.0);
        let lambda_max: T = convert(1e12);
        let tol = config
            .step_tolerance_rad
            .max(T::default_epsilon().sqrt() * convert(0.1));
        let mut iterations = 0;
        while iterations < config.max_iterations {
            iterations += 1;
            let h = current.normal;
            let scale = h.trace().abs() * T::default_epsilon() * convert(1e3) + convert::<f64, T>(1e-30);
            let damped = h
                + Matrix3::from_diagonal(&(h.diagonal() * lambda))
                + Matrix3::identity() * (scale * (T::one() + lambda));
            let half: T = convert(0.5);
            let Some(step) = damped.cholesky().map(|c| c.solve(&(-current.gradient * half))) else {
                lambda *= ten;
                if lambda > lambda_max {
                    break;
                }
                continue;
            };
            if !step.iter().all(|s| s.is_finite()) {
                break;
            }
            let trial_q = UnitQuaternion::from_scaled_axis(-step) * q;
            let trial = self.evaluate_matrix(&trial_q.to_rotation_matrix().into_inner(), &config.loss)?;
            evaluations += 1;
            if trial.cost <= current.cost {
                let decrease = current.cost - trial.cost;
                q = trial_q;
                current = trial;
                lambda = (lambda / ten).max(convert(1e-9));
                if step.norm() < tol || decrease <= current.cost * T::default_epsilon() * convert(4.0) {
                    break;
                }
            } else {
                lambda *= ten;
                if lambda > lambda_max || step.norm() < tol {
                    break;
                }
            }
        }
        Ok((
            q.to_rotation_matrix().into_inner(),
            current.cost,
            iterations,
            evaluations,
        ))
    }

    /// Fits the window: descents from `extra_starts` (reference-epoch attitudes), from the propagated candidates
    /// of snapshot determinations at [`WindowConfig::seed_epochs`] epochs, and from
    /// [`WindowConfig::random_starts`] random starts drawn from `rng`; then the table of distinct minima, the
    /// information bound and the verdict.
    pub fn fit<R: RngCore>(
        &self,
        config: &WindowConfig<T>,
        extra_starts: &[Attitude<T>],
        rng: &mut R,
    ) -> Result<WindowFit<T>, WindowError> {
        config.validate()?;
        let mut table = WindowTable::new();
        let mut iterations = 0;
        let mut evaluations = 0;
        let mut starts = 0;
        let mut seed_failures = 0;
        let mut run = |start: &Matrix3<T>, table: &mut WindowTable<T>| -> Result<(), WindowError> {
            let (a, cost, it, ev) = self.descend(start, config)?;
            iterations += it;
            evaluations += ev;
            starts += 1;
            table.insert(Attitude::from_matrix_a_unchecked(&a), cost, config.merge_angle_rad);
            Ok(())
        };
        for s in extra_starts {
            run(&s.matrix_a(), &mut table)?;
        }
        let k_count = self.epochs.len();
        let seeds = config.seed_epochs.min(k_count);
        let mut last_seed = None;
        for i in 0..seeds {
            let k = if seeds > 1 {
                i * (k_count - 1) / (seeds - 1)
            } else {
                self.reference
            };
            if last_seed == Some(k) {
                continue;
            }
            last_seed = Some(k);
            let (Some(e), Some((p, m))) = (self.epochs.get(k), self.maps(k)) else {
                continue;
            };
            let solution = Problem::new(e.model, e.measured_w_m2).and_then(|pb| solve(&pb, &config.snapshot, &[], rng));
            let Ok(solution) = solution else {
                seed_failures += 1;
                continue;
            };
            for c in solution.candidates() {
                let a_ref = p.transpose() * c.attitude.matrix_a() * m.transpose();
                run(&a_ref, &mut table)?;
            }
        }
        for _ in 0..config.random_starts_for(k_count) {
            let s: Attitude<T> = random_start(rng, true);
            run(&s.matrix_a(), &mut table)?;
        }
        let Some(best) = table.slots.first().copied().flatten() else {
            return Err(WindowError::NoStarts);
        };
        let a_ref = best.attitude.matrix_a();
        let eval = self.evaluate_matrix(&a_ref, &config.loss)?;
        let e_ref = rotation_jacobian(&best.attitude);
        let mut information = Information::new();
        let mut shadow_epochs = 0;
        let mut all_yaw_blind = true;
        for k in 0..k_count {
            if let Some(e) = self.epochs.get(k) {
                let yaw = e.model.observability().yaw_observable;
                all_yaw_blind &= !yaw;
                shadow_epochs += usize::from(!yaw);
            }
            let mut failure = None;
            self.epoch_rows(k, &a_ref, |_, g, _| {
                // ∂z/∂ξ_r = ∂z/∂δθ · E_r; σ is already in g.
                let row = e_ref.transpose() * g;
                if let Err(err) = information.add_weighted_row([row.x, row.y, row.z], T::one()) {
                    failure = Some(err);
                }
            })?;
            if let Some(err) = failure {
                return Err(err.into());
            }
        }
        let still = self.motion.frame == Frame::Orbital && self.motion.body_rate_rad_s.iter().all(|w| *w == T::zero());
        let determined = if all_yaw_blind && (still || k_count == 1) {
            [true, false, true]
        } else {
            [true; 3]
        };
        let bound = information.bound(&best.attitude, determined).ok();
        let mut costs = [T::zero(); MAX_CANDIDATES];
        let mut n_costs = 0;
        for (slot, c) in costs.iter_mut().zip(table.slots.iter().flatten()) {
            *slot = c.cost;
            n_costs += 1;
        }
        let measurements = self.measurements();
        let k_det = determined.iter().filter(|d| **d).count();
        let mut confidence = config.confidence;
        if let (Some(alpha), true) = (config.fit_significance, measurements > k_det) {
            let dof = (measurements - k_det) as f64;
            let q = chi2_upper_quantile(dof, to_f64(alpha)) / dof;
            if q.is_finite() {
                confidence.max_cost_per_dof = confidence.max_cost_per_dof.min(convert(q));
            }
        }
        let verdict = assess(
            costs.get(..n_costs).unwrap_or(&[]),
            measurements,
            k_det,
            bound.as_ref(),
            &confidence,
        );
        Ok(WindowFit {
            attitude: best.attitude,
            cost: best.cost,
            candidates: table.slots,
            candidate_count: table.len,
            information,
            rotation_information: eval.information,
            bound,
            verdict,
            determined,
            measurements,
            shadow_epochs,
            starts,
            seed_failures,
            iterations,
            evaluations,
        })
    }
}

/// The upper-α quantile of χ² with ν degrees of freedom by the Wilson–Hilferty cube-root approximation
/// (relative error below 2 % for ν ≥ 3 at α ≥ 1e-3, 0.2 % from ν = 10), ν (1 − 2/(9ν) + z √(2/(9ν)))³ with z the upper-α normal
/// quantile, found by bisection on erfc.
pub fn chi2_upper_quantile(dof: f64, alpha: f64) -> f64 {
    if !(dof > 0.0 && alpha > 0.0 && alpha < 1.0) {
        return f64::NAN;
    }
    // Upper tail of the standard normal: Q(z) = erfc(z/√2)/2, decreasing in z.
    let (mut lo, mut hi) = (-40.0f64, 40.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if 0.5 * libm::erfc(mid / core::f64::consts::SQRT_2) > alpha {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let z = 0.5 * (lo + hi);
    let c = 2.0 / (9.0 * dof);
    let t = 1.0 - c + z * libm::sqrt(c);
    dof * t * t * t
}

/// Table of distinct window minima, sorted by J_w.
struct WindowTable<T> {
    slots: [Option<Candidate<T>>; MAX_CANDIDATES],
    len: usize,
}

impl<T: RealField + Copy> WindowTable<T> {
    fn new() -> Self {
        WindowTable {
            slots: [None; MAX_CANDIDATES],
            len: 0,
        }
    }

    fn insert(&mut self, attitude: Attitude<T>, cost: T, merge: T) {
        if !cost.is_finite() {
            return;
        }
        let mut merged = false;
        for c in self.slots.iter_mut().flatten() {
            if c.attitude.rotation_angle_to(&attitude) <= merge {
                c.hits += 1;
                if cost < c.cost {
                    c.attitude = attitude;
                    c.cost = cost;
                    c.weighted_cost = cost;
                }
                merged = true;
                break;
            }
        }
        if !merged {
            // A window's cost is already the weighted J_w; the verdict computes the likelihood ratios.
            let new = Candidate {
                attitude,
                cost,
                hits: 1,
                weighted_cost: cost,
                likelihood_ratio: T::one(),
            };
            if self.len < MAX_CANDIDATES {
                if let Some(slot) = self.slots.get_mut(self.len) {
                    *slot = Some(new);
                    self.len += 1;
                }
            } else if let Some(last) = self.slots.last_mut() {
                if last.is_some_and(|l| cost < l.cost) {
                    *last = Some(new);
                }
            }
        }
        self.slots.sort_unstable_by(|a, b| match (a, b) {
            (Some(a), Some(b)) => a.cost.partial_cmp(&b.cost).unwrap_or(core::cmp::Ordering::Equal),
            (Some(_), None) => core::cmp::Ordering::Less,
            (None, Some(_)) => core::cmp::Ordering::Greater,
            (None, None) => core::cmp::Ordering::Equal,
        });
    }
}

#[cfg(test)]
#[path = "window_tests.rs"]
pub(crate) mod tests;
