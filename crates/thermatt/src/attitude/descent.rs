//! The conjugate-direction descent with a vector step (§2.1–2.2, (3.61)–(3.80)).
//!
//! From ξ⁽ᵏ⁾ the method takes ξ⁽ᵏ⁺¹⁾ = ξ⁽ᵏ⁾ − α_k ∘ p⁽ᵏ⁾ (3.61), with
//! * p⁽⁰⁾ = ∇J⁽⁰⁾, p⁽ᵏ⁾ = ∇J⁽ᵏ⁾ + β_k p⁽ᵏ⁻¹⁾, Fletcher–Reeves β_k = |∇J_k|²/|∇J_{k−1}|², reset to 0 every
//!   `reset_every` steps (3.62–3.64);
//! * the vector step α from the 3×3 Gram system D α = b, solved by Cholesky (the "square-root method"), with
//!   D_ij = Σ_m (∂q_m/∂ξ_i p_i)(∂q_m/∂ξ_j p_j) and b_i = Σ_m (q_m − q_m^exp) ∂q_m/∂ξ_i p_i (3.65–3.78; the
//!   printed (3.74) misplaces a square);
//! * stopping when |∇J| ≤ ε_e (3.79) or when every angle moves by at most ε_r in one step (3.80);
//! * range reduction of the angles after every step through the pitch equivalence (Fig. 2.1).
//!
//! When every p_i ≠ 0, α ∘ p = (GᵀG)⁻¹Gᵀ r with G the Jacobian: the vector step *is* the Gauss–Newton step.
//!
//! **Safeguards (beyond the dissertation, listed in `docs/DEVIATIONS.md`).** A step is accepted only if it
//! lowers J. When D is singular or indefinite (Cholesky fails), or the vector step does not lower J, the descent
//! falls back to a Levenberg–Marquardt step (GᵀG + μ·diag(GᵀG) + μ·τ·I) δ = Gᵀ r with μ growing tenfold from 1e-3
//! up to [`MAX_DAMPING_TRIES`] times, and then to a gradient step with backtracking (at most
//! [`MAX_BACKTRACKS`] halvings), and last to coordinate probes of ±0.1 … ±1e-6 rad along each free angle, which
//! step off a kink of the piecewise model where the one-sided gradient misleads. If none lowers J the descent stops
//! with [`StopReason::Singular`]. After a fall-back
//! the conjugate direction restarts from the gradient. Every loop is bounded.

use super::problem::{Evaluation, FluxModel, Problem};
use super::AttitudeError;
use crate::frames::Attitude;
use nalgebra::{convert, Matrix3, RealField, Vector3};

/// The Levenberg–Marquardt damping μ tried first in a descent.
pub const FIRST_DAMPING: f64 = 1e-3;
/// The smallest μ a descent starts its damping ladder from.
pub const MIN_DAMPING: f64 = 1e-6;
/// The most Levenberg–Marquardt damping increases tried in one iteration.
pub const MAX_DAMPING_TRIES: usize = 8;
/// The most step halvings of the gradient fall-back in one iteration.
pub const MAX_BACKTRACKS: usize = 40;
/// The first coordinate-probe step (rad), 0.1 rad ≈ 5.7°.
pub const PROBE_FIRST_RAD: f64 = 0.1;
/// Probe scales tried, each a tenth of the previous: 0.1 rad down to 1e-6 rad.
pub const PROBE_SCALES: usize = 6;

/// Why a descent stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// |∇J| ≤ ε_e (3.79).
    GradientSmall,
    /// J was still above [`DescentConfig::abandon_above`] after [`DescentConfig::abandon_after`] iterations: this
    /// descent heads for a minimum far worse than one already found (restart pruning).
    Abandoned,
    /// Every angle moved by at most ε_r in the last step (3.80), or no representable step lowers J any more
    /// (a minimum to rounding).
    AnglesStuck,
    /// The iteration bound was reached.
    MaxIterations,
    /// D was singular or indefinite and no fall-back step (damped, gradient, probe) lowered J: the model is flat
    /// here or the sensors cannot see this rotation.
    Singular,
}

impl StopReason {
    /// A short kebab-case name for reports: `gradient-small`, `angles-stuck`, `max-iterations`, `singular`,
    /// `abandoned`.
    pub fn name(self) -> &'static str {
        match self {
            StopReason::GradientSmall => "gradient-small",
            StopReason::AnglesStuck => "angles-stuck",
            StopReason::MaxIterations => "max-iterations",
            StopReason::Singular => "singular",
            StopReason::Abandoned => "abandoned",
        }
    }
}

