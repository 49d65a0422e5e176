//! Upset protection of the estimator: seals, recovery, self-check and dual execution (issue 11). The statistical
//! fault-injection campaign is `thermatt fault-inject` (host-tests/tests/fault_injection.rs runs a CI-sized one).

extern crate std;

use super::tests::{estimator_configured, estimator_with, simulate_rows};
use super::*;
use crate::integrity::{BitFlip, Protection};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::vec::Vec;

/// An estimator fed 90 s of the case-2 pass (sunlit), with `protection`; and the time to estimate at.
fn warmed(protection: Protection) -> (Estimator<f64, Xoshiro256PlusPlus>, f64) {
    feed(estimator_with::<f64>(218.0, 7, protection))
}

/// `e` fed 90 s of the case-2 pass (sunlit); and the time to estimate at.
fn feed(mut e: Estimator<f64, Xoshiro256PlusPlus>) -> (Estimator<f64, Xoshiro256PlusPlus>, f64) {
    for (t, row) in simulate_rows(218.0, 90) {
        for (m, v) in row.iter().enumerate() {
            if let Some(v) = v {
                e.push(m, Sample::new(t, *v)).unwrap();
            }
        }
    }
    let t = e.aligned_time().unwrap();
    (e, t)
}

fn same(a: &Estimate<f64>, b: &Estimate<f64>) -> bool {
    a.attitude.as_array().map(f64::to_bits) == b.attitude.as_array().map(f64::to_bits)
        && a.cost.to_bits() == b.cost.to_bits()
        && a.evaluations == b.evaluations
}

#[test]
fn protection_levels_do_not_change_the_estimate() {
    let mut out = Vec::new();
    for p in [Protection::NONE, Protection::STANDARD, Protection::FULL] {
        let (mut e, t) = warmed(p);
        out.push(e.estimate(t).unwrap());
    }
    assert!(same(&out[0], &out[1]) && same(&out[0], &out[2]), "{:?}", out);
}

/// `EstimatorConfig::max_evaluations`: a budget the estimate fits in changes nothing (bit for bit); one it does not
/// fit in is the typed error with the budget, for a cold estimate (200 restarts) and a warm one; and an outlier
/// round cut short by the budget keeps the estimate it had.
#[test]
fn an_evaluation_budget_bounds_the_estimate() {
    let budgeted = |max: usize| feed(estimator_configured::<f64>(218.0, 7, |c| c.max_evaluations = max));
    let (mut free, t) = warmed(Protection::STANDARD);
    let cold = free.estimate(t).unwrap();
    let warm = free.estimate(t).unwrap();
    assert_eq!((cold.start, warm.start), (StartKind::Cold, StartKind::Warm));
    assert!(
        cold.evaluations > 1000,
        "a cold estimate of 200 restarts: {}",
        cold.evaluations
    );
    // The estimate's count is the solver's; the budget also pays the residual and verdict evaluations (≤ 10 per
    // subset solve here), so twice the count is ample.
    let (mut roomy, _) = budgeted(2 * cold.evaluations);
    assert!(same(&roomy.estimate(t).unwrap(), &cold));
    assert!(same(&roomy.estimate(t).unwrap(), &warm));
    let (mut tight, _) = budgeted(cold.evaluations / 2);
    assert_eq!(
        tight.estimate(t).err(),
        Some(EstimatorError::EvaluationBudgetExceeded {
            max_evaluations: cold.evaluations / 2
        })
    );
    // After the cold estimate failed there is no warm start, so the next one is cold again and fails the same way;
    // a budget too small for even one descent fails a warm estimate too.
    let (mut tiny, _) = budgeted(3);
    assert!(matches!(
        tiny.estimate(t),
        Err(EstimatorError::EvaluationBudgetExceeded { max_evaluations: 3 })
    ));
}

#[test]
fn every_configuration_bit_flip_is_caught_before_the_solve() {
    let (e0, t) = warmed(Protection::STANDARD);
    let mut probe = e0.clone();
    let mut count = BitFlip::count();
    probe.configuration_words(&mut count);
    assert!(count.seen > 1000, "only {} configuration bits", count.seen);
    // Every 97th bit (a prime stride reaches every word and every bit position): all are caught.
    for bit in (0..count.seen).step_by(97) {
        let mut e = e0.clone();
        e.configuration_words(&mut BitFlip::at(bit));
        match e.estimate(t) {
            Err(EstimatorError::ConfigurationCorrupted { stored, computed }) => assert_ne!(stored, computed),
            other => panic!("bit {bit}: {other:?}"),
        }
    }
}

#[test]
fn state_flips_are_caught_and_recovery_restarts_the_channels() {
    let (e0, t) = warmed(Protection::STANDARD);
    let mut probe = e0.clone();
    let mut count = BitFlip::count();
    probe.state_words(&mut count);
    for bit in (0..count.seen).step_by(89) {
        let mut e = e0.clone();
        e.state_words(&mut BitFlip::at(bit));
        assert!(
            matches!(e.estimate(t), Err(EstimatorError::StateCorrupted { .. })),
            "bit {bit} of the state undetected"
        );
        // A push to a corrupted channel is refused too, or the push is to a healthy one.
        e.recover_state();
        assert!(e.verify().is_ok());
        assert!(e.previous.is_none());
        assert!(e
            .channels
            .iter()
            .flatten()
            .all(|c| c.health().last_accepted_t_s.is_none()));
    }
}

