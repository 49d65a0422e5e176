//! Upset protection of the estimator (issue 11): seals over its configuration and state, the checks before and
//! after a solve, the result self-check, dual execution, and the hooks a fault-injection harness uses.
//!
//! See [`crate::integrity`] for the checksum and `docs/RELIABILITY.md` for the measured effect. In order, one
//! protected [`Estimator::estimate`] does:
//!
//! 1. verify the configuration seal and every channel's state seal ([`EstimatorError::ConfigurationCorrupted`],
//!    [`EstimatorError::StateCorrupted`]);
//! 2. let recovered channel faults expire (the only state change an estimate makes to the channels), and re-seal;
//! 3. run the estimate; with [`Protection::dual_execution`] run it a second time from the same state and RNG and
//!    compare the two results bit for bit ([`EstimatorError::DualMismatch`]);
//! 4. verify the seals again: an upset of the configuration or a channel while the solve ran is caught here;
//! 5. with [`Protection::self_check`], align the channels again from their (verified) state and compare the
//!    fluxes with those the solve used, then rebuild the epoch from the (verified) configuration, recompute the
//!    residual of the returned attitude, and compare it with the solver's ([`EstimatorError::SelfCheckFailed`]);
//! 6. store the solution for the next warm start and seal it.
//!
//! **Recovery.** A corrupted configuration cannot be repaired from itself: the application rebuilds the estimator
//! from its golden copy in flash (the firmware does this). Corrupted channel state is repaired in place by
//! [`Estimator::recover_state`], which re-initialises every channel's inverse solver and history (the channels
//! warm up again) and forgets the warm start.

use super::{Channel, Estimate, Estimator, EstimatorError, Previous, MAX_CHANNELS};
use crate::attitude::{AttitudeError, FluxModel, Observability};
use crate::frames::Attitude;
use crate::integrity::{Crc, Protection, Visit, Visitor};
use core::cell::{Cell, RefCell};
use nalgebra::{RealField, Vector3};
use rand_core::RngCore;

/// The checksums of what an estimator keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct Seals {
    /// Provider, configuration, channel count and every channel's configuration.
    pub(crate) config: u32,
    /// Each channel's state.
    pub(crate) channels: [u32; MAX_CHANNELS],
    /// The previous solution and the newest sample time.
    pub(crate) core: u32,
}

/// Where a fault-injection hook ([`Upset`]) is called during [`Estimator::estimate_with_upset`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Point {
    /// Before anything is checked: the words are the whole estimator (configuration and state).
    Rest,
    /// After the epoch context was built: the words are the context.
    Context,
    /// After alignment: the words are the aligned fluxes and their σ.
    Aligned,
    /// After the n-th model evaluation of a solve: the words are that evaluation's fluxes and Jacobian.
    Evaluation(usize),
    /// Between the first and the second run of a dual execution: the whole estimator.
    BetweenRuns,
}

/// A fault-injection hook: called at each [`Point`] with mutable access to the words there. Flight code uses
/// [`NoUpset`], which does nothing and compiles away.
pub trait Upset {
    /// Called at `point` with the words there.
    fn at<W: Visit + ?Sized>(&mut self, point: Point, words: &mut W);

    /// A watchdog for the harness: model evaluations per solve after which the solve is abandoned with
    /// [`AttitudeError::Model`] (`"watchdog"`). An upset of an iteration bound would otherwise stand for a hung
    /// processor. `None` (the default) means no limit beyond the configured bounds.
    fn evaluation_budget(&self) -> Option<usize> {
        None
    }
}

/// The `what` of the [`AttitudeError::Model`] that [`Upset::evaluation_budget`] raises.
pub const WATCHDOG: &str = "watchdog: evaluation budget exceeded";

/// The hook that does nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoUpset;

impl Upset for NoUpset {
    #[inline(always)]
    fn at<W: Visit + ?Sized>(&mut self, _point: Point, _words: &mut W) {}
}

/// A slice of scalars as words.
pub struct Reals<'a, T>(pub &'a mut [T]);

impl<T: RealField + Copy> Visit for Reals<'_, T> {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        for x in self.0.iter_mut() {
            v.real(x);
        }
    }
}

/// Jacobian rows as words.
pub struct Rows<'a, T>(pub &'a mut [[T; 3]]);

impl<T: RealField + Copy> Visit for Rows<'_, T> {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        for row in self.0.iter_mut() {
            for x in row.iter_mut() {
                v.real(x);
            }
        }
    }
}

