//! The fault-injection harness (issue 11): single bit flips in the estimator's configuration, state and
//! intermediate buffers, at random moments of an estimate, classified against the same estimate without the flip.
//!
//! A pass is simulated and fed to an [`Estimator`]; at regular *checkpoints* after warm-up the estimator is cloned
//! just before an estimate. One injection takes a checkpoint, a *site* and a uniformly random bit within it:
//!
//! * `config` — the configuration words (plate specs, normals, coatings, inverse-solver models, orbit, solver
//!   settings), flipped before the estimate;
//! * `state` — the channels' inverse-solver buffers, flux histories and health, and the warm start, flipped
//!   before the estimate;
//! * `context` — the epoch context, after it is built;
//! * `aligned` — the aligned fluxes and their σ, after alignment;
//! * `evaluation` — one model evaluation's fluxes and Jacobian, at a uniformly random evaluation of the solve;
//! * `between-runs` — the whole estimator between the two runs of a dual execution (only when it is on).
//!
//! Then the estimate runs, the next few samples are pushed and one more estimate follows (a flip in state may only
//! show later). The outcome, worst first: **crash** (a panic), **escaped** (an estimate returned as valid whose
//! rotation differs from the flip-free one by more than [`HARMLESS_DEG`], or whose determined-angle flags differ),
//! **detected** (a seal, self-check, dual-execution or watchdog error), **rejected** (another error where the
//! flip-free estimate succeeded: no output, which is safe), **harmless** (the same outputs within tolerance).

use crate::commands::simulate_pass::{simulate, PassFile};
use crate::commands::CommandError;
use rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;
use thermatt::estimator::{Estimate, Estimator, EstimatorConfig, EstimatorError, Point, Protection, Upset, WATCHDOG};
use thermatt::ihcp::{BeckConfig, Sample};
use thermatt::integrity::{BitFlip, Visit};

/// An output within this rotation (degrees) of the flip-free output is harmless: two orders of magnitude below the
/// estimator's own error (sunlit p95 ≈ 3° on the case-2 pass, docs/ESTIMATOR.md).
pub const HARMLESS_DEG: f64 = 0.1;

/// Samples pushed between the injected estimate and the follow-up estimate.
pub const FOLLOW_UP_SAMPLES: usize = 10;

type Est = Estimator<f64, Xoshiro256PlusPlus>;

/// Where a bit is flipped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Site {
    /// Configuration words, before the estimate.
    Config,
    /// State words, before the estimate.
    State,
    /// The epoch context.
    Context,
    /// The aligned fluxes and σ.
    Aligned,
    /// One model evaluation's outputs.
    Evaluation,
    /// The estimator between the runs of a dual execution.
    BetweenRuns,
}

impl Site {
    /// The sites that exist under `protection`.
    pub fn all(protection: Protection) -> &'static [Site] {
        if protection.dual_execution {
            &[
                Site::Config,
                Site::State,
                Site::Context,
                Site::Aligned,
                Site::Evaluation,
                Site::BetweenRuns,
            ]
        } else {
            &[
                Site::Config,
                Site::State,
                Site::Context,
                Site::Aligned,
                Site::Evaluation,
            ]
        }
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Site::Config => "config",
            Site::State => "state",
            Site::Context => "context",
            Site::Aligned => "aligned",
            Site::Evaluation => "evaluation",
            Site::BetweenRuns => "between-runs",
        }
    }
}

/// The outcome of one injection.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Outcome {
    /// Same outputs within tolerance.
    Harmless,
    /// A protection (seal, self-check, dual execution) or the watchdog reported it.
    Detected,
    /// Another error where the flip-free estimate succeeded: no output.
    Rejected,
    /// A wrong estimate returned as valid.
    Escaped,
    /// A panic.
    Crash,
}

/// A cloned estimator just before an estimate, with what follows it.
#[derive(Clone)]
pub struct Checkpoint {
    est: Est,
    t_s: f64,
    follow: Vec<(f64, Vec<f64>)>,
    reference: [Result<Estimate<f64>, EstimatorError>; 2],
    evaluations: usize,
}

