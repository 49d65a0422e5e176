//! Random restarts (§2.3): descents from uniform random starts, a table of distinct minima, and ambiguity.
//!
//! Starts are drawn uniformly in the definition ranges, ϑ ∈ [−90°, 90°], ψ, γ ∈ [−180°, 180°), from an injected
//! RNG, so that a seeded generator makes the result bit-reproducible. Minima closer than
//! [`RestartConfig::merge_angle_rad`] (a rotation angle, so equivalent triples merge) are one candidate.
//!
//! **Ambiguity.** The result is flagged `ambiguous` when a distinct candidate fits nearly as well as the best:
//! J_alt ≤ `ambiguity_ratio` · J_best + `ambiguity_floor_w2_m4`. With the defaults (ratio 2, floor 1 W²/m⁴ per
//! sensor) an alternative whose RMS residual is within √2 of the best, or within 1 W/m² RMS when the best fits
//! exactly, is reported.

use super::descent::{descend, Descent, DescentConfig, StopReason};
use super::init::{initial_attitude, InitConfig};
use super::problem::{FluxModel, Observability, Problem};
use super::AttitudeError;
use crate::frames::Attitude;
use nalgebra::{convert, RealField, UnitQuaternion};
use rand_core::RngCore;

/// Capacity of the table of distinct minima.
pub const MAX_CANDIDATES: usize = 8;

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
}

impl<T: RealField + Copy> Default for RestartConfig<T> {
    /// 1000 restarts, merge within 1°, κ = 2, floor 1 W²/m⁴ per sensor, pruning at 100 × (J_best + floor) after
    /// 10 iterations, default descent, the `Faithful` policy.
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
        }
    }
}

/// One distinct local minimum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate<T> {
    /// The attitude at the minimum.
    pub attitude: Attitude<T>,
    /// J there (W²/m⁴).
    pub cost: T,
    /// How many descents ended in this minimum.
    pub hits: usize,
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
    /// The descent that found the best attitude.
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
}

impl<T: RealField + Copy> Solution<T> {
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
        for c in self.slots.iter_mut().flatten() {
            if c.attitude.rotation_angle_to(&attitude) <= merge {
                c.hits += 1;
                if cost < c.cost {
                    c.attitude = attitude;
                    c.cost = cost;
                }
                self.sort();
                return;
            }
        }
        let new = Candidate {
            attitude,
            cost,
            hits: 1,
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
}

impl<'p, 'a, T: RealField + Copy, M: FluxModel<T>> Run<'p, 'a, T, M> {
    /// A run with nothing descended yet; yaw is held in shadow. Returns whether yaw is free, and the epoch's
    /// observability.
    #[inline(never)]
    fn start(problem: &'p Problem<'a, T, M>, config: &'p RestartConfig<T>) -> (Self, bool, Observability) {
        let observability = problem.model().observability();
        let mut descent = config.descent;
        if !observability.yaw_observable {
            descent.free[1] = false;
        }
        let yaw_free = descent.free[1];
        let run = Run {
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
        };
        (run, yaw_free, observability)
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
    fn finish(
        self,
        yaw_free: bool,
        observability: Observability,
        initialized: bool,
        fell_back: bool,
    ) -> Result<Solution<T>, AttitudeError> {
        let best = self.best.ok_or(AttitudeError::NoStarts)?;
        let table = self.table;
        let threshold = self.config.ambiguity_ratio * best.cost + self.floor;
        let ambiguous = table
            .slots
            .iter()
            .flatten()
            .filter(|c| c.attitude.rotation_angle_to(&best.attitude) > self.config.merge_angle_rad)
            .any(|c| c.cost <= threshold);
        Ok(Solution {
            attitude: best.attitude,
            cost: best.cost,
            quaternion: best.attitude.quaternion(),
            best_descent: best,
            iterations: self.iterations,
            evaluations: self.evaluations,
            restarts: self.runs,
            abandoned: self.abandoned,
            candidates: table.slots,
            candidate_count: table.len,
            ambiguous,
            determined: [true, yaw_free, true],
            observability,
            initialized,
            fell_back,
        })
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
        b.cost <= tol * tol * scale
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
    let (mut run, yaw_free, observability) = Run::start(problem, config);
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
    run.finish(yaw_free, observability, initialized, fell_back)
}

/// [`solve`] with [`Policy::Faithful`] whatever `config.policy` says, and without the initializer's code: for
/// flash-constrained targets that never use [`Policy::Smart`] (the firmware's dissertation-faithful build).
pub fn solve_faithful<T: RealField + Copy, M: FluxModel<T>, R: RngCore>(
    problem: &Problem<'_, T, M>,
    config: &RestartConfig<T>,
    extra_starts: &[Attitude<T>],
    rng: &mut R,
) -> Result<Solution<T>, AttitudeError> {
    let (mut run, yaw_free, observability) = Run::start(problem, config);
    run.faithful(extra_starts, rng)?;
    run.finish(yaw_free, observability, false, false)
}

/// Returns `true` if the descent converged by one of the two stopping rules (3.79)/(3.80).
pub fn converged(stop: StopReason) -> bool {
    matches!(stop, StopReason::GradientSmall | StopReason::AnglesStuck)
}