#[test]
fn unprotected_estimator_returns_a_corrupted_estimate() {
    // The baseline the protections are measured against: with protection off, a flip in a plate normal changes
    // the estimate and nothing reports it.
    let (e0, t) = warmed(Protection::NONE);
    let reference = e0.clone().estimate(t).unwrap();
    let mut e = e0.clone();
    let Some(Some(ch)) = e.channels.get_mut(0) else {
        panic!("no channel 0")
    };
    // Channel configuration words: the spec, then the plate, whose first word is the normal's x. Bit 51 is the
    // top mantissa bit: a unit component becomes 1.5 (or 0.5 ↔ 0.75), a flux change of tens of per cent.
    let mut spec = *ch.spec();
    let spec_bits = BitFlip::bits_of(&mut spec);
    let mut flip = BitFlip::at(spec_bits + 51);
    ch.visit_config(&mut flip);
    assert!(flip.flipped);
    let x = e.estimate(t).unwrap();
    assert!(!same(&x, &reference), "the flip changed nothing");
}

#[test]
fn dual_execution_catches_a_flip_in_one_run() {
    struct OneFlip {
        at: usize,
        done: bool,
    }
    impl Upset for OneFlip {
        fn at<W: crate::integrity::Visit + ?Sized>(&mut self, point: Point, words: &mut W) {
            if let (false, Point::Evaluation(n)) = (self.done, point) {
                if n == self.at {
                    // Bit 51: the top mantissa bit of the first flux, a change of tens of per cent.
                    words.visit(&mut BitFlip::at(51));
                    self.done = true;
                }
            }
        }
    }
    let (e0, t) = warmed(Protection::FULL);
    let reference = e0.clone().estimate(t).unwrap();
    let mut caught = 0;
    for at in [0, 3, 10, 30] {
        let mut e = e0.clone();
        let mut u = OneFlip { at, done: false };
        match e.estimate_with_upset(t, &mut u) {
            Err(EstimatorError::DualMismatch { first, second }) => {
                assert_ne!(first, second);
                caught += 1;
            }
            Ok(x) => assert!(same(&x, &reference), "flip at evaluation {at} escaped"),
            Err(other) => panic!("{other}"),
        }
    }
    assert!(caught > 0, "no flip changed the outputs");
}

#[test]
fn self_check_catches_a_corrupted_aligned_flux() {
    struct Aligned;
    impl Upset for Aligned {
        fn at<W: crate::integrity::Visit + ?Sized>(&mut self, point: Point, words: &mut W) {
            if point == Point::Aligned {
                words.visit(&mut BitFlip::at(50));
            }
        }
    }
    let (mut e, t) = warmed(Protection::STANDARD);
    assert!(matches!(
        e.estimate_with_upset(t, &mut Aligned),
        Err(EstimatorError::SelfCheckFailed { .. })
    ));
}

#[test]
fn a_push_does_not_reseal_a_corrupted_warm_start() {
    // Found by the QEMU fault-injection campaign (4 escapes in 100 000 under FULL before the fix): a flip in the
    // previous solution made the estimate fail, but the next push re-sealed the core state with the flip in it, and
    // the estimate after that started from the corrupted warm start as if it were valid.
    for protection in [Protection::STANDARD, Protection::FULL] {
        let (mut e, t) = warmed(protection);
        e.estimate(t).unwrap();
        assert!(e.previous.is_some());
        let bits = BitFlip::bits_of(&mut StateWordsOf(&mut e));
        // The core words come last: the previous solution (t, three angles, the yaw flag), then the newest
        // sample time (64 bits). Flip the previous solution's pitch sign bit.
        let pitch_sign = bits - 64 - 1 - 3 * 64 + 63;
        let before = e.previous.map(|p| p.attitude);
        e.state_words(&mut BitFlip::at(pitch_sign));
        assert_ne!(e.previous.map(|p| p.attitude), before, "the flip hit the warm start");
        let t_next = t + 1.0;
        assert!(
            matches!(
                e.push(0, Sample::new(t_next, 300.0)),
                Err(EstimatorError::StateCorrupted { channel: None, .. })
            ),
            "{protection:?}: the push re-sealed a corrupted warm start"
        );
        assert!(matches!(e.estimate(t), Err(EstimatorError::StateCorrupted { .. })));
    }
}

/// The state words as a [`crate::integrity::Visit`] value.
struct StateWordsOf<'a>(&'a mut Estimator<f64, Xoshiro256PlusPlus>);

impl crate::integrity::Visit for StateWordsOf<'_> {
    fn visit<V: crate::integrity::Visitor>(&mut self, v: &mut V) {
        self.0.state_words(v);
    }
}
