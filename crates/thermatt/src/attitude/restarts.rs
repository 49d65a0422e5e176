//! Random restarts (§2.3): descents from uniform random starts, a table of distinct minima, and ambiguity.
//!
//! Starts are drawn uniformly in the definition ranges, ϑ ∈ [−90°, 90°], ψ, γ ∈ [−180°, 180°), from an injected
//! RNG, so that a seeded generator makes the result bit-reproducible. Minima closer than
//! [`RestartConfig::merge_angle_rad`] (a rotation angle, so equivalent triples merge) are one candidate.
//!
//! **Ambiguity.** The result is flagged `ambiguous` when a distinct candidate fits nearly as well as the best:
//! J_alt ≤ `ambiguity_ratio` · J_best + `ambiguity_floor_w2_m4`. With the defaults (ratio 2, floor 1 W²/m⁴ per
//! sensor) an alternative whose RMS residual is within √2 of the best, or within 1 W/m² RMS when the best fits
//! exactly, is reported. With a noise model (a weighted fit, below) the flag is instead "a rival is plausible",
//! Λ ≥ [`ConfidenceConfig::min_likelihood_ratio`].
//!
//! **Weighted and robust fit (issue 12).** With [`RestartConfig::noise`] set (or a problem built by
//! [`Problem::with_noise`]) every descent minimises the whitened J_w = Σ_m z_m², z_m = (q_Σm − q_m^exp)/σ_m. With a
//! robust [`RestartConfig::loss`] each distinct candidate is then refined by iteratively reweighted least squares:
//! weights w_m = [`Loss::weight`]`(z_m)`, a descent from the candidate on Σ w_m z_m², repeated until the weights
//! change by less than [`IRLS_WEIGHT_TOLERANCE`] or [`MAX_IRLS_PASSES`] passes; the candidate's J_w is then
//! Σ ρ(z_m). The default (no noise model, least squares) is the unweighted functional (3.5), bit for bit.
//!
//! **Bound and verdict.** [`qualify`] (called by [`solve`]; [`solve_faithful`] leaves it to the caller so that the
//! flash-constrained faithful build does not link the eigen-solver) puts the Cramér–Rao bound at the best attitude
//! on [`Solution::bound`] and the [`Verdict`] from the candidates' likelihood ratios on [`Solution::verdict`]. The
//! noise level behind both is the configured one for a weighted fit. For an **unweighted** fit it is estimated
//! from the residual, σ̂² = J_best/(M − n) (n determined angles), floored at ε·Σq²/M; J_w,k = J_k/σ̂² then. Such a
//! fit is consistent with its own noise by construction (J_w/dof = 1), so [`super::Doubt::PoorFit`] cannot catch a model
//! error there, and with M − n = 3 degrees of freedom σ̂ is uncertain by a factor of about 2: the calibrated verdict
//! is the weighted one.

use super::confidence::{assess, ConfidenceConfig, Doubt, Verdict};
use super::descent::{descend, Descent, DescentConfig, StopReason};
use super::information::{Bound, Information};
use super::init::{initial_attitude, InitConfig};
use super::noise::{Loss, NoiseModel};
use super::problem::{FluxModel, Observability, Problem, MAX_SENSORS};
use super::AttitudeError;
use crate::frames::Attitude;
use nalgebra::{convert, RealField, UnitQuaternion};
use rand_core::RngCore;

/// Capacity of the table of distinct minima.
pub const MAX_CANDIDATES: usize = 8;

/// The most IRLS passes (descents) per candidate of a robust fit.
pub const MAX_IRLS_PASSES: usize = 6;

/// IRLS stops when no weight changes by more than this between passes (weights are in (0, 1]).
pub const IRLS_WEIGHT_TOLERANCE: f64 = 1e-3;