/// Builds the estimator of `pass` with `protection`, runs the pass and keeps a checkpoint every `every_s` seconds
/// after the first successful warm estimate (at most `max` of them).
pub fn checkpoints(
    pass: &PassFile,
    protection: Protection,
    every_s: f64,
    max: usize,
) -> Result<Vec<Checkpoint>, CommandError> {
    let rows = simulate(pass, &mut |_, _| {})?;
    let spec = pass.spec()?;
    let es = &pass.estimator;
    let dt = pass.sample_interval_s;
    let mut cfg = EstimatorConfig::<f64>::for_interval(dt, es.future_steps);
    cfg.warm_restarts = es.warm_restarts;
    cfg.cold_restarts = es.cold_restarts;
    cfg.protection = protection;
    let mut est = Estimator::new(pass.provider()?, cfg, Xoshiro256PlusPlus::seed_from_u64(es.seed));
    let mut beck = BeckConfig::new(&spec, dt, pass.noise.sigma_c, es.future_steps);
    beck.quantum_k = pass.noise.quantum_c;
    for (_, n) in pass.layout()? {
        est.add_channel(&spec, n, beck)
            .map_err(|e| CommandError(e.to_string()))?;
    }
    let every = ((es.estimate_every_s / dt).round() as usize).max(1);
    let between = ((every_s / dt).round() as usize).max(1);
    let mut out = Vec::new();
    let mut warm = false;
    let mut last_checkpoint: Option<usize> = None;
    for (k, row) in rows.iter().enumerate() {
        for (m, &y) in row.temps_k.iter().enumerate() {
            est.push(m, Sample::new(row.t_s, y))
                .map_err(|e| CommandError(e.to_string()))?;
        }
        if k % every != 0 || k == 0 {
            continue;
        }
        let Some(ta) = est.aligned_time() else { continue };
        let due = warm && last_checkpoint.is_none_or(|c| k >= c + between);
        if due && out.len() < max {
            let follow: Vec<(f64, Vec<f64>)> = rows
                .iter()
                .skip(k + 1)
                .take(FOLLOW_UP_SAMPLES)
                .map(|r| (r.t_s, r.temps_k.clone()))
                .collect();
            let mut probe = Counter::default();
            let mut clone = est.clone();
            let first = clone.estimate_with_upset(ta, &mut probe);
            let second = follow_up(&mut clone, &follow, &mut Counter::default());
            out.push(Checkpoint {
                est: est.clone(),
                t_s: ta,
                follow,
                reference: [first, second],
                evaluations: probe.evaluations.max(1),
            });
            last_checkpoint = Some(k);
        }
        if est.estimate(ta).is_ok() {
            warm = true;
        }
    }
    if out.is_empty() {
        return Err(CommandError("the pass gave no checkpoint (too short?)".into()));
    }
    Ok(out)
}

/// Pushes the follow-up samples and estimates once more.
fn follow_up<U: Upset>(
    est: &mut Est,
    follow: &[(f64, Vec<f64>)],
    upset: &mut U,
) -> Result<Estimate<f64>, EstimatorError> {
    for (t, temps) in follow {
        for (m, &y) in temps.iter().enumerate() {
            est.push(m, Sample::new(*t, y))?;
        }
    }
    let t = est.aligned_time().ok_or(EstimatorError::NoEstimates)?;
    est.estimate_with_upset(t, upset)
}

/// Counts model evaluations (to draw the evaluation to upset).
#[derive(Default)]
struct Counter {
    evaluations: usize,
}

impl Upset for Counter {
    fn at<W: Visit + ?Sized>(&mut self, point: Point, _words: &mut W) {
        if let Point::Evaluation(n) = point {
            self.evaluations = self.evaluations.max(n + 1);
        }
    }
}

/// Flips one bit at one point, with a watchdog.
struct Injector {
    site: Site,
    /// Uniform in [0, 1): which bit among those at the site.
    fraction: f64,
    /// The evaluation to upset ([`Site::Evaluation`]).
    evaluation: usize,
    budget: usize,
    done: bool,
}

impl Injector {
    fn flip<W: Visit + ?Sized>(&mut self, words: &mut W) {
        let bits = BitFlip::bits_of(words);
        if bits == 0 {
            return;
        }
        let target = ((self.fraction * bits as f64) as u64).min(bits - 1);
        words.visit(&mut BitFlip::at(target));
        self.done = true;
    }
}

impl Upset for Injector {
    fn at<W: Visit + ?Sized>(&mut self, point: Point, words: &mut W) {
        if self.done {
            return;
        }
        let hit = matches!(
            (self.site, point),
            (Site::Context, Point::Context) | (Site::Aligned, Point::Aligned) | (Site::BetweenRuns, Point::BetweenRuns)
        ) || matches!((self.site, point), (Site::Evaluation, Point::Evaluation(n)) if n == self.evaluation);
        if hit {
            self.flip(words);
        }
    }

    fn evaluation_budget(&self) -> Option<usize> {
        Some(self.budget)
    }
}

/// A watchdog without injection (the follow-up estimate).
struct Watchdog(usize);

impl Upset for Watchdog {
    fn at<W: Visit + ?Sized>(&mut self, _point: Point, _words: &mut W) {}
    fn evaluation_budget(&self) -> Option<usize> {
        Some(self.0)
    }
}

