//! A more exact Lambertian albedo coefficient: φ₂ as a fixed-order quadrature of the Lambertian kernel over the
//! sunlit part of the visible cap (beyond the dissertation, whose φ₂ (1.68) approximates this integral).
//!
//! ```text
//! φ₂ = (1/π) ∫_cap cos⁺Ψ₀ · cos⁺θ_plate dω                                                     (1.51)
//! ```
//!
//! where Ψ₀ is the Sun's zenith distance at the surface point and θ_plate the angle between the plate normal and
//! the direction to that point. The surface is parametrised by the central angle α ∈ [0, α_max] from the
//! sub-spacecraft point (cos α_max = sin θ₀) and the azimuth χ about r̂, measured from the Sun's horizontal
//! direction. With distances in units of the orbit radius (spacecraft at r̂, planet radius b₀ = sin θ₀):
//!
//! ```text
//! dω = cos θ_s dA / d² = b₀² sin α (cos α − b₀) / d³ dα dχ,    d² = 1 + b₀² − 2 b₀ cos α
//! cos Ψ₀ = cos α cos γ_S + sin α sin γ_S cos χ
//! ```
//!
//! * Azimuth: [`AZIMUTH_NODES`] equally spaced nodes (the periodic trapezoidal rule).
//! * Central angle: on each azimuth ray the sunlit set is a single interval, found in closed form from the
//!   zero of cos Ψ₀(α) (a sinusoid in α; the cap spans less than π/2 so at most one zero falls in it). A
//!   [`RADIAL_NODES`]-point Gauss–Legendre rule integrates over that interval only, so the terminator costs no
//!   accuracy.
//!
//! Everything but the plate factor depends on the epoch alone, so the epoch stores each node's direction d̂ₖ
//! (orbital frame) and weight Wₖ (the rule's weight times the kernel without the plate factor), and one
//! evaluation is φ₂ = Σₖ Wₖ max(0, N·d̂ₖ), with the exact gradient ∂φ₂/∂N = Σ_{N·d̂ₖ>0} Wₖ d̂ₖ of that sum.
//! The sum is piecewise linear in N; its kinks (a node crossing the plate's horizon) are where the property
//! tests stay away from.

use nalgebra::{convert, RealField, Vector3};

/// Number of azimuth nodes χ.
pub const AZIMUTH_NODES: usize = 32;
/// Number of Gauss–Legendre nodes in the central angle α per azimuth.
pub const RADIAL_NODES: usize = 12;
/// Total number of nodes.
pub const NODES: usize = AZIMUTH_NODES * RADIAL_NODES;

/// 12-point Gauss–Legendre abscissae x > 0 and weights on [−1, 1] (the rule is symmetric).
#[rustfmt::skip]
const GAUSS_12: [(f64, f64); 6] = [
    (0.125_233_408_511_468_9, 0.249_147_045_813_402_7),
    (0.367_831_498_998_180_2, 0.233_492_536_538_354_6),
    (0.587_317_954_286_617_5, 0.203_167_426_723_065_73),
    (0.769_902_674_194_304_7, 0.160_078_328_543_346_42),
    (0.904_117_256_370_474_8, 0.106_939_325_995_319_07),
    (0.981_560_634_246_719_2, 0.047_175_336_386_511_41),
];

/// One quadrature node: the direction from the spacecraft to a surface point (orbital frame, unit) and its
/// weight (dimensionless, already divided by π).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node<T> {
    /// d̂ₖ, unit vector in orbital (n, r, b) components.
    pub direction: Vector3<T>,
    /// Wₖ.
    pub weight: T,
}

/// The per-epoch node table. Only the first [`QuadratureTable::len`] nodes (the sunlit ones) are used.
///
/// `Q` is the capacity: [`NODES`] for the full rule (the default), or 0 for an epoch context that never uses the
/// quadrature model ([`super::CompactEpochContext`]), which keeps the table's 6 KB (f32) off an MCU's stack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadratureTable<T, const Q: usize = NODES> {
    nodes: [Node<T>; Q],
    len: usize,
}