/// Settings of the restart solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestartConfig<T> {
    /// Number of random starts (the dissertation uses 1000).
    pub restarts: usize,
    /// Minima closer than this rotation angle (rad) are merged.
    pub merge_angle_rad: T,
    /// Ambiguity threshold ratio κ: a candidate with J ≤ κ·J_best + floor makes the result ambiguous.
    pub ambiguity_ratio: T,
    /// Ambiguity floor per sensor (W²/m⁴), multiplied by the sensor count.
    pub ambiguity_floor_w2_m4: T,
    /// Restart pruning: a descent still above `prune_ratio · (J_best + floor)` after
    /// `descent.abandon_after` iterations is abandoned (it cannot become the solution or an ambiguity
    /// candidate unless it drops by that factor). `None` runs every descent to convergence.
    pub prune_ratio: Option<T>,
    /// The descent settings.
    pub descent: DescentConfig<T>,
    /// How starting points are chosen; [`Policy::Faithful`] by default.
    pub policy: Policy,
    /// The initializer's settings (used by [`Policy::Smart`]).
    pub init: InitConfig<T>,
    /// The flux-noise model of a weighted fit; `None` (the default) keeps the unweighted functional (3.5). It
    /// weights an unweighted problem; a problem built by [`Problem::with_noise`] keeps its own σ_m.
    pub noise: Option<NoiseModel<T>>,
    /// The loss of the weighted fit ([`Loss::LeastSquares`] by default). A robust loss needs a weighted problem.
    pub loss: Loss<T>,
    /// The thresholds of the verdict ([`qualify`]).
    pub confidence: ConfidenceConfig<T>,
    /// A weighted fit tops its random restarts up to at least this many (either policy), so that the table of
    /// candidates holds the rival minima the verdict weighs: with 20 random descents 0.4 % of sunlit snapshots at
    /// 1 and 5 % noise were confident and wrong because the rival was never found, with 100 none were
    /// (docs/ACCURACY.md). An unweighted fit ignores it.
    pub confidence_restarts: usize,
}

impl<T: RealField + Copy> Default for RestartConfig<T> {
    /// 1000 restarts, merge within 1°, κ = 2, floor 1 W²/m⁴ per sensor, pruning at 100 × (J_best + floor) after
    /// 10 iterations, default descent, the `Faithful` policy; unweighted least squares, default verdict thresholds,
    /// at least 100 random descents for a weighted verdict.
    fn default() -> Self {
        RestartConfig {
            restarts: 1000,
            merge_angle_rad: T::pi() / convert(180.0),
            ambiguity_ratio: convert(2.0),
            ambiguity_floor_w2_m4: T::one(),
            prune_ratio: Some(convert(100.0)),
            descent: DescentConfig::default(),
            policy: Policy::Faithful,
            init: InitConfig::default(),
            noise: None,
            loss: Loss::LeastSquares,
            confidence: ConfidenceConfig::default(),
            confidence_restarts: 100,
        }
    }
}

/// One distinct local minimum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate<T> {
    /// The attitude at the minimum.
    pub attitude: Attitude<T>,
    /// J there (W²/m⁴, unweighted).
    pub cost: T,
    /// How many descents ended in this minimum.
    pub hits: usize,
    /// J_w there: Σ ρ(z_m) of the weighted fit, or J/σ̂² for an unweighted one (see the module docs).
    pub weighted_cost: T,
    /// Λ = exp(−(J_w − J_w,best)/2) against the best candidate (1 for the best).
    pub likelihood_ratio: T,
}

/// The result of a determination.
#[derive(Debug, Clone, Copy)]
pub struct Solution<T> {
    /// The best attitude (lowest J), in the definition ranges.
    pub attitude: Attitude<T>,
    /// J at the best attitude (W²/m⁴).
    pub cost: T,
    /// The best attitude's quaternion (see [`crate::frames`] for the convention).
    pub quaternion: UnitQuaternion<T>,
    /// The descent that found the best attitude; its `cost` is the descent's objective (J, J_w for a weighted
    /// fit, Σ ρ(z) after IRLS).
    pub best_descent: Descent<T>,
    /// Total iterations over all descents.
    pub iterations: usize,
    /// Total model evaluations over all descents.
    pub evaluations: usize,
    /// Descents run.
    pub restarts: usize,
    /// Descents abandoned by restart pruning (not in the candidate table).
    pub abandoned: usize,
    /// The distinct minima, best first; `candidate_count` of them are valid.
    pub candidates: [Option<Candidate<T>>; MAX_CANDIDATES],
    /// Number of valid entries in `candidates`.
    pub candidate_count: usize,
    /// A distinct minimum fits nearly as well as the best (see the module docs).
    pub ambiguous: bool,
    /// Which angles were determined: `[pitch, yaw, roll]`. Yaw is `false` when held (shadow).
    pub determined: [bool; 3],
    /// The epoch's observability as reported by the model.
    pub observability: Observability,
    /// [`Policy::Smart`]: the closed-form initializer gave at least one start.
    pub initialized: bool,
    /// [`Policy::Smart`]: the initializer was unavailable or its residual was poor, so
    /// [`RestartConfig::restarts`] random starts were run as well.
    pub fell_back: bool,
    /// The fit was weighted (a noise model or per-sensor σ).
    pub weighted: bool,
    /// J_w at the best attitude (see [`Candidate::weighted_cost`]).
    pub weighted_cost: T,
    /// For an unweighted fit, the residual-based noise estimate σ̂ (W/m²) behind `weighted_cost`, the bound and
    /// the verdict; `None` for a weighted fit, or when M − n = 0.
    pub sigma_hat_w_m2: Option<T>,
    /// IRLS passes run over all candidates (0 for least squares).
    pub irls_passes: usize,
    /// The Cramér–Rao bound at the best attitude ([`qualify`]); `None` when the information is singular, the
    /// noise level is unknown (unweighted, M − n = 0), or [`qualify`] was not run.
    pub bound: Option<Bound<T>>,
    /// Confident or not, and why ([`qualify`]); before it runs, [`super::Doubt::NoBound`].
    pub verdict: Verdict<T>,
}

