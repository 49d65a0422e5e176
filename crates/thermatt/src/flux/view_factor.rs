//! The planet-to-plate view factor φ₁ (1.73) and the dissertation's auxiliary functions f₂(θ₀), f₃(θ₀) (1.70),
//! (1.72) and f₃*(θ₀, ψ_n) (1.71).
//!
//! φ₁ is written as a function of c = cos ψ_n, where ψ_n is the angle between the plate normal and nadir
//! (1.58). Its derivative dφ₁/dc, derived by hand from (1.73) (see `docs/FLUX.md`), is
//!
//! ```text
//! dφ₁/dc = (sin²θ₀/π) [π/2 + asin(cot θ₀ cot ψ_n)] + cos ψ_n cos θ₀ √(sin²θ₀ − cos²ψ_n) / (π sin²ψ_n)
//! ```
//!
//! in the partial-visibility range and sin²θ₀ / 0 in the full / no visibility ranges. It is continuous at both
//! range boundaries, so φ₁ is C¹ in the normal.

use nalgebra::{convert, RealField};

/// Below this sin θ₀ the closed forms (1.70), (1.72) lose digits to cancellation; their Taylor series are used.
const SERIES_BELOW_SIN_THETA0: f64 = 0.05;

/// f₂(θ₀) (1.70) for sin θ₀ = `sin_t0` and cos θ₀ = `cos_t0` (both given, so that cos θ₀ near the surface is
/// as accurate as the caller could compute it).
///
/// f₂(θ₀) = ¼ [1 + sin²θ₀ + 2 sin³θ₀ + cos⁴θ₀/(2 sin θ₀) · ln((1 − sin θ₀)/(1 + sin θ₀))].
/// The logarithm is written as 2 ln(cos θ₀/(1 + sin θ₀)), which is exact and finite up to the surface.
pub fn f2(sin_t0: f64, cos_t0: f64) -> f64 {
    let s = sin_t0;
    if s < SERIES_BELOW_SIN_THETA0 {
        // 2s²/3 + s³/2 − 2s⁴/15 − 2s⁶/105 − 2s⁸/315 − 2s¹⁰/693 − 2s¹²/1287 + O(s¹⁴)
        let s2 = s * s;
        let even = s2
            * s2
            * (-2.0 / 15.0 + s2 * (-2.0 / 105.0 + s2 * (-2.0 / 315.0 + s2 * (-2.0 / 693.0 + s2 * (-2.0 / 1287.0)))));
        return 2.0 * s2 / 3.0 + s2 * s / 2.0 + even;
    }
    let c4 = cos_t0 * cos_t0 * cos_t0 * cos_t0;
    // c⁴ ln c → 0 at the surface (c → 0).
    let log_term = if cos_t0 > 0.0 {
        c4 / s * libm::log(cos_t0 / (1.0 + s))
    } else {
        0.0
    };
    0.25 * (1.0 + s * s + 2.0 * s * s * s + log_term)
}

/// f₂(θ₀)/sin²θ₀ (the factor of (1.69)), without the 0/0 that f₂/sin²θ₀ would give when sin²θ₀ underflows.
pub fn f2_over_sin2(sin_t0: f64, cos_t0: f64) -> f64 {
    let s = sin_t0;
    if s < SERIES_BELOW_SIN_THETA0 {
        // 2/3 + s/2 − 2s²/15 − 2s⁴/105 − 2s⁶/315 − 2s⁸/693 − 2s¹⁰/1287 + O(s¹²)
        let s2 = s * s;
        return 2.0 / 3.0
            + s / 2.0
            + s2 * (-2.0 / 15.0
                + s2 * (-2.0 / 105.0 + s2 * (-2.0 / 315.0 + s2 * (-2.0 / 693.0 + s2 * (-2.0 / 1287.0)))));
    }
    f2(s, cos_t0) / (s * s)
}