/// How a step was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepKind {
    /// The dissertation's vector step.
    Vector,
    /// A Levenberg–Marquardt damped step (fall-back).
    Damped,
    /// A backtracking gradient step (fall-back).
    Gradient,
    /// A coordinate probe off a kink (last fall-back).
    Probe,
}

/// Settings of one descent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DescentConfig<T> {
    /// ε_e of (3.79): stop when |∇J| ≤ ε_e (W²/m⁴ per rad).
    pub gradient_tolerance: T,
    /// ε_r of (3.80): stop when every angle changes by at most ε_r (rad) in one step.
    pub step_tolerance_rad: T,
    /// The iteration bound.
    pub max_iterations: usize,
    /// Reset the Fletcher–Reeves β to 0 every this many steps (the dissertation uses 6). 0 means never.
    pub reset_every: usize,
    /// Which of (ϑ, ψ, γ) are free; a held angle keeps its starting value.
    pub free: [bool; 3],
    /// Take every finite vector step, as the dissertation does, instead of only those that lower J.
    pub faithful_steps: bool,
    /// Abandon the descent when, after [`DescentConfig::abandon_after`] iterations, J is still above this (W²/m⁴).
    /// `None` (the default for a single descent) never abandons; the restart solver sets it from the best J so
    /// far, so that descents heading for a far worse minimum stop early.
    pub abandon_above: Option<T>,
    /// Iterations before [`DescentConfig::abandon_above`] is checked.
    pub abandon_after: usize,
}

impl<T: RealField + Copy> Default for DescentConfig<T> {
    /// ε_e = 1e-8 W²/m⁴/rad, ε_r = √ε_machine · 0.1 rad (1.5e-9 in f64, 3.5e-5 ≈ 0.002° in f32), 100
    /// iterations, reset every 6 steps, all angles free.
    fn default() -> Self {
        DescentConfig {
            gradient_tolerance: convert(1e-8),
            step_tolerance_rad: T::default_epsilon().sqrt() * convert(0.1),
            max_iterations: 100,
            reset_every: 6,
            free: [true; 3],
            faithful_steps: false,
            abandon_above: None,
            abandon_after: 10,
        }
    }
}

/// The outcome of one descent.
#[derive(Debug, Clone, Copy)]
pub struct Descent<T> {
    /// The final attitude, in the definition ranges.
    pub attitude: Attitude<T>,
    /// J at the final attitude (W²/m⁴).
    pub cost: T,
    /// |∇J| at the final attitude.
    pub gradient_norm: T,
    /// Iterations taken (accepted steps).
    pub iterations: usize,
    /// Model evaluations (flux + Jacobian) used.
    pub evaluations: usize,
    /// Why it stopped.
    pub stop: StopReason,
    /// Steps that needed a fall-back (damped or gradient).
    pub fallback_steps: usize,
}

fn masked<T: RealField + Copy>(v: Vector3<T>, free: [bool; 3]) -> Vector3<T> {
    let [fp, fy, fr] = free;
    let keep = |on: bool, x: T| if on { x } else { T::zero() };
    Vector3::new(keep(fp, v.x), keep(fy, v.y), keep(fr, v.z))
}

/// The Gram matrix GᵀG and Gᵀr of an evaluation.
fn normal_equations<T: RealField + Copy>(e: &Evaluation<T>) -> (Matrix3<T>, Vector3<T>) {
    let mut gtg = Matrix3::zeros();
    let mut gtr = Vector3::zeros();
    for (&[g0, g1, g2], &r) in e.jacobian.iter().zip(e.residual.iter()).take(e.count) {
        let g = Vector3::new(g0, g1, g2);
        gtg += g * g.transpose();
        gtr += g * r;
    }
    (gtg, gtr)
}

/// Replaces the rows and columns of held angles by the identity so that their step component is 0:
/// D ← F D F + (I − F), b ← F b, with F = diag(free).
fn hold<T: RealField + Copy>(d: Matrix3<T>, b: Vector3<T>, free: [bool; 3]) -> (Matrix3<T>, Vector3<T>) {
    let f = Matrix3::from_diagonal(&masked(Vector3::repeat(T::one()), free));
    let held = Matrix3::identity() - f;
    (f * d * f + held, f * b)
}