impl<T: RealField + Copy> Solution<T> {
    /// Storage for a solution not yet solved (for [`solve_faithful_into`]): the zero attitude at zero cost, no
    /// candidates, no bound, and a verdict that is not confident ([`Doubt::NoBound`]). Not a result: every field
    /// is overwritten by a successful solve.
    pub fn unsolved() -> Self {
        let zero = Attitude {
            pitch: T::zero(),
            yaw: T::zero(),
            roll: T::zero(),
        };
        Solution {
            attitude: zero,
            cost: T::zero(),
            quaternion: UnitQuaternion::identity(),
            best_descent: Descent {
                attitude: zero,
                cost: T::zero(),
                gradient_norm: T::zero(),
                iterations: 0,
                evaluations: 0,
                stop: StopReason::MaxIterations,
                fallback_steps: 0,
            },
            iterations: 0,
            evaluations: 0,
            restarts: 0,
            abandoned: 0,
            candidates: [None; MAX_CANDIDATES],
            candidate_count: 0,
            ambiguous: false,
            determined: [false; 3],
            observability: Observability {
                yaw_observable: false,
                planet_negligible: false,
            },
            initialized: false,
            fell_back: false,
            weighted: false,
            weighted_cost: T::zero(),
            sigma_hat_w_m2: None,
            irls_passes: 0,
            bound: None,
            verdict: Verdict {
                confident: false,
                doubt: Doubt::NoBound,
                likelihood_ratio: [T::zero(); MAX_CANDIDATES],
                count: 0,
                plausible_rivals: 0,
                cost_per_dof: T::zero(),
            },
        }
    }

    /// The valid candidates, best first.
    pub fn candidates(&self) -> impl Iterator<Item = &Candidate<T>> {
        self.candidates.iter().flatten()
    }
}

/// Table of distinct minima, sorted by cost.
struct Table<T> {
    slots: [Option<Candidate<T>>; MAX_CANDIDATES],
    len: usize,
}

impl<T: RealField + Copy> Table<T> {
    fn new() -> Self {
        Table {
            slots: [None; MAX_CANDIDATES],
            len: 0,
        }
    }

    fn insert(&mut self, attitude: Attitude<T>, cost: T, merge: T) {
        self.insert_hits(attitude, cost, merge, 1);
    }

    /// Inserts a minimum found by `hits` descents; `cost` is the descent's objective (J, or J_w when weighted),
    /// kept in both cost fields until [`Run::finish`] separates them.
    fn insert_hits(&mut self, attitude: Attitude<T>, cost: T, merge: T, hits: usize) {
        for c in self.slots.iter_mut().flatten() {
            if c.attitude.rotation_angle_to(&attitude) <= merge {
                c.hits += hits;
                if cost < c.cost {
                    c.attitude = attitude;
                    c.cost = cost;
                    c.weighted_cost = cost;
                }
                self.sort();
                return;
            }
        }
        let new = Candidate {
            attitude,
            cost,
            hits,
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
        self.sort();
    }

    fn sort(&mut self) {
        // Insertion sort on ≤ 8 entries; `None` sorts last.
        for i in 1..self.len {
            let mut j = i;
            while j > 0 {
                let swap = match (self.slots.get(j - 1), self.slots.get(j)) {
                    (Some(Some(a)), Some(Some(b))) => b.cost < a.cost,
                    _ => false,
                };
                if !swap {
                    break;
                }
                self.slots.swap(j - 1, j);
                j -= 1;
            }
        }
    }
}

/// A uniform draw in [0, 1) from 53 random bits.
fn unit<R: RngCore>(rng: &mut R) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Draws a start uniformly in the definition ranges; yaw is 0 when it is held.
pub fn random_start<T: RealField + Copy, R: RngCore>(rng: &mut R, yaw_free: bool) -> Attitude<T> {
    let pi = core::f64::consts::PI;
    let pitch = (unit(rng) - 0.5) * pi;
    let yaw = (unit(rng) - 0.5) * 2.0 * pi;
    let roll = (unit(rng) - 0.5) * 2.0 * pi;
    Attitude {
        pitch: convert(pitch),
        yaw: if yaw_free { convert(yaw) } else { T::zero() },
        roll: convert(roll),
    }
}

/// How a determination chooses its starting points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Policy {
    /// The dissertation's method (§2.3): descents from the extra starts and [`RestartConfig::restarts`] uniform
    /// random starts only. The default, so that the dissertation replay is unchanged.
    #[default]
    Faithful,
    /// The closed-form initializer of [`super::init`], a descent from each of its starts, then `restarts`
    /// random starts. When the initializer is unavailable or the best residual fails
    /// [`InitConfig::residual_tolerance`], the solver falls back to [`RestartConfig::restarts`] random starts.
    Smart {
        /// Random restarts run after the initialized descents (k).
        restarts: usize,
    },
}

