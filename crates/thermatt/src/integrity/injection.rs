//! The reusable part of the fault-injection harness (issue 11), `no_std` and heap-free, generic over f32/f64:
//! which bit to flip where, the [`Upset`] hooks that flip it, count evaluations and stand for a watchdog, how an
//! outcome is classified and the tally. The host campaign (`thermatt fault-inject`, std, f64) and the QEMU one
//! (`thermatt-qemu-faults`, f32 on the Cortex-M4F) are thin drivers around it: they only differ in how they run a
//! pass, keep checkpoints and report.
//!
//! One injection takes a *checkpoint* (a copy of the estimator just before an estimate at `t_s`, the samples that
//! follow it, and the flip-free [`Reference`] outputs), draws ([`Draw`]) a [`Site`] and a uniformly random bit
//! within it, and [`run`]s:
//!
//! * [`Site::Config`], [`Site::State`] — a configuration or state word ([`ConfigWords`], [`StateWords`]), flipped
//!   before the estimate;
//! * [`Site::Context`] — the epoch context, after it is built ([`Point::Context`]);
//! * [`Site::Aligned`] — the aligned fluxes and σ, after alignment ([`Point::Aligned`]);
//! * [`Site::Evaluation`] — one model evaluation's fluxes and Jacobian, at a uniformly random evaluation of the
//!   solve ([`Point::Evaluation`]);
//! * [`Site::BetweenRuns`] — the whole estimator between the two runs of a dual execution
//!   ([`Point::BetweenRuns`], only when it is on).
//!
//! Then the estimate runs, the follow-up samples are pushed and one more estimate follows (a flip in state may only
//! show later). The [`Outcome`], worst first: **crash** (a panic; only a std harness can observe one and survive),
//! **escaped** (an estimate returned as valid whose rotation differs from the flip-free one by more than
//! [`HARMLESS_DEG`], or whose determined-angle flags differ), **detected** (a seal, self-check, dual-execution or
//! watchdog error), **rejected** (another error where the flip-free estimate succeeded: no output, which is safe),
//! **harmless** (the same outputs within tolerance).

use super::{BitFlip, Visit, Visitor};
use crate::attitude::AttitudeError;
use crate::estimator::{Channel, Estimate, Estimator, EstimatorError, Point, Protection, Upset, WATCHDOG};
use crate::ihcp::Sample;
use nalgebra::RealField;
use rand_core::RngCore;

/// An output within this rotation (degrees) of the flip-free output is harmless: more than an order of magnitude
/// below the estimator's own error (sunlit p95 ≈ 3° on the case-2 pass, `docs/ESTIMATOR.md`), and far above the
/// rounding of the rotation angle itself (`2 atan2(|v|, |w|)`, ≈ 1e-5° in f32).
pub const HARMLESS_DEG: f64 = 0.1;

/// Samples per channel pushed between the injected estimate and the follow-up estimate.
pub const FOLLOW_UP_SAMPLES: usize = 10;

/// The watchdog: a solve running more than this many times the flip-free evaluations (plus
/// [`WATCHDOG_MARGIN`]) stands for the watchdog reset a corrupted iteration bound would cause on the MCU.
pub const WATCHDOG_FACTOR: usize = 20;

/// Added to the watchdog's budget (see [`WATCHDOG_FACTOR`]).
pub const WATCHDOG_MARGIN: usize = 1000;

/// The watchdog's evaluation budget for a checkpoint whose flip-free estimate took `evaluations` evaluations.
pub fn watchdog_budget(evaluations: usize) -> usize {
    WATCHDOG_FACTOR
        .saturating_mul(evaluations)
        .saturating_add(WATCHDOG_MARGIN)
}

/// The seed of injection `index` of a campaign seeded with `seed` (a Weyl-sequence mix, so that neighbouring
/// indices give unrelated streams and every injection can be replayed on its own).
pub fn injection_seed(seed: u64, index: u64) -> u64 {
    seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15)
}

/// Where a bit is flipped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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