impl<T: RealField + Copy> Visit for Previous<T> {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        let Previous {
            t_s,
            attitude,
            yaw_determined,
        } = self;
        v.f64(t_s);
        attitude.visit(v);
        yaw_determined.visit(v);
    }
}

/// The `what` of the [`AttitudeError::Model`] that an exhausted [`EstimatorConfig::max_evaluations`] raises
/// inside a solve (the estimate reports [`EstimatorError::EvaluationBudgetExceeded`]).
pub const EVALUATION_BUDGET: &str = "evaluation budget of the estimate exhausted";

/// The model evaluations an estimate may still take ([`EstimatorConfig::max_evaluations`]; 0 = no limit).
pub(crate) struct Budget {
    limit: usize,
    used: Cell<usize>,
}

impl Budget {
    pub(crate) fn new(limit: usize) -> Self {
        Budget {
            limit,
            used: Cell::new(0),
        }
    }

    /// Takes one evaluation; `false` when none is left.
    fn spend(&self) -> bool {
        let used = self.used.get();
        if self.limit != 0 && used >= self.limit {
            return false;
        }
        self.used.set(used.saturating_add(1));
        true
    }

    /// Whether the budget is used up.
    pub(crate) fn exhausted(&self) -> bool {
        self.limit != 0 && self.used.get() >= self.limit
    }
}

/// A flux model whose every evaluation is charged to the estimate's [`Budget`] and offered to an [`Upset`] hook.
pub(crate) struct Hooked<'m, 'u, 'b, M, U> {
    inner: &'m M,
    upset: RefCell<&'u mut U>,
    evaluations: Cell<usize>,
    budget: &'b Budget,
}

impl<'m, 'u, 'b, M, U> Hooked<'m, 'u, 'b, M, U> {
    pub(crate) fn new(inner: &'m M, upset: &'u mut U, budget: &'b Budget) -> Self {
        Hooked {
            inner,
            upset: RefCell::new(upset),
            evaluations: Cell::new(0),
            budget,
        }
    }
}

impl<T: RealField + Copy, M: FluxModel<T>, U: Upset> FluxModel<T> for Hooked<'_, '_, '_, M, U> {
    fn sensor_count(&self) -> usize {
        self.inner.sensor_count()
    }

    fn evaluate(&self, attitude: &Attitude<T>, flux: &mut [T], jacobian: &mut [[T; 3]]) -> Result<(), AttitudeError> {
        if !self.budget.spend() {
            return Err(AttitudeError::Model {
                what: EVALUATION_BUDGET,
            });
        }
        self.inner.evaluate(attitude, flux, jacobian)?;
        let n = self.evaluations.get();
        self.evaluations.set(n.saturating_add(1));
        if let Ok(mut upset) = self.upset.try_borrow_mut() {
            if upset.evaluation_budget().is_some_and(|b| n >= b) {
                return Err(AttitudeError::Model { what: WATCHDOG });
            }
            upset.at(Point::Evaluation(n), &mut (Reals(flux), Rows(jacobian)));
        }
        Ok(())
    }

    fn normal(&self, sensor: usize) -> Option<Vector3<T>> {
        self.inner.normal(sensor)
    }

    fn init_geometry(&self) -> Option<crate::attitude::InitGeometry<T>> {
        self.inner.init_geometry()
    }

    fn observability(&self) -> Observability {
        self.inner.observability()
    }
}

impl<T, R, const Q: usize, C> Visit for Estimator<T, R, Q, C>
where
    T: RealField + Copy,
    C: AsRef<[Option<Channel<T>>]> + AsMut<[Option<Channel<T>>]>,
{
    /// The configuration, then every channel's state, then the previous solution (the RNG is not visited: it is
    /// generic, and an upset there only changes which random restarts run).
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        self.visit_config(v);
        for m in 0..MAX_CHANNELS {
            self.visit_channel_state(m, v);
        }
        self.visit_core(v);
    }
}