/// Accumulates descents into the table of distinct minima.
struct Run<'p, 'a, T, M> {
    problem: &'p Problem<'a, T, M>,
    config: &'p RestartConfig<T>,
    descent: DescentConfig<T>,
    floor: T,
    table: Table<T>,
    best: Option<Descent<T>>,
    iterations: usize,
    evaluations: usize,
    runs: usize,
    abandoned: usize,
    irls_passes: usize,
    random_runs: usize,
    /// The epoch's observability, as the model reported it at the start.
    observability: Observability,
}

impl<'p, 'a, T: RealField + Copy, M: FluxModel<T>> Run<'p, 'a, T, M> {
    /// A run with nothing descended yet; yaw is held in shadow ([`Run::yaw_free`]). Built in the caller's
    /// frame: nothing but the run itself is returned, so it is not copied out of a tuple.
    #[inline(never)]
    fn start(problem: &'p Problem<'a, T, M>, config: &'p RestartConfig<T>) -> Self {
        let observability = problem.model().observability();
        let mut descent = config.descent;
        if !observability.yaw_observable {
            descent.free[1] = false;
        }
        Run {
            problem,
            config,
            descent,
            floor: config.ambiguity_floor_w2_m4 * convert(problem.sensor_count() as f64),
            table: Table::new(),
            best: None,
            iterations: 0,
            evaluations: 0,
            runs: 0,
            abandoned: 0,
            irls_passes: 0,
            random_runs: 0,
            observability,
        }
    }

    /// Whether yaw is free (not held in shadow).
    fn yaw_free(&self) -> bool {
        self.descent.free[1]
    }

    /// The dissertation's starts: `extra_starts`, then `config.restarts` random ones.
    fn faithful<R: RngCore>(&mut self, extra_starts: &[Attitude<T>], rng: &mut R) -> Result<(), AttitudeError> {
        for s in extra_starts {
            self.descend_from(s)?;
        }
        self.random(self.config.restarts, rng)
    }