impl<T: RealField + Copy, const Q: usize> QuadratureTable<T, Q> {
    /// A table with no nodes (φ₂ = 0).
    pub fn empty() -> Self {
        QuadratureTable {
            nodes: [Node {
                direction: Vector3::zeros(),
                weight: T::zero(),
            }; Q],
            len: 0,
        }
    }

    /// Builds the table for the orbital-frame Sun unit vector `sun` and b₀ = sin θ₀ = R̄/r.
    ///
    /// `sun` must be unit and `sin_t0` in (0, 1); the epoch context checks both, and only builds a table whose
    /// capacity `Q` holds the full rule ([`NODES`]).
    pub fn build(sun: &Vector3<f64>, sin_t0: f64) -> Self {
        let mut table = Self::empty();
        let b0 = sin_t0;
        let alpha_max = libm::acos(b0);
        let cos_gs = sun.y;
        let sin_gs = libm::hypot(sun.x, sun.z);
        let e1 = if sin_gs > 1e-12 {
            Vector3::new(sun.x / sin_gs, 0.0, sun.z / sin_gs)
        } else {
            Vector3::new(1.0, 0.0, 0.0)
        };
        // e₂ = r̂ × e₁
        let e2 = Vector3::new(e1.z, 0.0, -e1.x);
        let r_hat = Vector3::new(0.0, 1.0, 0.0);
        let d_chi = 2.0 * core::f64::consts::PI / AZIMUTH_NODES as f64;
        let mut slots = table.nodes.iter_mut();
        let mut len = 0usize;
        for j in 0..AZIMUTH_NODES {
            let chi = (j as f64 + 0.5) * d_chi;
            let (s_chi, c_chi) = libm::sincos(chi);
            // cos Ψ₀(α) = A cos α + B sin α
            let a = cos_gs;
            let b = sin_gs * c_chi;
            let Some((lo, hi)) = sunlit_interval(a, b, alpha_max) else {
                continue;
            };
            let half = 0.5 * (hi - lo);
            let mid = 0.5 * (hi + lo);
            let horizontal = e1 * c_chi + e2 * s_chi;
            for &(x, w) in GAUSS_12.iter() {
                for sign in [-1.0, 1.0] {
                    let alpha = mid + sign * x * half;
                    let (sa, ca) = libm::sincos(alpha);
                    let cos_psi0 = (a * ca + b * sa).max(0.0);
                    let d_vec = (r_hat * ca + horizontal * sa) * b0 - r_hat;
                    let dist = d_vec.norm();
                    let cos_ts = (ca - b0).max(0.0) / dist;
                    let weight =
                        w * half * d_chi * b0 * b0 * sa * cos_ts * cos_psi0 / (dist * dist * core::f64::consts::PI);
                    if !(weight > 0.0 && dist > 0.0) {
                        continue;
                    }
                    if let Some(slot) = slots.next() {
                        *slot = Node {
                            direction: (d_vec / dist).map(convert),
                            weight: convert(weight),
                        };
                        len += 1;
                    }
                }
            }
        }
        table.len = len;
        table
    }

    /// Number of nodes in use (the sunlit ones).
    pub fn len(&self) -> usize {
        self.len
    }

    /// `true` when no node is sunlit (φ₂ = 0 for every normal).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The nodes in use.
    pub fn nodes(&self) -> &[Node<T>] {
        self.nodes.get(..self.len).unwrap_or(&[])
    }

    /// φ₂ = Σₖ Wₖ max(0, N·d̂ₖ) and its gradient ∂φ₂/∂N for the orbital-frame normal `n`.
    pub fn phi2(&self, n: &Vector3<T>) -> (T, Vector3<T>) {
        let zero = T::zero();
        let mut phi = zero;
        let mut grad = Vector3::zeros();
        for node in self.nodes() {
            let c = n.dot(&node.direction);
            if c > zero {
                phi += node.weight * c;
                grad += node.direction * node.weight;
            }
        }
        (phi, grad)
    }

