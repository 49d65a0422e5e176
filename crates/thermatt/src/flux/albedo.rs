//! Planet-reflected sunlight (§1.4.2): the dissertation's diffuse coefficient φ₂ (1.68–1.72) and its specular
//! model (1.74–1.78).
//!
//! ## Diffuse φ₂ as a function of the normal
//!
//! In the orbital frame the radial unit vector is r̂ = (0, 1, 0). With N = (n₁, n₂, n₃) and S = (s₁, s₂, s₃):
//!
//! * cos ψ_n = −n₂ (1.58), cos γ_S = s₂ (1.61);
//! * sin ψ_n sin γ_S cos δ_S = N_Nr · N_Sr = (N × r̂)·(S × r̂) = n₁s₁ + n₃s₃ (1.64, 1.67).
//!
//! The last product is linear in N and needs no δ_S, so the ψ_n = 0 (δ_S undefined) and γ_S = 0 cases need no
//! special handling: the printed rule "δ_S := 0 at ψ_n = 0" multiplies sin ψ_n = 0 anyway. Then
//!
//! ```text
//! φ₂ = (f₂(θ₀)/sin²θ₀) φ₁(cos ψ_n) cos γ_S + f₃*(cos ψ_n) (n₁s₁ + n₃s₃),   clamped at ≥ 0     (1.68)–(1.71)
//! ```
//!
//! ## Specular reflection
//!
//! The glint is the surface point whose mirror reflection of the Sun reaches the spacecraft. Its nadir angle
//! seen from the spacecraft is η = 2β − γ_S, with β the reflection angle solving b₀ sin β = sin(2β − γ_S) (1.78),
//! b₀ = R̄/(R + H) (1.77). It lies in the Sun's vertical plane, on the Sun's side, so its direction from the
//! spacecraft is d = cos η (−r̂) + sin η ĥ_S, where ĥ_S is the Sun's horizontal direction. F^R = N·d, the 3-D form
//! of (1.75) (SPEC §4): N·d = cos ψ_n cos(2β − γ_S) + sin ψ_n cos δ_S sin(2β − γ_S).

use super::view_factor::{f3_star, phi1, Visibility};
use nalgebra::{RealField, Vector3};

/// The bracket and residual of (1.78): g(β) = sin(2β − γ_S) − b₀ sin β, with the root in
/// [γ_S/2, (γ_S + θ₀)/2] (η from 0 at nadir to θ₀ at the limb).
fn reflection_residual(beta: f64, gamma_s: f64, b0: f64) -> f64 {
    libm::sin(2.0 * beta - gamma_s) - b0 * libm::sin(beta)
}

/// The reflection angle β (rad) of (1.78) by bounded bisection, for γ_S ∈ [0, π − θ₀] and b₀ = sin θ₀.
///
/// The bracket [γ_S/2, (γ_S + θ₀)/2] always holds a sign change: g(γ_S/2) = −b₀ sin(γ_S/2) ≤ 0 and
/// g((γ_S + θ₀)/2) = b₀ (1 − sin β) ≥ 0. 80 halvings shrink a bracket of ≤ π/2 below f64 resolution.
pub fn reflection_angle(gamma_s: f64, theta0: f64) -> f64 {
    let b0 = libm::sin(theta0);
    let mut lo = 0.5 * gamma_s;
    let mut hi = 0.5 * (gamma_s + theta0);
    if reflection_residual(lo, gamma_s, b0) >= 0.0 {
        return lo;
    }
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if !(mid > lo && mid < hi) {
            break;
        }
        if reflection_residual(mid, gamma_s, b0) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The specular scattering coefficient k (1.76):
/// k = b₀² sin 2β / (2 sin γ_S [2 cos(2β − γ_S) − b₀ cos β]).
///
/// Returns 0 where the denominator is not positive or the result not finite (γ_S = 0 exactly; not reachable in
/// the specular regime γ_S > 60°).
pub fn specular_k(gamma_s: f64, beta: f64, b0: f64) -> f64 {
    let den = 2.0 * libm::sin(gamma_s) * (2.0 * libm::cos(2.0 * beta - gamma_s) - b0 * libm::cos(beta));
    let k = b0 * b0 * libm::sin(2.0 * beta) / den;
    if den > 0.0 && k.is_finite() && k >= 0.0 {
        k
    } else {
        0.0
    }
}

/// The epoch constants the diffuse φ₂ needs, stored in the evaluation precision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiffuseConstants<T> {
    /// sin θ₀.
    pub sin_t0: T,
    /// cos θ₀.
    pub cos_t0: T,
    /// θ₀ (rad).
    pub theta0: T,
    /// f₂(θ₀)/sin²θ₀ (1.69–1.70).
    pub f2_over_sin2: T,
    /// f₃(θ₀) (1.72).
    pub f3: T,
}