    /// The solution: the best descent, the table of distinct minima and the ambiguity flag.
    #[inline(never)]
    fn finish(mut self, initialized: bool, fell_back: bool, out: &mut Solution<T>) -> Result<(), AttitudeError> {
        let (yaw_free, observability) = (self.yaw_free(), self.observability);
        let best = self.best.ok_or(AttitudeError::NoStarts)?;
        let weighted = self.problem.is_weighted();
        let sensors = self.problem.sensor_count();
        let determined = if yaw_free { 3 } else { 2 };
        let mut sigma_hat = None;
        let mut cost = best.cost;
        if weighted {
            // The objective was J_w (or Σρ after IRLS); the unweighted J in W²/m⁴ from one evaluation each.
            for c in self.table.slots.iter_mut().flatten() {
                let e = self.problem.evaluate(&c.attitude)?;
                self.evaluations += 1;
                c.cost = e
                    .flux
                    .iter()
                    .zip(self.problem.measured())
                    .fold(T::zero(), |a, (&q, &m)| a + (q - m) * (q - m));
            }
            if let Some(Some(first)) = self.table.slots.first() {
                cost = first.cost;
            }
        } else if sensors > determined {
            let mean_square =
                self.problem.measured().iter().fold(T::zero(), |a, &q| a + q * q) / convert(sensors as f64);
            let dof: T = convert((sensors - determined) as f64);
            let s2 = (best.cost / dof).max(T::default_epsilon() * mean_square);
            if s2 > T::zero() && s2.is_finite() {
                sigma_hat = Some(s2.sqrt());
                for c in self.table.slots.iter_mut().flatten() {
                    c.weighted_cost = c.cost / s2;
                }
            }
        }
        let best_w = self
            .table
            .slots
            .first()
            .copied()
            .flatten()
            .map_or(best.cost, |c| c.weighted_cost);
        let half: T = convert(0.5);
        for c in self.table.slots.iter_mut().flatten() {
            let d = (c.weighted_cost - best_w).max(T::zero());
            c.likelihood_ratio = if d.is_finite() { (-d * half).exp() } else { T::zero() };
        }
        let distinct = |c: &&Candidate<T>| c.attitude.rotation_angle_to(&best.attitude) > self.config.merge_angle_rad;
        let ambiguous = if weighted {
            let min = self.config.confidence.min_likelihood_ratio;
            self.table
                .slots
                .iter()
                .flatten()
                .filter(distinct)
                .any(|c| c.likelihood_ratio >= min)
        } else {
            let threshold = self.config.ambiguity_ratio * best.cost + self.floor;
            self.table
                .slots
                .iter()
                .flatten()
                .filter(distinct)
                .any(|c| c.cost <= threshold)
        };
        let mut costs = [T::zero(); MAX_CANDIDATES];
        for (slot, c) in costs.iter_mut().zip(self.table.slots.iter().flatten()) {
            *slot = c.weighted_cost;
        }
        let verdict = assess(
            costs.get(..self.table.len).unwrap_or(&[]),
            sensors,
            determined,
            None,
            &self.config.confidence,
        );
        // Written in the caller's storage, not returned (one copy less on a microcontroller's stack).
        *out = Solution {
            attitude: best.attitude,
            cost,
            quaternion: best.attitude.quaternion(),
            best_descent: best,
            iterations: self.iterations,
            evaluations: self.evaluations,
            restarts: self.runs,
            abandoned: self.abandoned,
            candidates: self.table.slots,
            candidate_count: self.table.len,
            ambiguous,
            determined: [true, yaw_free, true],
            observability,
            initialized,
            fell_back,
            weighted,
            weighted_cost: best_w,
            sigma_hat_w_m2: sigma_hat,
            irls_passes: self.irls_passes,
            bound: None,
            verdict,
        };
        Ok(())
    }

    /// The robust refinement: IRLS from each candidate (see the module docs), then a new table of the refined
    /// minima (merged again within the merge angle), with Σρ(z) as their J_w. Least squares returns at once. Not
    /// inlined: its tables and reweighted problem are on the stack only while it runs, not through the descents.
    #[inline(never)]
    fn refine_robust(&mut self) -> Result<(), AttitudeError> {
        let loss = self.config.loss;
        if loss == Loss::LeastSquares {
            return Ok(());
        }
        let old = self.table.slots;
        let mut table = Table::new();
        let mut best: Option<Descent<T>> = None;
        let tol: T = convert(IRLS_WEIGHT_TOLERANCE);
        for c in old.iter().flatten() {
            let mut attitude = c.attitude;
            let mut weights = [T::one(); MAX_SENSORS];
            let mut last: Option<Descent<T>> = None;
            for pass in 0..MAX_IRLS_PASSES {
                let e = self.problem.evaluate(&attitude)?;
                self.evaluations += 1;
                let mut next = [T::one(); MAX_SENSORS];
                let mut change = T::zero();
                for ((n, w), &z) in next.iter_mut().zip(weights.iter()).zip(e.residual.iter()).take(e.count) {
                    *n = loss.weight(z);
                    change = change.max((*n - *w).abs());
                }
                if pass > 0 && change <= tol {
                    break;
                }
                weights = next;
                let p = self.problem.reweighted(&weights);
                let d = descend(&p, &attitude, &self.descent)?;
                self.iterations += d.iterations;
                self.evaluations += d.evaluations;
                self.irls_passes += 1;
                attitude = d.attitude;
                last = Some(d);
            }
            let e = self.problem.evaluate(&attitude)?;
            self.evaluations += 1;
            let rho = e.residual.iter().take(e.count).fold(T::zero(), |a, &z| a + loss.rho(z));
            if !rho.is_finite() {
                continue;
            }
            table.insert_hits(attitude, rho, self.config.merge_angle_rad, c.hits);
            if best.is_none_or(|b| rho < b.cost) {
                let template = last.or(self.best);
                if let Some(t) = template {
                    best = Some(Descent {
                        attitude,
                        cost: rho,
                        gradient_norm: e.gradient.norm(),
                        ..t
                    });
                }
            }
        }
        if best.is_some() {
            self.table = table;
            self.best = best;
        }
        Ok(())
    }
}