/// f₃(θ₀) (1.72):
/// f₃ = cos²θ₀ (3 + sin²θ₀)/(16 sin θ₀) · ln((1 + sin θ₀)/(1 − sin θ₀)) − (1 − sin θ₀)(3 + 3 sin θ₀ + 2 sin²θ₀)/8.
pub fn f3(sin_t0: f64, cos_t0: f64) -> f64 {
    let s = sin_t0;
    if s < SERIES_BELOW_SIN_THETA0 {
        // s³/4 − 2s⁴/15 − 4s⁶/105 − 2s⁸/105 − 8s¹⁰/693 − 10s¹²/1287 + O(s¹⁴)
        let s2 = s * s;
        let even = s2
            * s2
            * (-2.0 / 15.0 + s2 * (-4.0 / 105.0 + s2 * (-2.0 / 105.0 + s2 * (-8.0 / 693.0 + s2 * (-10.0 / 1287.0)))));
        return s2 * s / 4.0 + even;
    }
    let c2 = cos_t0 * cos_t0;
    // ln((1 + s)/(1 − s)) = −2 ln(cos θ₀/(1 + s)); c² ln c → 0 at the surface.
    let log_term = if cos_t0 > 0.0 {
        c2 * (3.0 + s * s) / (16.0 * s) * (-2.0 * libm::log(cos_t0 / (1.0 + s)))
    } else {
        0.0
    };
    // 1 − sin θ₀ = cos²θ₀/(1 + sin θ₀), without cancellation.
    let one_minus_s = c2 / (1.0 + s);
    log_term - one_minus_s * (3.0 + 3.0 * s + 2.0 * s * s) / 8.0
}

/// Which range of (1.73) a normal falls in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Visibility {
    /// ψ_n ≤ π/2 − θ₀: the whole visible cap is in front of the plate.
    Full,
    /// π/2 − θ₀ < ψ_n < π/2 + θ₀: the plate's horizon cuts the cap.
    Partial,
    /// ψ_n ≥ π/2 + θ₀: the planet is behind the plate.
    None,
}

/// The view factor φ₁ (1.73) and its derivative dφ₁/d(cos ψ_n).
///
/// `cos_psi` = cos ψ_n = −N·r̂ (1.58); `sin_t0`, `cos_t0` = sin θ₀, cos θ₀ (1.52–1.54). The value is clamped at
/// ≥ 0 (the partial-range expression can round a hair below 0 at its outer end).
pub fn phi1<T: RealField + Copy>(cos_psi: T, sin_t0: T, cos_t0: T) -> (T, T, Visibility) {
    let zero = T::zero();
    let one = T::one();
    let pi = T::pi();
    let c = cos_psi.clamp(-one, one);
    let st2 = sin_t0 * sin_t0;
    if c >= sin_t0 {
        // φ₁ = cos ψ_n sin²θ₀
        return (c * st2, st2, Visibility::Full);
    }
    if c <= -sin_t0 {
        return (zero, zero, Visibility::None);
    }
    // Partial range: sin ψ_n ≥ cos θ₀ > 0 here, w = √(sin²θ₀ − cos²ψ_n) > 0.
    let s_psi = (one - c * c).max(zero).sqrt();
    let w = (st2 - c * c).max(zero).sqrt();
    if !(s_psi > zero) {
        // Only reachable when θ₀ rounds to π/2 (radius at the reflecting surface): the cap is a half-space.
        return (c.max(zero) * st2, st2, Visibility::Partial);
    }
    let s_psi2 = s_psi * s_psi;
    // u = cot θ₀ cot ψ_n = cos θ₀ cos ψ_n/(sin θ₀ sin ψ_n) ∈ [−1, 1]
    let u = (cos_t0 * c / (sin_t0 * s_psi)).clamp(-one, one);
    let bracket = T::frac_pi_2() + u.asin();
    // asin(√(sin²θ₀ − cos²ψ_n)/sin ψ_n)
    let v = (w / s_psi).clamp(-one, one);
    let phi = (c * st2 / pi) * bracket + v.asin() / pi - cos_t0 * w / pi;
    let dphi = st2 / pi * bracket + c * cos_t0 * w / (pi * s_psi2);
    (phi.max(zero), dphi, Visibility::Partial)
}