/// Every site, in the order of [`Tallies`].
const SITES: [Site; 6] = [
    Site::Config,
    Site::State,
    Site::Context,
    Site::Aligned,
    Site::Evaluation,
    Site::BetweenRuns,
];

impl Site {
    /// The sites that exist under `protection` (between-runs only with dual execution).
    pub fn all(protection: Protection) -> &'static [Site] {
        if protection.dual_execution {
            &SITES
        } else {
            let (without, _) = SITES.split_at(SITES.len() - 1);
            without
        }
    }

    /// Its name (kebab-case).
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

    fn index(self) -> usize {
        match self {
            Site::Config => 0,
            Site::State => 1,
            Site::Context => 2,
            Site::Aligned => 3,
            Site::Evaluation => 4,
            Site::BetweenRuns => 5,
        }
    }
}

/// The outcome of one injection, mildest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Outcome {
    /// Same outputs within tolerance.
    Harmless,
    /// Another error where the flip-free estimate succeeded: no output.
    Rejected,
    /// A protection (seal, self-check, dual execution) or the watchdog reported it.
    Detected,
    /// A wrong estimate returned as valid.
    Escaped,
    /// A panic.
    Crash,
}

impl Outcome {
    /// The more severe of two outcomes.
    pub fn worst(self, other: Outcome) -> Outcome {
        self.max(other)
    }

    /// Its name (kebab-case).
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Harmless => "harmless",
            Outcome::Rejected => "rejected",
            Outcome::Detected => "detected",
            Outcome::Escaped => "escaped",
            Outcome::Crash => "crash",
        }
    }
}

/// Counts per outcome.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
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
        self.injections = self.injections.saturating_add(1);
        let n = match o {
            Outcome::Harmless => &mut self.harmless,
            Outcome::Detected => &mut self.detected,
            Outcome::Rejected => &mut self.rejected,
            Outcome::Escaped => &mut self.escaped,
            Outcome::Crash => &mut self.crashed,
        };
        *n = n.saturating_add(1);
    }

    /// `n` as a fraction of the injections (0 without injections).
    pub fn rate(&self, n: usize) -> f64 {
        if self.injections == 0 {
            0.0
        } else {
            n as f64 / self.injections as f64
        }
    }
}

/// The tally of a campaign: overall and per site.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Tallies {
    /// All injections.
    pub total: Tally,
    sites: [Tally; SITES.len()],
}

impl Tallies {
    /// Adds one injection's outcome at `site`.
    pub fn add(&mut self, site: Site, outcome: Outcome) {
        self.total.add(outcome);
        if let Some(t) = self.sites.get_mut(site.index()) {
            t.add(outcome);
        }
    }

    /// The tally of one site.
    pub fn site(&self, site: Site) -> Tally {
        self.sites.get(site.index()).copied().unwrap_or_default()
    }

    /// The per-site tallies of the sites that exist under `protection`, in [`Site::all`] order.
    pub fn sites(&self, protection: Protection) -> impl Iterator<Item = (Site, Tally)> + '_ {
        Site::all(protection).iter().map(|&s| (s, self.site(s)))
    }
}

/// What one injection does, drawn from its random stream.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Draw {
    /// The checkpoint.
    pub checkpoint: usize,
    /// The site.
    pub site: Site,
    /// Uniform in [0, 1): which bit among those at the site ([`bit_at`]).
    pub fraction: f64,
    /// The model evaluation to upset ([`Site::Evaluation`]), below the checkpoint's flip-free evaluations.
    pub evaluation: usize,
}