impl<T: RealField + Copy, M: FluxModel<T>> Run<'_, '_, T, M> {
    fn descend_from(&mut self, start: &Attitude<T>) -> Result<(), AttitudeError> {
        let start = if self.descent.free[1] {
            *start
        } else {
            Attitude {
                yaw: T::zero(),
                ..*start
            }
        };
        let mut cfg = self.descent;
        if let (Some(ratio), Some(b)) = (self.config.prune_ratio, self.best.as_ref()) {
            cfg.abandon_above = Some(ratio * (b.cost + self.floor));
        }
        let d = descend(self.problem, &start, &cfg)?;
        self.runs += 1;
        self.iterations += d.iterations;
        self.evaluations += d.evaluations;
        if d.stop == StopReason::Abandoned {
            self.abandoned += 1;
            return Ok(());
        }
        self.table.insert(d.attitude, d.cost, self.config.merge_angle_rad);
        if self.best.is_none_or(|b| d.cost < b.cost) {
            self.best = Some(d);
        }
        Ok(())
    }

    fn random<R: RngCore>(&mut self, count: usize, rng: &mut R) -> Result<(), AttitudeError> {
        for _ in 0..count {
            let start = random_start(rng, self.descent.free[1]);
            self.descend_from(&start)?;
            self.random_runs += 1;
        }
        Ok(())
    }

    /// A weighted fit: random descents up to [`RestartConfig::confidence_restarts`].
    fn top_up<R: RngCore>(&mut self, rng: &mut R) -> Result<(), AttitudeError> {
        if self.problem.is_weighted() && self.random_runs < self.config.confidence_restarts {
            self.random(self.config.confidence_restarts - self.random_runs, rng)?;
        }
        Ok(())
    }

    /// Descents from `center` with one angle moved by ±jitter (yaw skipped when held).
    fn jitter(&mut self, center: &Attitude<T>) -> Result<(), AttitudeError> {
        let h = self.config.init.jitter_rad;
        let mut done = 0usize;
        for axis in 0..3 {
            if axis == 1 && !self.descent.free[1] {
                continue;
            }
            for sign in [T::one(), -T::one()] {
                if done >= self.config.init.jitter_starts {
                    return Ok(());
                }
                let mut a = center.as_array();
                if let Some(x) = a.get_mut(axis) {
                    *x += h * sign;
                }
                let [pitch, yaw, roll] = a;
                self.descend_from(&Attitude { pitch, yaw, roll }.reduced())?;
                done += 1;
            }
        }
        Ok(())
    }

    /// √(J_best / Σ q²) ≤ tolerance: the residual check of the `Smart` policy.
    fn residual_ok(&self) -> bool {
        let Some(b) = self.best.as_ref() else {
            return false;
        };
        let scale = self.problem.measured().iter().fold(T::zero(), |a, &q| a + q * q);
        let tol = self.config.init.residual_tolerance;
        // A weighted objective is dimensionless: the check needs the unweighted J of the best.
        let cost = if self.problem.is_weighted() {
            match self.problem.evaluate(&b.attitude) {
                Ok(e) => e
                    .flux
                    .iter()
                    .zip(self.problem.measured())
                    .fold(T::zero(), |a, (&q, &m)| a + (q - m) * (q - m)),
                Err(_) => return false,
            }
        } else {
            b.cost
        };
        cost <= tol * tol * scale
    }
}

/// Determines the attitude according to [`RestartConfig::policy`].
///
/// * [`Policy::Faithful`]: descents from `extra_starts` (e.g. a previous solution or published starting
///   points), then `config.restarts` random starts, keeping the table of distinct minima.
/// * [`Policy::Smart`]: descents from the initializer's starts, then `extra_starts`, then k random starts; if
///   the initializer is unavailable or the best residual is poor, `config.restarts` random starts follow
///   ([`Solution::fell_back`]).
///
/// In shadow (the model reports yaw unobservable) yaw is held at 0 and only (ϑ, γ) are solved, as in the
/// dissertation; [`Solution::determined`] says so. Errors: a model error at a start point, or no start at all.
pub fn solve<T: RealField + Copy, M: FluxModel<T>, R: RngCore>(
    problem: &Problem<'_, T, M>,
    config: &RestartConfig<T>,
    extra_starts: &[Attitude<T>],
    rng: &mut R,
) -> Result<Solution<T>, AttitudeError> {
    let prepared = prepare(problem, config)?;
    let problem = &prepared;
    let mut run = Run::start(problem, config);
    let yaw_free = run.yaw_free();
    let mut fell_back = false;
    let mut initialized = false;
    match config.policy {
        Policy::Faithful => run.faithful(extra_starts, rng)?,
        Policy::Smart { restarts } => {
            // An unavailable initializer is not an error: the random restarts below take over.
            if let Ok(init) = initial_attitude(problem, &config.init, yaw_free) {
                run.evaluations += init.evaluations;
                initialized = init.count > 0;
                for s in init.starts() {
                    run.descend_from(s)?;
                }
                if let Some(best) = run.best.map(|b| b.attitude) {
                    run.jitter(&best)?;
                }
            }
            for s in extra_starts {
                run.descend_from(s)?;
            }
            run.random(restarts, rng)?;
            if !initialized || !run.residual_ok() {
                fell_back = true;
                run.random(config.restarts, rng)?;
            }
        }
    }
    run.top_up(rng)?;
    run.refine_robust()?;
    let mut solution = Solution::unsolved();
    run.finish(initialized, fell_back, &mut solution)?;
    qualify(problem, config, &mut solution)?;
    Ok(solution)
}