impl<T, R, const Q: usize, C> Estimator<T, R, Q, C>
where
    T: RealField + Copy,
    C: AsRef<[Option<Channel<T>>]> + AsMut<[Option<Channel<T>>]>,
{
    /// Offers the configuration's words to `v`: the provider, the settings, the channel count and every channel's
    /// sensor spec, plate and inverse-solver model. The configuration seal is the CRC of exactly these.
    pub fn configuration_words<V: Visitor>(&mut self, v: &mut V) {
        self.visit_config(v);
    }

    /// Offers the state's words to `v`: every channel's inverse-solver buffers, history and health, then the
    /// previous solution and the newest sample time.
    pub fn state_words<V: Visitor>(&mut self, v: &mut V) {
        for m in 0..MAX_CHANNELS {
            self.visit_channel_state(m, v);
        }
        self.visit_core(v);
    }

    fn visit_config<V: Visitor>(&mut self, v: &mut V) {
        self.provider.visit(v);
        self.config.visit(v);
        // The count bounds every loop over the channels; it is checksummed but never flipped.
        v.tag(self.count as u64);
        for ch in self.channels.as_mut().iter_mut() {
            match ch {
                None => v.tag(0),
                Some(c) => {
                    v.tag(1);
                    c.visit_config(v);
                }
            }
        }
    }

    fn visit_channel_state<V: Visitor>(&mut self, m: usize, v: &mut V) {
        if let Some(Some(ch)) = self.channels.as_mut().get_mut(m) {
            ch.visit_state(v);
        }
    }

    fn visit_core<V: Visitor>(&mut self, v: &mut V) {
        self.previous.visit(v);
        v.f64(&mut self.newest_sample_t_s);
    }

    fn config_crc(&mut self) -> u32 {
        let mut c = Crc::new();
        self.visit_config(&mut c);
        c.finish()
    }

    fn channel_crc(&mut self, m: usize) -> u32 {
        let mut c = Crc::new();
        self.visit_channel_state(m, &mut c);
        c.finish()
    }

    pub(crate) fn core_crc(&mut self) -> u32 {
        let mut c = Crc::new();
        self.visit_core(&mut c);
        c.finish()
    }

    /// The protection in force: the configured one, or none without the `upset-protection` feature.
    pub(crate) fn protection(&self) -> Protection {
        if cfg!(feature = "upset-protection") {
            self.config.protection
        } else {
            Protection::NONE
        }
    }

    /// Seals everything: after construction and after a legitimate configuration change.
    pub(crate) fn seal_all(&mut self) {
        self.seals.config = self.config_crc();
        for m in 0..MAX_CHANNELS {
            let crc = self.channel_crc(m);
            if let Some(slot) = self.seals.channels.get_mut(m) {
                *slot = crc;
            }
        }
        self.seals.core = self.core_crc();
    }

    /// Re-seals channel `m`'s state after a change.
    pub(crate) fn seal_channel(&mut self, m: usize) {
        let crc = self.channel_crc(m);
        if let Some(slot) = self.seals.channels.get_mut(m) {
            *slot = crc;
        }
    }

    /// Re-seals the estimator's own state (previous solution, newest sample time) after a change.
    pub(crate) fn seal_core(&mut self) {
        self.seals.core = self.core_crc();
    }

    /// Checks the configuration seal.
    pub(crate) fn verify_config(&mut self) -> Result<(), EstimatorError> {
        let computed = self.config_crc();
        if computed != self.seals.config {
            return Err(EstimatorError::ConfigurationCorrupted {
                stored: self.seals.config,
                computed,
            });
        }
        Ok(())
    }

    /// Checks channel `m`'s state seal.
    pub(crate) fn verify_channel(&mut self, m: usize) -> Result<(), EstimatorError> {
        let computed = self.channel_crc(m);
        let stored = self.seals.channels.get(m).copied().unwrap_or(0);
        if computed != stored {
            return Err(EstimatorError::StateCorrupted {
                channel: Some(m),
                stored,
                computed,
            });
        }
        Ok(())
    }

    /// Checks every seal: configuration, each channel's state, the previous solution.
    ///
    /// Errors: [`EstimatorError::ConfigurationCorrupted`] (rebuild the estimator from the golden configuration) or
    /// [`EstimatorError::StateCorrupted`] (call [`Estimator::recover_state`]).
    pub fn verify(&mut self) -> Result<(), EstimatorError> {
        self.verify_config()?;
        for m in 0..MAX_CHANNELS {
            self.verify_channel(m)?;
        }
        self.verify_core()
    }

    /// Checks the seal of the estimator's own state (previous solution, newest sample time). Needed before
    /// anything that re-seals it after a change ([`Estimator::push`]): re-sealing without checking would make a
    /// corrupted warm start look valid to the next estimate.
    pub(crate) fn verify_core(&mut self) -> Result<(), EstimatorError> {
        let computed = self.core_crc();
        if computed != self.seals.core {
            return Err(EstimatorError::StateCorrupted {
                channel: None,
                stored: self.seals.core,
                computed,
            });
        }
        Ok(())
    }

    /// Repairs corrupted state: every channel's inverse solver, history and health start afresh (they warm up
    /// again), the warm start is forgotten, and everything is re-sealed. The configuration is kept: verify it
    /// first, since a corrupted configuration needs a rebuild instead.
    pub fn recover_state(&mut self) {
        for ch in self.channels.as_mut().iter_mut().flatten() {
            ch.reset();
        }
        self.previous = None;
        self.newest_sample_t_s = f64::NEG_INFINITY;
        self.seal_all();
    }
}