impl Draw {
    /// Draws an injection among `checkpoints` checkpoints (at least one is assumed; 0 is read as 1) and the sites
    /// of `protection`; `evaluations(c)` is checkpoint `c`'s flip-free evaluation count ([`Reference`]).
    ///
    /// The order of the draws (checkpoint, site, fraction, evaluation) is part of the campaign's definition:
    /// changing it changes every published figure.
    pub fn new<R: RngCore>(
        rng: &mut R,
        protection: Protection,
        checkpoints: usize,
        evaluations: impl Fn(usize) -> usize,
    ) -> Draw {
        let sites = Site::all(protection);
        let checkpoint = below(rng.next_u64(), checkpoints);
        let site = sites
            .get(below(rng.next_u64(), sites.len()))
            .copied()
            .unwrap_or(Site::Config);
        // 53 random bits: uniform in [0, 1) with every double's spacing.
        let fraction = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let evaluation = below(rng.next_u64(), evaluations(checkpoint));
        Draw {
            checkpoint,
            site,
            fraction,
            evaluation,
        }
    }
}

/// `x` reduced below `n` (0 is read as 1).
fn below(x: u64, n: usize) -> usize {
    let n = n.max(1) as u64;
    // The remainder is below n, which came from a usize.
    usize::try_from(x % n).unwrap_or(0)
}

/// The bit a uniform `fraction` in [0, 1) selects among `bits` bits; `None` if there are none.
pub fn bit_at(fraction: f64, bits: u64) -> Option<u64> {
    let last = bits.checked_sub(1)?;
    // A float-to-integer `as` saturates (NaN → 0), and `min` keeps a fraction of 1 (or more) on the last bit.
    Some(((fraction * bits as f64) as u64).min(last))
}

/// Flips the bit `fraction` selects among the flippable bits of `words`; whether one was flipped.
pub fn flip_fraction<W: Visit + ?Sized>(words: &mut W, fraction: f64) -> bool {
    let Some(target) = bit_at(fraction, BitFlip::bits_of(words)) else {
        return false;
    };
    let mut flip = BitFlip::at(target);
    words.visit(&mut flip);
    flip.flipped
}

/// An estimator's configuration words ([`Estimator::configuration_words`]) as a [`Visit`] value.
pub struct ConfigWords<'a, E>(pub &'a mut E);

/// An estimator's state words ([`Estimator::state_words`]) as a [`Visit`] value.
pub struct StateWords<'a, E>(pub &'a mut E);

impl<T, R, const Q: usize, C> Visit for ConfigWords<'_, Estimator<T, R, Q, C>>
where
    T: RealField + Copy,
    C: AsRef<[Option<Channel<T>>]> + AsMut<[Option<Channel<T>>]>,
{
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        self.0.configuration_words(v);
    }
}

impl<T, R, const Q: usize, C> Visit for StateWords<'_, Estimator<T, R, Q, C>>
where
    T: RealField + Copy,
    C: AsRef<[Option<Channel<T>>]> + AsMut<[Option<Channel<T>>]>,
{
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        self.0.state_words(v);
    }
}

/// Counts model evaluations (to draw the evaluation to upset).
#[derive(Debug, Clone, Copy, Default)]
pub struct Counter {
    /// Evaluations of the solve(s) seen so far.
    pub evaluations: usize,
}

impl Upset for Counter {
    fn at<W: Visit + ?Sized>(&mut self, point: Point, _words: &mut W) {
        if let Point::Evaluation(n) = point {
            self.evaluations = self.evaluations.max(n.saturating_add(1));
        }
    }
}

/// Flips one bit at the [`Point`] of its site (context, aligned, one evaluation or between runs), with a
/// watchdog. Configuration and state sites are flipped before the estimate instead ([`run`]).
#[derive(Debug, Clone, Copy)]
pub struct Injector {
    site: Site,
    fraction: f64,
    evaluation: usize,
    budget: usize,
    done: bool,
}

impl Injector {
    /// The injector of `draw`, with a watchdog of `budget` evaluations per solve.
    pub fn new(draw: &Draw, budget: usize) -> Self {
        Injector {
            site: draw.site,
            fraction: draw.fraction,
            evaluation: draw.evaluation,
            budget,
            done: false,
        }
    }

    /// Whether it has flipped.
    pub fn done(&self) -> bool {
        self.done
    }
}