/// The dissertation's vector step: solves D α = b (3.65–3.78) by Cholesky and returns the angle increment
/// −α ∘ p, or `None` when D is not positive definite.
// Not inlined (nor the fall-backs): the Gram systems' temporaries are off the stack during evaluations.
#[inline(never)]
pub fn vector_step<T: RealField + Copy>(
    e: &Evaluation<T>,
    direction: &Vector3<T>,
    free: [bool; 3],
) -> Option<Vector3<T>> {
    let (gtg, gtr) = normal_equations(e);
    // D_ij = Σ_m (G_mi p_i)(G_mj p_j) = p_i (GᵀG)_ij p_j, i.e. D = P GᵀG P with P = diag(p);
    // b_i = Σ_m r_m G_mi p_i = p_i (Gᵀr)_i.
    let pm = Matrix3::from_diagonal(direction);
    let (d, b) = hold(pm * gtg * pm, direction.component_mul(&gtr), free);
    let alpha = d.cholesky()?.solve(&b);
    let step = -alpha.component_mul(direction);
    step.iter().all(|s| s.is_finite()).then_some(masked(step, free))
}

/// The Gauss–Newton increment −(GᵀG)⁻¹Gᵀr, for comparison with [`vector_step`] (used in tests and docs).
pub fn gauss_newton_step<T: RealField + Copy>(e: &Evaluation<T>, free: [bool; 3]) -> Option<Vector3<T>> {
    let (gtg, gtr) = normal_equations(e);
    let (d, b) = hold(gtg, gtr, free);
    let delta = d.cholesky()?.solve(&b);
    Some(masked(-delta, free))
}

#[inline(never)]
fn damped_step<T: RealField + Copy>(e: &Evaluation<T>, mu: T, free: [bool; 3]) -> Option<Vector3<T>> {
    let (gtg, gtr) = normal_equations(e);
    // τ keeps the damped matrix positive definite even where a diagonal element of GᵀG is 0.
    let tau = gtg.trace() / convert(3.0) + T::default_epsilon();
    // D = GᵀG + μ·diag(diag(GᵀG) + τ)
    let d = gtg + Matrix3::from_diagonal(&(gtg.diagonal().add_scalar(tau) * mu));
    let (d, b) = hold(d, gtr, free);
    let delta = d.cholesky()?.solve(&b);
    let step = masked(-delta, free);
    step.iter().all(|s| s.is_finite()).then_some(step)
}

/// An accepted step: the increment, the new point and how the step was found (its evaluation is in the trial
/// buffer of [`descend`]).
struct Accepted<T> {
    step: Vector3<T>,
    attitude: Attitude<T>,
    kind: StepKind,
}

/// Takes a step and reduces the angles into range (Fig. 2.1).
///
/// With yaw held, the pitch equivalence may add π to yaw; the held value is then restored. This keeps "yaw held at
/// 0" literal, and it leaves J unchanged where the solver holds yaw: in shadow only the body-frame nadir,
/// R_x(γ) R_z(ϑ) (0, −1, 0), is seen, and it does not depend on ψ.
fn moved<T: RealField + Copy>(
    a: &Attitude<T>,
    step: &Vector3<T>,
    free: [bool; 3],
) -> Result<Attitude<T>, AttitudeError> {
    let mut x = Attitude::new(a.pitch + step.x, a.yaw + step.y, a.roll + step.z)
        .map(|x| x.reduced())
        .map_err(|_| AttitudeError::NonFiniteStep)?;
    if !free[1] {
        x.yaw = a.yaw;
    }
    Ok(x)
}