/// φ₂ (1.68) at orbital-frame normal `n` for orbital-frame Sun `s`, and ∂φ₂/∂N.
///
/// Also returns the visibility range of N. The clamp at ≥ 0 (the dissertation: "take the flux as zero" where
/// (1.68) goes slightly negative) gives a zero gradient on the clamped side.
pub fn diffuse_phi2<T: RealField + Copy>(
    k: &DiffuseConstants<T>,
    n: &Vector3<T>,
    s: &Vector3<T>,
) -> (T, Vector3<T>, Visibility) {
    let zero = T::zero();
    let c = -n.y; // cos ψ_n
    let (p1, dp1, vis) = phi1(c, k.sin_t0, k.cos_t0);
    if vis == Visibility::None {
        return (zero, Vector3::zeros(), vis);
    }
    let (f3s, df3s) = f3_star(c, k.sin_t0, k.theta0, k.f3);
    let h = n.x * s.x + n.z * s.z; // sin ψ_n sin γ_S cos δ_S
    let a = k.f2_over_sin2 * s.y; // (f₂/sin²θ₀) cos γ_S
    let phi2 = a * p1 + f3s * h;
    if !(phi2 > zero) {
        return (zero, Vector3::zeros(), vis);
    }
    // ∂/∂n₂ = −∂/∂c
    let d_dc = a * dp1 + df3s * h;
    (phi2, Vector3::new(f3s * s.x, -d_dc, f3s * s.z), vis)
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    #[test]
    fn reflection_angle_solves_1_78_and_stays_in_the_cap() {
        for &h_km in &[300.0, 500.0, 2000.0, 36000.0] {
            let b0: f64 = 6377.0 / (6371.0 + h_km);
            let t0 = b0.asin();
            for i in 0..=40 {
                let gs = PI / 3.0 + (PI - t0 - PI / 3.0) * f64::from(i) / 40.0;
                let beta = reflection_angle(gs, t0);
                assert!(reflection_residual(beta, gs, b0).abs() < 1e-12, "{h_km} {gs}");
                let eta = 2.0 * beta - gs;
                assert!((-1e-12..=t0 + 1e-12).contains(&eta), "η = {eta} outside [0, θ₀]");
                assert!(specular_k(gs, beta, b0) >= 0.0);
            }
        }
    }

    #[test]
    fn k_tends_to_the_convex_mirror_limit_at_zenith_sun() {
        // Independent optics: a spherical mirror of radius R̄ seen from height H with the Sun behind the observer
        // forms a virtual image of the Sun at R̄/2 behind the surface, so the reflected irradiance is
        // A S (R̄/2)² / (H + R̄/2)². (1.76) must approach that as γ_S → 0.
        let (rbar, h) = (6377.0, 500.0);
        let b0 = rbar / (rbar + h);
        let t0 = f64::asin(b0);
        let gs = 1e-4;
        let beta = reflection_angle(gs, t0);
        let k = specular_k(gs, beta, b0);
        let expected = (rbar / 2.0) * (rbar / 2.0) / ((h + rbar / 2.0) * (h + rbar / 2.0));
        assert!((k / expected - 1.0).abs() < 1e-6, "{k} vs {expected}");
    }

    /// Where a ray reflected at central angle α (from the sub-solar point) crosses the unit sphere around the
    /// planet (planet radius b₀): the polar angle γ from the Sun direction there, and the cosine between the ray
    /// and the local radial direction. 2-D, Sun along +y; rays arrive travelling −y.
    fn reflected_ray_crossing(alpha: f64, b0: f64) -> (f64, f64) {
        let p = [b0 * alpha.sin(), b0 * alpha.cos()];
        let v = [(2.0 * alpha).sin(), (2.0 * alpha).cos()]; // mirror of (0, −1) about the normal
                                                            // |p + t v| = 1 → t² + 2 (p·v) t + |p|² − 1 = 0, the positive root.
        let pv = p[0] * v[0] + p[1] * v[1];
        let t = -pv + (pv * pv - (b0 * b0 - 1.0)).sqrt();
        let q = [p[0] + t * v[0], p[1] + t * v[1]];
        let gamma = q[0].atan2(q[1]);
        (gamma, v[0] * gamma.sin() + v[1] * gamma.cos())
    }

    #[test]
    fn k_matches_ray_tracing() {
        // Independent of (1.76): the reflected beam from the annulus of impact parameter p = b₀ sin α spreads
        // over the ring at polar angle γ(α) of the unit sphere, so (axial symmetry about the Sun axis)
        // k = p |dp/dα| / (sin γ |dγ/dα| cos χ), with cos χ the ray's obliquity to that sphere. dγ/dα by central
        // differences (h = 1e-6, error ~1e-10 relative); agreement to 1e-6 relative.
        for &h_km in &[300.0, 1000.0, 20000.0] {
            let b0: f64 = 6377.0 / (6371.0 + h_km);
            let t0 = b0.asin();
            for i in 1..20 {
                let gs = PI / 3.0 + (PI - t0 - 0.05 - PI / 3.0) * f64::from(i) / 20.0;
                let beta = reflection_angle(gs, t0);
                let (g, cos_chi) = reflected_ray_crossing(beta, b0);
                assert!(
                    (g - gs).abs() < 1e-9,
                    "the ray reflected at β must reach γ_S: {g} vs {gs}"
                );
                let h = 1e-6;
                let dg = (reflected_ray_crossing(beta + h, b0).0 - reflected_ray_crossing(beta - h, b0).0) / (2.0 * h);
                let p = b0 * beta.sin();
                let dp = b0 * beta.cos();
                let traced = p * dp.abs() / (gs.sin() * dg.abs() * cos_chi);
                let k = specular_k(gs, beta, b0);
                assert!(
                    (k / traced - 1.0).abs() < 1e-6,
                    "h = {h_km}, γ_S = {gs}: (1.76) {k}, traced {traced}"
                );
            }
        }
    }

    #[test]
    fn k_vanishes_at_the_shadow_boundary() {
        // At γ_S = π − θ₀ the glint is on the limb at grazing incidence (β = π/2, sin 2β = 0).
        let b0: f64 = 6377.0 / 6871.0;
        let t0 = b0.asin();
        let gs = PI - t0;
        let beta = reflection_angle(gs, t0);
        assert!((beta - PI / 2.0).abs() < 1e-7);
        assert!(specular_k(gs, beta, b0) < 1e-6);
    }
}