impl Upset for Injector {
    fn at<W: Visit + ?Sized>(&mut self, point: Point, words: &mut W) {
        if self.done {
            return;
        }
        let hit = match (self.site, point) {
            (Site::Context, Point::Context)
            | (Site::Aligned, Point::Aligned)
            | (Site::BetweenRuns, Point::BetweenRuns) => true,
            (Site::Evaluation, Point::Evaluation(n)) => n == self.evaluation,
            _ => false,
        };
        // A point without flippable bits leaves the flip for the next point of the site (the second run's).
        if hit && flip_fraction(words, self.fraction) {
            self.done = true;
        }
    }

    fn evaluation_budget(&self) -> Option<usize> {
        Some(self.budget)
    }
}

/// A watchdog without injection (the follow-up estimate).
#[derive(Debug, Clone, Copy)]
pub struct Watchdog(pub usize);

impl Upset for Watchdog {
    fn at<W: Visit + ?Sized>(&mut self, _point: Point, _words: &mut W) {}

    fn evaluation_budget(&self) -> Option<usize> {
        Some(self.0)
    }
}

/// Whether `e` is a protection's (or the watchdog's) report.
pub fn is_protection_error(e: &EstimatorError) -> bool {
    matches!(
        e,
        EstimatorError::ConfigurationCorrupted { .. }
            | EstimatorError::StateCorrupted { .. }
            | EstimatorError::SelfCheckFailed { .. }
            | EstimatorError::DualMismatch { .. }
    ) || matches!(e, EstimatorError::Attitude(AttitudeError::Model { what }) if *what == WATCHDOG)
}

/// Classifies one estimate against the flip-free one.
pub fn judge<T: RealField + Copy>(
    got: &Result<Estimate<T>, EstimatorError>,
    reference: &Result<Estimate<T>, EstimatorError>,
) -> Outcome {
    match (got, reference) {
        (Err(e), _) if is_protection_error(e) => Outcome::Detected,
        (Err(_), Ok(_)) => Outcome::Rejected,
        (Err(_), Err(_)) => Outcome::Harmless,
        (Ok(_), Err(_)) => Outcome::Escaped,
        (Ok(a), Ok(b)) => {
            let angle: f64 = a
                .attitude
                .rotation_angle_to(&b.attitude)
                .to_subset()
                .unwrap_or(f64::NAN);
            // NaN fails the comparison: an escape.
            if angle.to_degrees() <= HARMLESS_DEG && a.determined == b.determined {
                Outcome::Harmless
            } else {
                Outcome::Escaped
            }
        }
    }
}

/// Pushes the follow-up samples (channel, sample) in order and estimates once more at the aligned time, with
/// `upset`.
pub fn follow_up<T, R, const Q: usize, C, U>(
    est: &mut Estimator<T, R, Q, C>,
    samples: &[(usize, Sample<T>)],
    upset: &mut U,
) -> Result<Estimate<T>, EstimatorError>
where
    T: RealField + Copy,
    R: RngCore + Clone,
    C: AsRef<[Option<Channel<T>>]> + AsMut<[Option<Channel<T>>]>,
    U: Upset,
{
    for &(m, s) in samples {
        est.push(m, s)?;
    }
    let t = est.aligned_time().ok_or(EstimatorError::NoEstimates)?;
    est.estimate_with_upset(t, upset)
}

/// A checkpoint's flip-free outputs: the estimate, the follow-up estimate, and the evaluations of the first.
#[derive(Debug, Clone, Copy)]
pub struct Reference<T> {
    /// The estimate at the checkpoint.
    pub first: Result<Estimate<T>, EstimatorError>,
    /// The follow-up estimate.
    pub second: Result<Estimate<T>, EstimatorError>,
    /// Model evaluations of the first estimate (at least 1).
    pub evaluations: usize,
}