/// Runs one descent from `start`.
///
/// The start is reduced into the definition ranges first. Model errors propagate; a non-finite model value at a
/// trial point is treated as "no decrease" so that the descent backs off instead of failing.
pub fn descend<T: RealField + Copy, M: FluxModel<T>>(
    problem: &Problem<'_, T, M>,
    start: &Attitude<T>,
    config: &DescentConfig<T>,
) -> Result<Descent<T>, AttitudeError> {
    let free = config.free;
    let mut x = start.reduced();
    // Two evaluation records only: the current point's and the trial's, swapped on acceptance (a
    // microcontroller's stack holds no further copies).
    let mut current = Evaluation::empty();
    problem.evaluate_into(&x, &mut current)?;
    let mut scratch = Evaluation::empty();
    let (mut ev, mut te) = (&mut current, &mut scratch);
    let mut evaluations = 1usize;
    let mut g = masked(ev.gradient, free);
    let mut p = g;
    let mut g_norm2_prev = g.norm_squared();
    let mut fallback_steps = 0usize;
    let mut since_reset = 0usize;

    let mut mu_start: T = convert(FIRST_DAMPING);
    let mut iterations = 0usize;
    let stop = loop {
        if g.norm() <= config.gradient_tolerance {
            break StopReason::GradientSmall;
        }
        if iterations >= config.max_iterations {
            break StopReason::MaxIterations;
        }
        if let Some(limit) = config.abandon_above {
            if iterations >= config.abandon_after && ev.cost > limit {
                break StopReason::Abandoned;
            }
        }

        // One trial: step, reduce, evaluate; accepted when J drops (or, for a faithful vector step, whenever the
        // model is finite there).
        let mut trial =
            |step: Vector3<T>, kind: StepKind, accept_any: bool| -> Result<Option<Accepted<T>>, AttitudeError> {
                let attitude = moved(&x, &step, free)?;
                evaluations += 1;
                Ok(match problem.evaluate_into(&attitude, te) {
                    Ok(()) if accept_any || te.cost < ev.cost => Some(Accepted { step, attitude, kind }),
                    _ => None,
                })
            };

        // 1. The vector step.
        let vector = vector_step(ev, &p, free);
        let mut accepted = match vector {
            Some(step) => trial(step, StepKind::Vector, config.faithful_steps)?,
            None => None,
        };
        // 2. Levenberg–Marquardt damping, starting from the damping that last succeeded (÷10), so that a run of
        // damped steps does not climb the same ladder every iteration.
        let mut mu: T = mu_start;
        for _ in 0..MAX_DAMPING_TRIES {
            if accepted.is_some() {
                break;
            }
            if let Some(step) = damped_step(ev, mu, free) {
                accepted = trial(step, StepKind::Damped, false)?;
                if accepted.is_some() {
                    mu_start = (mu * convert(0.1)).max(convert(MIN_DAMPING));
                }
            }
            mu *= convert(10.0);
        }
        // 3. Gradient step with backtracking; the first trial moves the linearised J to 0.
        let gn2 = g.norm_squared();
        if accepted.is_none() && gn2 > T::zero() {
            let mut t = ev.cost / gn2;
            for _ in 0..MAX_BACKTRACKS {
                accepted = trial(-g * t, StepKind::Gradient, false)?;
                if accepted.is_some() {
                    break;
                }
                t *= convert(0.5);
            }
        }
        // 4. Coordinate probes. At a kink of the piecewise model (a plate turning away from the Sun, a clamped
        // φ₂) the one-sided gradient can point uphill on the other side; a probe along each free axis finds the
        // way off the crease.
        let mut h: T = convert(PROBE_FIRST_RAD);
        'probe: for _ in 0..PROBE_SCALES {
            if accepted.is_some() {
                break;
            }
            for (axis, &is_free) in free.iter().enumerate() {
                if !is_free {
                    continue;
                }
                for sign in [T::one(), -T::one()] {
                    let mut step = Vector3::zeros();
                    if let Some(c) = step.get_mut(axis) {
                        *c = h * sign;
                    }
                    accepted = trial(step, StepKind::Probe, false)?;
                    if accepted.is_some() {
                        break 'probe;
                    }
                }
            }
            h *= convert(0.1);
        }
        let Some(Accepted {
            step,
            attitude: trial,
            kind,
        }) = accepted
        else {
            // No representable step lowers J. With a factorable D this is a stationary point to rounding
            // (3.80 in effect); without one the Gram system itself is singular.
            break if vector.is_some() {
                StopReason::AnglesStuck
            } else {
                StopReason::Singular
            };
        };

        iterations += 1;
        x = trial;
        core::mem::swap(&mut ev, &mut te);
        let g_new = masked(ev.gradient, free);
        let g_norm2 = g_new.norm_squared();
        since_reset += 1;
        if kind != StepKind::Vector {
            fallback_steps += 1;
        }
        // Fletcher–Reeves β, reset every `reset_every` steps and after any fall-back (3.62–3.64).
        let reset = kind != StepKind::Vector
            || (config.reset_every > 0 && since_reset >= config.reset_every)
            || !(g_norm2_prev > T::zero());
        if reset {
            since_reset = 0;
            p = g_new;
        } else {
            let beta = g_norm2 / g_norm2_prev;
            p = g_new + p * beta;
        }
        g = g_new;
        g_norm2_prev = g_norm2;

        // (3.80): every angle moved by at most ε_r.
        if step.iter().all(|s| s.abs() <= config.step_tolerance_rad) {
            break StopReason::AnglesStuck;
        }
    };

    Ok(Descent {
        attitude: x,
        cost: ev.cost,
        gradient_norm: g.norm(),
        iterations,
        evaluations,
        stop,
        fallback_steps,
    })
}
