//! Test-only brute-force integration of the plate-to-sphere kernels, independent of the closed forms and of the
//! quadrature: a uniform midpoint rule over the planet's *surface* (central angle α from the sub-spacecraft
//! point, azimuth χ from the orbital n axis), with every clip (plate horizon, terminator) applied pointwise.
//!
//! ```text
//! φ₁ = (1/π) ∫ max(0, N·d̂) cos θ_s / d² dA,     φ₂ = (1/π) ∫ max(0, N·d̂) max(0, n_P·S) cos θ_s / d² dA
//! ```
//!
//! Lengths are in units of the orbit radius: spacecraft at r̂ = (0, 1, 0), planet radius b₀ = sin θ₀.

extern crate std;

/// (φ₁, φ₂) for the orbital-frame unit normal `n` and Sun `s`, with `n_alpha` × `2 n_alpha` cells.
pub fn view_factors(n: [f64; 3], s: [f64; 3], sin_t0: f64, n_alpha: usize) -> (f64, f64) {
    let b0 = sin_t0;
    let alpha_max = libm::acos(b0);
    let n_chi = 2 * n_alpha;
    let h_alpha = alpha_max / n_alpha as f64;
    let h_chi = 2.0 * core::f64::consts::PI / n_chi as f64;
    // Per-azimuth horizontal projections of N and S onto ê(χ) = (cos χ, 0, sin χ).
    let mut u = std::vec::Vec::with_capacity(n_chi);
    for j in 0..n_chi {
        let chi = (j as f64 + 0.5) * h_chi;
        let (sc, cc) = (libm::sin(chi), libm::cos(chi));
        u.push((cc * n[0] + sc * n[2], cc * s[0] + sc * s[2]));
    }
    let (mut phi1, mut phi2) = (0.0, 0.0);
    for i in 0..n_alpha {
        let alpha = (i as f64 + 0.5) * h_alpha;
        let (sa, ca) = (libm::sin(alpha), libm::cos(alpha));
        // d = P − r̂ with P = b₀ (cos α r̂ + sin α ê); |d|² = 1 + b₀² − 2 b₀ cos α.
        let dist = libm::sqrt(1.0 + b0 * b0 - 2.0 * b0 * ca);
        let cos_ts = (ca - b0) / dist; // n_P · (−d̂)
        if cos_ts <= 0.0 {
            continue;
        }
        let w = b0 * b0 * sa * cos_ts / (dist * dist) * h_alpha * h_chi / core::f64::consts::PI;
        let radial = (b0 * ca - 1.0) * n[1];
        let (mut a1, mut a2) = (0.0, 0.0);
        for &(un, us) in &u {
            let cp = (radial + b0 * sa * un) / dist;
            if cp > 0.0 {
                a1 += cp;
                let sun = ca * s[1] + sa * us;
                if sun > 0.0 {
                    a2 += cp * sun;
                }
            }
        }
        phi1 += w * a1;
        phi2 += w * a2;
    }
    (phi1, phi2)
}