/// f₃*(θ₀, ψ_n) (1.71) and its derivative d f₃*/d(cos ψ_n).
///
/// f₃* = f₃ for ψ_n ≤ π/2 − θ₀, f₃ (θ₀ + π/2 − ψ_n)/(2θ₀) in the partial range, and 0 beyond π/2 + θ₀ (the
/// plate does not see the planet; the printed formula would go negative there). `f3v` = f₃(θ₀), `theta0` = θ₀.
pub fn f3_star<T: RealField + Copy>(cos_psi: T, sin_t0: T, theta0: T, f3v: T) -> (T, T) {
    let zero = T::zero();
    let one = T::one();
    let c = cos_psi.clamp(-one, one);
    if c >= sin_t0 {
        return (f3v, zero);
    }
    if c <= -sin_t0 || !(theta0 > zero) {
        return (zero, zero);
    }
    let psi = c.acos();
    let two_t0 = theta0 + theta0;
    let value = f3v * (theta0 + T::frac_pi_2() - psi) / two_t0;
    // dψ_n/dc = −1/sin ψ_n; sin ψ_n ≥ cos θ₀ in this range. The floor only guards θ₀ → π/2.
    let s_psi = (one - c * c).max(zero).sqrt().max(convert(1e-6));
    (value.max(zero), f3v / (two_t0 * s_psi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_and_closed_forms_agree_at_the_switch() {
        // Just above the switch the closed forms are accurate to ~1e-16/s² relative; the series' truncation is
        // O(s¹²) relative. Both are far below 1e-10 at s = 0.05.
        let s = SERIES_BELOW_SIN_THETA0;
        let c = (1.0 - s * s).sqrt();
        let (a2, a3) = (f2(s * (1.0 - 1e-12), c), f3(s * (1.0 - 1e-12), c));
        let (b2, b3) = (f2(s, c), f3(s, c));
        assert!(((a2 - b2) / b2).abs() < 1e-9, "{a2} {b2}");
        assert!(((a3 - b3) / b3).abs() < 1e-9, "{a3} {b3}");
    }

    #[test]
    fn f2_over_sin2_never_divides_by_zero() {
        assert!((f2_over_sin2(1e-200, 1.0) - 2.0 / 3.0).abs() < 1e-15);
        assert!(f2_over_sin2(0.0, 1.0).is_finite());
        let s = 0.3f64;
        let c = (1.0 - s * s).sqrt();
        assert!((f2_over_sin2(s, c) - f2(s, c) / (s * s)).abs() < 1e-15);
    }

    #[test]
    fn f2_limits() {
        // Far away, a nadir plate sees a full-phase Lambert sphere: f₂ → (2/3) sin²θ₀ (phase integral of a
        // Lambert sphere); at the surface f₂ → 1 (the whole sky is a cos-weighted lit hemisphere).
        let s = 1e-4;
        assert!((f2(s, (1.0 - s * s).sqrt()) / (s * s) - 2.0 / 3.0).abs() < 1e-3);
        assert!((f2(1.0, 0.0) - 1.0).abs() < 1e-15);
        assert!(f3(1.0, 0.0).abs() < 1e-15);
    }

    #[test]
    fn phi1_is_continuous_and_c1_at_the_range_boundaries() {
        for &st in &[0.1f64, 0.5, 0.9, 0.99] {
            let ct = (1.0 - st * st).sqrt();
            for &edge in &[st, -st] {
                let (lo, dlo, _) = phi1(edge - 1e-9, st, ct);
                let (hi, dhi, _) = phi1(edge + 1e-9, st, ct);
                assert!((lo - hi).abs() < 1e-8, "value jump at {edge}: {lo} {hi}");
                // The derivative's own slope near the boundary is O(1/√δ) (the √ in w), so over δ = 1e-9
                // the two one-sided values may differ by ~1e-4.
                assert!((dlo - dhi).abs() < 1e-3, "slope jump at {edge}: {dlo} {dhi}");
            }
        }
    }

    #[test]
    fn phi1_at_edge_on_plate_is_known_closed_form() {
        // ψ_n = π/2 (plate normal horizontal): cos ψ_n = 0 leaves (1/π)[asin(sin θ₀) − cos θ₀ sin θ₀]
        // = (θ₀ − sin θ₀ cos θ₀)/π, the catalogued factor of a plate perpendicular to the local horizontal (the
        // brute-force test in flux::tests covers this ψ_n too).
        for &st in &[0.2f64, 0.7, 0.95] {
            let ct = (1.0 - st * st).sqrt();
            let t0 = st.asin();
            let (p, _, vis) = phi1(0.0, st, ct);
            assert_eq!(vis, Visibility::Partial);
            assert!((p - (t0 - st * ct) / core::f64::consts::PI).abs() < 1e-15);
        }
    }
}