/// [`solve`] with [`Policy::Faithful`] whatever `config.policy` says, and without the initializer's code: for
/// flash-constrained targets that never use [`Policy::Smart`] (the firmware's dissertation-faithful build).
pub fn solve_faithful<T: RealField + Copy, M: FluxModel<T>, R: RngCore>(
    problem: &Problem<'_, T, M>,
    config: &RestartConfig<T>,
    extra_starts: &[Attitude<T>],
    rng: &mut R,
) -> Result<Solution<T>, AttitudeError> {
    let mut solution = Solution::unsolved();
    solve_faithful_into(problem, config, extra_starts, rng, &mut solution)?;
    Ok(solution)
}

/// [`solve_faithful`] writing the solution into `out`, the caller's storage (a [`Solution`] is ≈ 0.6 KB in f32,
/// which a microcontroller keeps out of the solver's stack frames). On an error `out` is unspecified.
pub fn solve_faithful_into<T: RealField + Copy, M: FluxModel<T>, R: RngCore>(
    problem: &Problem<'_, T, M>,
    config: &RestartConfig<T>,
    extra_starts: &[Attitude<T>],
    rng: &mut R,
    out: &mut Solution<T>,
) -> Result<(), AttitudeError> {
    as_solved(problem, config, |p| faithful_on(p, config, extra_starts, rng, out))
}

/// Runs `f` on the problem as `config` solves it: `problem` itself when it needs no weighting (an unweighted fit,
/// or a problem weighted already), else its copy weighted by [`RestartConfig::noise`], made in
/// [`on_prepared`]'s frame: a prepared copy (σ, weights and scales for MAX_SENSORS rows) of a problem that needs
/// none would sit on a microcontroller's stack through every descent.
fn as_solved<'a, T: RealField + Copy, M: FluxModel<T>, R>(
    problem: &Problem<'a, T, M>,
    config: &RestartConfig<T>,
    f: impl FnOnce(&Problem<'a, T, M>) -> Result<R, AttitudeError>,
) -> Result<R, AttitudeError> {
    if needs_preparing(problem, config) {
        on_prepared(problem, config, f)
    } else {
        validate_config(problem, config)?;
        f(problem)
    }
}

/// [`as_solved`]'s weighted branch. Not inlined: the weighted copy is in this frame only.
#[inline(never)]
fn on_prepared<'a, T: RealField + Copy, M: FluxModel<T>, R>(
    problem: &Problem<'a, T, M>,
    config: &RestartConfig<T>,
    f: impl FnOnce(&Problem<'a, T, M>) -> Result<R, AttitudeError>,
) -> Result<R, AttitudeError> {
    let prepared = prepare(problem, config)?;
    f(&prepared)
}

/// The `Faithful` restarts, the weighted top-up and the robust refinement on a prepared problem.
fn faithful_on<T: RealField + Copy, M: FluxModel<T>, R: RngCore>(
    problem: &Problem<'_, T, M>,
    config: &RestartConfig<T>,
    extra_starts: &[Attitude<T>],
    rng: &mut R,
    out: &mut Solution<T>,
) -> Result<(), AttitudeError> {
    let mut run = Run::start(problem, config);
    run.faithful(extra_starts, rng)?;
    run.top_up(rng)?;
    run.refine_robust()?;
    run.finish(false, false, out)
}

/// Whether [`prepare`] would weight `problem` (a noise model on an unweighted problem).
fn needs_preparing<T: RealField + Copy, M: FluxModel<T>>(
    problem: &Problem<'_, T, M>,
    config: &RestartConfig<T>,
) -> bool {
    config.noise.is_some() && !problem.is_weighted()
}