impl<T, R, const Q: usize, C> Estimator<T, R, Q, C>
where
    T: RealField + Copy,
    R: RngCore + Clone,
    C: AsRef<[Option<Channel<T>>]> + AsMut<[Option<Channel<T>>]>,
{
    /// [`Estimator::estimate`] with a fault-injection hook called at each [`Point`]. For test harnesses; flight
    /// code calls [`Estimator::estimate`], which passes [`NoUpset`].
    pub fn estimate_with_upset<U: Upset>(&mut self, t_s: f64, upset: &mut U) -> Result<Estimate<T>, EstimatorError> {
        let mut out = Err(EstimatorError::NoEstimates);
        self.estimate_with_upset_into(t_s, upset, &mut out);
        out
    }

    /// [`Estimator::estimate_with_upset`] writing the result into `out` (see [`Estimator::estimate_into`]).
    pub fn estimate_with_upset_into<U: Upset>(
        &mut self,
        t_s: f64,
        upset: &mut U,
        out: &mut Result<Estimate<T>, EstimatorError>,
    ) {
        upset.at(Point::Rest, self);
        let protection = self.protection();
        // One result, written where the caller keeps it: the estimate is not copied out of the run's result and
        // back (a microcontroller's stack).
        let mut previous = None;
        match self.before_runs(t_s, protection) {
            Ok(()) if protection.dual_execution => self.dual_run(t_s, upset, &mut previous, out),
            Ok(()) => self.estimate_once(t_s, upset, &mut previous, out),
            Err(e) => *out = Err(e),
        }
        if let Ok(estimate) = out {
            if let Err(e) = self.after_runs(estimate, previous, protection) {
                *out = Err(e);
            }
        }
    }

    /// The checks and the one change to the channels before the run(s) of [`Estimator::estimate_with_upset`].
    fn before_runs(&mut self, t_s: f64, protection: Protection) -> Result<(), EstimatorError> {
        if protection.checksums {
            self.verify()?;
        }
        // The one change an estimate makes to the channels; done (and sealed) before the runs so that the runs
        // leave the sealed channel state untouched and step 4 can verify it.
        let health = self.config.health;
        for m in 0..self.count {
            let expired = match self.channels.as_mut().get_mut(m) {
                Some(Some(ch)) => ch.expire_fault(t_s, &health),
                _ => false,
            };
            if expired && protection.checksums {
                self.seal_channel(m);
            }
        }
        Ok(())
    }

    /// The checks after the run(s) of [`Estimator::estimate_with_upset`] and the warm start they leave.
    fn after_runs(
        &mut self,
        estimate: &Estimate<T>,
        previous: Option<Previous<T>>,
        protection: Protection,
    ) -> Result<(), EstimatorError> {
        // After the run(s): an upset of the configuration during the solve shows here; with dual execution the
        // state is checked too (without it, an upset of the state during the run is caught by the next check).
        if protection.checksums {
            if protection.dual_execution {
                self.verify()?;
            } else {
                self.verify_config()?;
            }
        }
        if protection.self_check {
            self.self_check(estimate)?;
        }
        self.previous = previous;
        if protection.checksums {
            self.seal_core();
        }
        Ok(())
    }

    /// Both runs of a dual execution, from the same state and RNG state, compared through the CRC of their
    /// outputs; the first run's warm start is written to `previous`. Not inlined, so that the second result's
    /// frame exists only when dual execution is on.
    #[inline(never)]
    fn dual_run<U: Upset>(
        &mut self,
        t_s: f64,
        upset: &mut U,
        previous: &mut Option<Previous<T>>,
        out: &mut Result<Estimate<T>, EstimatorError>,
    ) {
        let rng = self.rng.clone();
        self.estimate_once(t_s, upset, previous, out);
        upset.at(Point::BetweenRuns, self);
        self.rng = rng;
        let mut second = Err(EstimatorError::NoEstimates);
        self.estimate_once(t_s, upset, &mut None, &mut second);
        let mismatch = match (&*out, &second) {
            (Ok(a), Ok(b)) => {
                let (fa, fb) = (fingerprint(a), fingerprint(b));
                (fa != fb).then_some((fa, fb))
            }
            // Both failed: the first run's error stands.
            (Err(_), Err(_)) => None,
            (Ok(a), Err(_)) | (Err(_), Ok(a)) => Some((fingerprint(a), 0)),
        };
        if let Some((first, second)) = mismatch {
            *out = Err(EstimatorError::DualMismatch { first, second });
        }
    }

    /// Recomputes the estimate's residual from the verified configuration, a freshly built epoch and the aligned
    /// fluxes, and compares it with the solver's. The two are the same arithmetic on the same inputs, so any
    /// difference beyond rounding (64 ε relative, plus 64 ε W²/m⁴) means an upset hit the solve.
    #[inline(never)]
    fn self_check(&mut self, e: &Estimate<T>) -> Result<(), EstimatorError> {
        // The aligned fluxes and σ again, from the (verified) channel state, for every channel (σ steers the
        // outlier test, so an excluded channel's values count too): an upset of the aligned buffers shows here.
        let health = self.config.health;
        let newest = self.reference_t_s().unwrap_or(f64::NEG_INFINITY);
        for (m, slot) in self.channels.as_mut().iter_mut().enumerate().take(self.count) {
            let Some(ch) = slot.as_mut() else { continue };
            let reported = (
                e.measured_w_m2.get(m).copied().unwrap_or(T::zero()),
                e.sigma_w_m2.get(m).copied().unwrap_or(T::zero()),
            );
            let again = match ch.align(e.t_s, newest, &health) {
                super::channel::Aligned::Flux(q, s) => (q.max(T::zero()), s),
                super::channel::Aligned::Excluded(_) => (T::zero(), T::zero()),
            };
            if again != reported {
                return Err(EstimatorError::SelfCheckFailed {
                    reported: super::to_f64(reported.0),
                    recomputed: super::to_f64(again.0),
                });
            }
        }
        let (ctx, _) = self.epoch(e.t_s)?;
        let mut selected = None;
        self.plates(e.used, &mut selected);
        let Some((plates, n)) = selected else {
            return Err(EstimatorError::NonFiniteOutput);
        };
        let measured = self.packed(e.used, |m| e.measured_w_m2.get(m).copied().unwrap_or(T::zero()));
        let (Some(plates), Some(measured)) = (plates.get(..n), measured.get(..n)) else {
            return Err(EstimatorError::TooManyChannels { max: MAX_CHANNELS });
        };
        let recomputed = super::residual_cost(&ctx, plates, measured, &e.attitude)?;
        let eps = T::default_epsilon() * nalgebra::convert::<f64, T>(64.0);
        let tolerance = eps * (e.cost.abs() + T::one());
        let unit = (e.quaternion.into_inner().norm() - T::one()).abs() <= eps;
        if !((recomputed - e.cost).abs() <= tolerance && unit) {
            return Err(EstimatorError::SelfCheckFailed {
                reported: super::to_f64(e.cost),
                recomputed: super::to_f64(recomputed),
            });
        }
        Ok(())
    }
}

/// The CRC of an estimate's outputs, for the bit-for-bit comparison of dual execution.
fn fingerprint<T: RealField + Copy>(e: &Estimate<T>) -> u32 {
    let mut c = Crc::new();
    let mut a = e.attitude;
    a.visit(&mut c);
    let mut cost = e.cost;
    c.real(&mut cost);
    for mut r in e.residuals_w_m2.iter().chain(&e.measured_w_m2).copied() {
        c.real(&mut r);
    }
    let mut used = e.used.0;
    c.u16(&mut used);
    c.tag(e.candidate_count as u64);
    for cand in e.candidates.iter().flatten() {
        let mut a = cand.attitude;
        a.visit(&mut c);
        let mut j = cand.cost;
        c.real(&mut j);
    }
    let mut flags = [
        e.ambiguous,
        e.in_shadow,
        e.determined[0],
        e.determined[1],
        e.determined[2],
    ];
    flags.visit(&mut c);
    c.finish()
}