impl<T: RealField + Copy> Reference<T> {
    /// Runs the checkpoint flip-free: `est` is a copy of the checkpoint's estimator (it is consumed by the run),
    /// `t_s` the estimate time, `follow` the follow-up samples.
    pub fn measure<R, const Q: usize, C>(
        est: &mut Estimator<T, R, Q, C>,
        t_s: f64,
        follow: &[(usize, Sample<T>)],
    ) -> Self
    where
        R: RngCore + Clone,
        C: AsRef<[Option<Channel<T>>]> + AsMut<[Option<Channel<T>>]>,
    {
        let mut probe = Counter::default();
        let first = est.estimate_with_upset(t_s, &mut probe);
        let second = follow_up(est, follow, &mut Counter::default());
        Reference {
            first,
            second,
            evaluations: probe.evaluations.max(1),
        }
    }
}

/// Runs one injection: `est` is a fresh copy of the checkpoint's estimator (it is consumed), `t_s` its estimate
/// time, `follow` its follow-up samples and `reference` its flip-free outputs. The watchdog allows
/// [`watchdog_budget`] of the reference's evaluations per solve.
pub fn run<T, R, const Q: usize, C>(
    est: &mut Estimator<T, R, Q, C>,
    t_s: f64,
    follow: &[(usize, Sample<T>)],
    reference: &Reference<T>,
    draw: &Draw,
) -> Outcome
where
    T: RealField + Copy,
    R: RngCore + Clone,
    C: AsRef<[Option<Channel<T>>]> + AsMut<[Option<Channel<T>>]>,
{
    let budget = watchdog_budget(reference.evaluations);
    match draw.site {
        Site::Config => {
            flip_fraction(&mut ConfigWords(&mut *est), draw.fraction);
        }
        Site::State => {
            flip_fraction(&mut StateWords(&mut *est), draw.fraction);
        }
        _ => {}
    }
    let mut injector = Injector::new(draw, budget);
    let first = est.estimate_with_upset(t_s, &mut injector);
    let o1 = judge(&first, &reference.first);
    let second = follow_up(est, follow, &mut Watchdog(budget));
    o1.worst(judge(&second, &reference.second))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outcomes_rank_worst_first() {
        assert_eq!(Outcome::Harmless.worst(Outcome::Rejected), Outcome::Rejected);
        assert_eq!(Outcome::Detected.worst(Outcome::Rejected), Outcome::Detected);
        assert_eq!(Outcome::Detected.worst(Outcome::Escaped), Outcome::Escaped);
        assert_eq!(Outcome::Crash.worst(Outcome::Escaped), Outcome::Crash);
    }

    #[test]
    fn bit_at_covers_every_bit_and_no_more() {
        assert_eq!(bit_at(0.5, 0), None);
        assert_eq!(bit_at(0.0, 64), Some(0));
        assert_eq!(bit_at(0.999_999_999, 64), Some(63));
        assert_eq!(bit_at(1.0, 64), Some(63));
        assert_eq!(bit_at(f64::NAN, 64), Some(0));
        assert_eq!(bit_at(0.5, 64), Some(32));
    }

    #[test]
    fn flip_fraction_flips_one_bit_of_a_slice() {
        let mut x = [1.0_f64, 2.0];
        assert!(flip_fraction(&mut crate::estimator::Reals(&mut x), 0.75));
        // Bit 96 of 128: bit 32 of the second double.
        assert_eq!(x[0], 1.0);
        assert_eq!(x[1].to_bits(), 2.0_f64.to_bits() ^ (1 << 32));
    }

    #[test]
    fn tallies_count_per_site() {
        let mut t = Tallies::default();
        t.add(Site::Config, Outcome::Detected);
        t.add(Site::Evaluation, Outcome::Escaped);
        t.add(Site::Evaluation, Outcome::Harmless);
        assert_eq!(t.total.injections, 3);
        assert_eq!(t.site(Site::Config).detected, 1);
        assert_eq!(t.site(Site::Evaluation).escaped, 1);
        assert_eq!(t.sites(Protection::STANDARD).count(), 5);
        assert_eq!(t.sites(Protection::FULL).count(), 6);
        assert!((t.total.rate(t.total.escaped) - 1.0 / 3.0).abs() < 1e-15);
    }
}
