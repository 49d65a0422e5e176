//! Shared pieces of the fuzz targets: the invariants every target asserts (an assertion failure is a crash that
//! libFuzzer records), and helpers that turn fuzzer bytes into bounded inputs.
//!
//! The invariants (issue 11): no panic; no NaN or ±inf in any output marked valid (every field of an `Ok` result,
//! every field of a status-OK C result); iteration counts within the configured bounds.

use thermatt::attitude::{RestartConfig, Solution, MAX_CANDIDATES};
use thermatt::nalgebra::RealField;

/// Panics with `what` unless `x` is finite.
#[track_caller]
pub fn finite(x: f64, what: &str) {
    assert!(x.is_finite(), "{what} = {x} in an output marked valid");
}

/// `T` → f64 for the checks.
pub fn f64_of<T: RealField + Copy>(x: T) -> f64 {
    x.to_subset().unwrap_or(f64::NAN)
}

/// Panics unless every field of an `Ok` attitude solution is finite and its counts respect the bounds: the best
/// descent ran at most `max_iterations`, the total at most `max_iterations` per descent, at most `max_descents`
/// descents, and at most [`MAX_CANDIDATES`] candidates.
#[track_caller]
pub fn check_solution<T: RealField + Copy>(s: &Solution<T>, cfg: &RestartConfig<T>, max_descents: usize) {
    let max_it = cfg.descent.max_iterations;
    for (v, what) in [
        (s.attitude.pitch, "pitch"),
        (s.attitude.yaw, "yaw"),
        (s.attitude.roll, "roll"),
        (s.cost, "cost"),
        (s.quaternion.w, "q.w"),
        (s.quaternion.i, "q.x"),
        (s.quaternion.j, "q.y"),
        (s.quaternion.k, "q.z"),
        (s.best_descent.cost, "best descent cost"),
        (s.best_descent.gradient_norm, "best descent |grad|"),
    ] {
        finite(f64_of(v), what);
    }
    assert!(f64_of(s.cost) >= 0.0, "negative cost {}", f64_of(s.cost));
    assert!(
        s.attitude.is_reduced(),
        "attitude not in the definition ranges: {:?}",
        s.attitude
    );
    assert!(
        s.best_descent.iterations <= max_it,
        "best descent ran {} iterations > {max_it}",
        s.best_descent.iterations
    );
    assert!(
        s.restarts <= max_descents,
        "{} descents > bound {max_descents}",
        s.restarts
    );
    assert!(
        s.iterations <= s.restarts.saturating_mul(max_it),
        "{} iterations over {} descents > {max_it} each",
        s.iterations,
        s.restarts
    );
    assert!(s.candidate_count <= MAX_CANDIDATES);
    for c in s.candidates.iter().take(s.candidate_count) {
        let c = c.as_ref().expect("candidate_count counts valid entries");
        for v in [c.attitude.pitch, c.attitude.yaw, c.attitude.roll, c.cost] {
            finite(f64_of(v), "candidate");
        }
    }
}

/// A float from fuzzer bytes with the specials made likely: one selector byte picks NaN, ±inf, ±0, huge,
/// subnormal or "use the raw f64 bits"; `scale` maps a bounded draw to a physically meaningful range otherwise.
#[derive(Debug, Clone, Copy, arbitrary::Arbitrary)]
pub struct Num {
    kind: u8,
    raw: f64,
    unit: u16,
}

impl Num {
    /// The value: specials for some selectors, otherwise `lo + (hi − lo) · unit` or the raw bits.
    pub fn get(self, lo: f64, hi: f64) -> f64 {
        match self.kind % 16 {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => 0.0,
            4 => -0.0,
            5 => f64::MAX,
            6 => -f64::MAX,
            7 => f64::MIN_POSITIVE / 4.0,
            8 => self.raw,
            _ => lo + (hi - lo) * (f64::from(self.unit) / f64::from(u16::MAX)),
        }
    }
}