fn is_protection_error(e: &EstimatorError) -> bool {
    matches!(
        e,
        EstimatorError::ConfigurationCorrupted { .. }
            | EstimatorError::StateCorrupted { .. }
            | EstimatorError::SelfCheckFailed { .. }
            | EstimatorError::DualMismatch { .. }
    ) || matches!(e, EstimatorError::Attitude(thermatt::attitude::AttitudeError::Model { what }) if *what == WATCHDOG)
}

fn judge(got: &Result<Estimate<f64>, EstimatorError>, reference: &Result<Estimate<f64>, EstimatorError>) -> Outcome {
    match (got, reference) {
        (Err(e), _) if is_protection_error(e) => Outcome::Detected,
        (Err(_), Ok(_)) => Outcome::Rejected,
        (Err(_), Err(_)) => Outcome::Harmless,
        (Ok(_), Err(_)) => Outcome::Escaped,
        (Ok(a), Ok(b)) => {
            let angle = a.attitude.rotation_angle_to(&b.attitude).to_degrees();
            if angle <= HARMLESS_DEG && a.determined == b.determined {
                Outcome::Harmless
            } else {
                Outcome::Escaped
            }
        }
    }
}

/// The more severe of two outcomes.
fn worst(a: Outcome, b: Outcome) -> Outcome {
    let rank = |o: Outcome| match o {
        Outcome::Harmless => 0,
        Outcome::Rejected => 1,
        Outcome::Detected => 2,
        Outcome::Escaped => 3,
        Outcome::Crash => 4,
    };
    if rank(b) > rank(a) {
        b
    } else {
        a
    }
}

/// One injection's record.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Injection {
    /// Checkpoint index.
    pub checkpoint: usize,
    /// Site.
    pub site: Site,
    /// Outcome.
    pub outcome: Outcome,
}

/// Runs injection `index` (deterministic in `seed` and `index`).
pub fn inject(checkpoints: &[Checkpoint], protection: Protection, seed: u64, index: u64) -> Injection {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let c = (rng.next_u64() % checkpoints.len() as u64) as usize;
    let sites = Site::all(protection);
    let site = sites[(rng.next_u64() % sites.len() as u64) as usize];
    let fraction = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let cp = &checkpoints[c];
    let evaluation = (rng.next_u64() % cp.evaluations as u64) as usize;
    // A hung solve (an upset iteration bound) is what a watchdog catches: 20 times the flip-free evaluations.
    let budget = 20 * cp.evaluations + 1000;
    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let mut est = cp.est.clone();
        match site {
            Site::Config => {
                let bits = bits_of_config(&mut est);
                let target = ((fraction * bits as f64) as u64).min(bits.saturating_sub(1));
                est.configuration_words(&mut BitFlip::at(target));
            }
            Site::State => {
                let bits = bits_of_state(&mut est);
                let target = ((fraction * bits as f64) as u64).min(bits.saturating_sub(1));
                est.state_words(&mut BitFlip::at(target));
            }
            _ => {}
        }
        let mut injector = Injector {
            site,
            fraction,
            evaluation,
            budget,
            done: false,
        };
        let first = est.estimate_with_upset(cp.t_s, &mut injector);
        let o1 = judge(&first, &cp.reference[0]);
        let second = follow_up(&mut est, &cp.follow, &mut Watchdog(budget));
        worst(o1, judge(&second, &cp.reference[1]))
    }));
    Injection {
        checkpoint: c,
        site,
        outcome: run.unwrap_or(Outcome::Crash),
    }
}

fn bits_of_config(est: &mut Est) -> u64 {
    let mut c = BitFlip::count();
    est.configuration_words(&mut c);
    c.seen
}

fn bits_of_state(est: &mut Est) -> u64 {
    let mut c = BitFlip::count();
    est.state_words(&mut c);
    c.seen
}

/// Counts per outcome.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq, Eq)]
pub struct Tally {
    /// Injections.
    pub injections: usize,
    /// Harmless.
    pub harmless: usize,
    /// Detected.
    pub detected: usize,
    /// Rejected (no output).
    pub rejected: usize,
    /// Escaped.
    pub escaped: usize,
    /// Crashed.
    pub crashed: usize,
}

impl Tally {
    /// Adds one outcome.
    pub fn add(&mut self, o: Outcome) {
        self.injections += 1;
        match o {
            Outcome::Harmless => self.harmless += 1,
            Outcome::Detected => self.detected += 1,
            Outcome::Rejected => self.rejected += 1,
            Outcome::Escaped => self.escaped += 1,
            Outcome::Crash => self.crashed += 1,
        }
    }

    /// A fraction of the injections.
    pub fn rate(&self, n: usize) -> f64 {
        if self.injections == 0 {
            0.0
        } else {
            n as f64 / self.injections as f64
        }
    }
}