    /// The smallest |N·d̂ₖ| over the nodes in use: how close `n` is to a kink of the quadrature sum.
    pub fn kink_distance(&self, n: &Vector3<T>) -> T {
        self.nodes().iter().fold(T::max_value().unwrap_or(T::one()), |m, node| {
            m.min(n.dot(&node.direction).abs())
        })
    }
}

/// The sunlit sub-interval of α ∈ [0, α_max] for cos Ψ₀(α) = a cos α + b sin α, or `None` if all dark.
fn sunlit_interval(a: f64, b: f64, alpha_max: f64) -> Option<(f64, f64)> {
    // The zero of a cos α + b sin α in [0, π).
    let mut alpha_z = libm::atan2(-a, b);
    if alpha_z < 0.0 {
        alpha_z += core::f64::consts::PI;
    }
    let (lo, hi) = if a > 0.0 || (a == 0.0 && b > 0.0) {
        // Lit at the sub-spacecraft point, dark beyond the zero.
        if alpha_z <= 0.0 {
            alpha_z = core::f64::consts::PI;
        }
        (0.0, alpha_z.min(alpha_max))
    } else {
        // Dark at the sub-spacecraft point, lit beyond the zero.
        (alpha_z, alpha_max)
    };
    if hi > lo {
        Some((lo, hi))
    } else {
        None
    }
}

impl<T: RealField + Copy, const Q: usize> crate::integrity::Visit for QuadratureTable<T, Q> {
    fn visit<V: crate::integrity::Visitor>(&mut self, v: &mut V) {
        let QuadratureTable { nodes, len } = self;
        for Node { direction, weight } in nodes.iter_mut() {
            crate::integrity::vector3(direction, v);
            v.real(weight);
        }
        crate::integrity::Visit::visit(len, v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sunlit_interval_cases() {
        let am = 1.0;
        // Sun at zenith: whole cap lit.
        assert_eq!(sunlit_interval(1.0, 0.0, am), Some((0.0, 1.0)));
        // Sun at nadir: all dark.
        assert_eq!(sunlit_interval(-1.0, 0.0, am), None);
        // Sun on the horizon toward this azimuth: lit from 0 (cos Ψ₀ = sin α ≥ 0).
        assert_eq!(sunlit_interval(0.0, 1.0, am), Some((0.0, 1.0)));
        // Terminator at α = 0.5 on a ray away from the Sun.
        let (a, b) = (
            libm::cos(0.5 + core::f64::consts::FRAC_PI_2),
            libm::sin(0.5 + core::f64::consts::FRAC_PI_2),
        );
        // cos Ψ₀ = cos(α − (0.5 + π/2)): zero at α = 0.5 (and dark at 0 since a < 0).
        let (lo, hi) = sunlit_interval(a, b, am).unwrap();
        assert!((lo - 0.5).abs() < 1e-15 && hi == 1.0);
    }

    #[test]
    fn nadir_plate_with_sun_at_zenith_gives_f2() {
        // Whole cap lit and cos Ψ₀ linear in the surface normal: φ₂ = f₂(θ₀) exactly (see albedo.rs), so the
        // quadrature must reproduce the closed form (1.70) to its own accuracy: 12 Gauss nodes over a kernel that
        // peaks near the limb at low altitude give ~5e-5 at 300 km (measured), far inside the 0.5 % requirement.
        for &h in &[300e3, 2000e3, 36000e3] {
            let s = 6377e3 / (6371e3 + h);
            let c = (1.0f64 - s * s).sqrt();
            let t: QuadratureTable<f64> = QuadratureTable::build(&Vector3::new(0.0, 1.0, 0.0), s);
            let (phi, _) = t.phi2(&Vector3::new(0.0, -1.0, 0.0));
            let f2 = super::super::view_factor::f2(s, c);
            assert!((phi / f2 - 1.0).abs() < 1e-4, "{h}: {phi} vs {f2}");
        }
    }
}