/// The problem a configuration solves: weighted by [`RestartConfig::noise`] unless it is weighted already.
///
/// Errors: an invalid loss, verdict threshold or noise model, or a robust loss on an unweighted problem.
fn prepare<'a, T: RealField + Copy, M: FluxModel<T>>(
    problem: &Problem<'a, T, M>,
    config: &RestartConfig<T>,
) -> Result<Problem<'a, T, M>, AttitudeError> {
    let prepared = match config.noise {
        Some(noise) if !problem.is_weighted() => {
            // Re-check the model's parameters: the fields are public.
            NoiseModel::new(noise.relative, noise.floor_w_m2)?;
            problem.weighted_by(&noise)?
        }
        _ => *problem,
    };
    validate_config(&prepared, config)?;
    Ok(prepared)
}

/// The checks of [`prepare`] on a problem that is already as it will be solved: a valid loss and verdict
/// threshold, and a robust loss only on a weighted problem.
fn validate_config<T: RealField + Copy, M: FluxModel<T>>(
    prepared: &Problem<'_, T, M>,
    config: &RestartConfig<T>,
) -> Result<(), AttitudeError> {
    config.loss.validate()?;
    config.confidence.validate()?;
    if config.loss != Loss::LeastSquares && !prepared.is_weighted() {
        let value = match config.loss {
            Loss::Huber { k } => super::problem::to_f64(k),
            Loss::Cauchy { c } => super::problem::to_f64(c),
            Loss::LeastSquares => 0.0,
        };
        return Err(AttitudeError::InvalidParameter {
            what: "a robust loss needs a weighted fit (RestartConfig::noise or Problem::with_noise)",
            value,
        });
    }
    Ok(())
}

/// Puts the Cramér–Rao bound at the best attitude on `solution.bound` and the verdict on `solution.verdict`.
///
/// The information is F = Σ_m w_m j_mᵀ j_m / σ_m² from the Jacobian at the best attitude, with σ_m the configured
/// noise (weighted fit; w_m the robust weights at the best) or σ̂ ([`Solution::sigma_hat_w_m2`], unweighted). A
/// singular or non-finite information leaves `bound` at `None` (never NaN), and the verdict then says
/// [`super::Doubt::NoBound`]. [`solve`] calls this; after [`solve_faithful`] call it with the same problem and
/// configuration. Errors: the configuration's (as [`solve`]), or the model failing at the best attitude.
pub fn qualify<T: RealField + Copy, M: FluxModel<T>>(
    problem: &Problem<'_, T, M>,
    config: &RestartConfig<T>,
    solution: &mut Solution<T>,
) -> Result<(), AttitudeError> {
    as_solved(problem, config, |p| qualify_on(p, config, solution))
}

/// The bound and verdict of [`qualify`] on the problem as solved. Not inlined: its evaluation record and
/// information matrix are on the stack only while it runs.
#[inline(never)]
fn qualify_on<T: RealField + Copy, M: FluxModel<T>>(
    p: &Problem<'_, T, M>,
    config: &RestartConfig<T>,
    solution: &mut Solution<T>,
) -> Result<(), AttitudeError> {
    let e = p.evaluate(&solution.attitude)?;
    solution.evaluations += 1;
    let mut info = Information::new();
    let mut ok = true;
    let inv_var = solution.sigma_hat_w_m2.map(|s| T::one() / (s * s));
    for (&row, &z) in e.jacobian.iter().zip(e.residual.iter()).take(e.count) {
        let weight = match (p.is_weighted(), inv_var) {
            (true, _) => config.loss.weight(z),
            (false, Some(w)) => w,
            (false, None) => {
                ok = false;
                break;
            }
        };
        ok &= info.add_weighted_row(row, weight).is_ok();
    }
    solution.bound = if ok {
        info.bound(&solution.attitude, solution.determined).ok()
    } else {
        None
    };
    let mut costs = [T::zero(); MAX_CANDIDATES];
    for (slot, c) in costs.iter_mut().zip(solution.candidates()) {
        *slot = c.weighted_cost;
    }
    let determined = solution.determined.iter().filter(|&&d| d).count();
    solution.verdict = assess(
        costs.get(..solution.candidate_count).unwrap_or(&[]),
        p.sensor_count(),
        determined,
        solution.bound.as_ref(),
        &config.confidence,
    );
    Ok(())
}

/// Returns `true` if the descent converged by one of the two stopping rules (3.79)/(3.80).
pub fn converged(stop: StopReason) -> bool {
    matches!(stop, StopReason::GradientSmall | StopReason::AnglesStuck)
}
