//! The odd part of the absorbed flux, q_Σ(N) − q_Σ(−N) = N·v, used by the closed-form attitude initializer
//! ([`crate::attitude::init`]; derivation in `docs/INIT.md`).
//!
//! Every term is a clipped cosine C max(0, N·u) or an integral of them over the visible cap, and
//! max(0, x) − max(0, −x) = x, so the odd part is linear in N: v = C u, or the cap's weighted first moment. For
//! type-1 planet IR, φ₁(N) − φ₁(−N) = sin²θ₀ (N·n̂) exactly at any visibility (1.73); for the diffuse albedo
//! (1.68), before the clamp φ₂ ≥ 0, φ₂(N) − φ₂(−N) = N·(f₂ cos γ_S n̂ + f₃ ŝ_h), because f₃*(c) + f₃*(−c) = f₃
//! (1.71).

use super::{AlbedoModel, EpochContext, Reflection};
use nalgebra::{RealField, Vector3};

/// Nadir n̂ = −r̂ in orbital (n, r, b) components.
fn nadir<T: RealField + Copy>() -> Vector3<T> {
    Vector3::new(T::zero(), -T::one(), T::zero())
}

/// φ₂'s odd-part vector (before the clamp) for the context's albedo model: f₂ cos γ_S n̂ + f₃ ŝ_h for the
/// dissertation's diffuse form (1.68), or the quadrature's φ₂(e_k) − φ₂(−e_k) along each orbital axis.
fn phi2_odd<T: RealField + Copy, const Q: usize>(ctx: &EpochContext<T, Q>) -> Vector3<T> {
    match ctx.model {
        AlbedoModel::Dissertation => {
            let k = &ctx.diffuse;
            let s = ctx.sun;
            // f₂ = (f₂/sin²θ₀) · sin²θ₀ (1.70); cos γ_S = ŝ·r̂ = s_r.
            let f2 = k.f2_over_sin2 * k.sin_t0 * k.sin_t0;
            nadir::<T>() * (f2 * s.y) + Vector3::new(s.x, T::zero(), s.z) * k.f3
        }
        AlbedoModel::Quadrature => {
            let mut v = Vector3::zeros();
            for (axis, slot) in v.iter_mut().enumerate() {
                let mut e = Vector3::zeros();
                if let Some(c) = e.get_mut(axis) {
                    *c = T::one();
                }
                *slot = ctx.quadrature.phi2(&e).0 - ctx.quadrature.phi2(&(-e)).0;
            }
            v
        }
    }
}

/// The odd-part vector v (W/m², orbital components) of q_Σ = A_S (q_S + q_R) + ε q_e (3.1) for a plate with
/// absorptivity A_S and emissivity ε:
///
/// v = A_S [S ŝ + A_α S v_R] + ε [c₁ sin²θ₀ n̂ + c₂ v_φ₂],
///
/// with v_R = k d̂ (specular, 1.74) or v_φ₂ (diffuse, 1.68), S ŝ and v_R dropped in shadow.
pub fn odd_vector<T: RealField + Copy, const Q: usize>(
    ctx: &EpochContext<T, Q>,
    absorptivity: T,
    emissivity: T,
) -> Vector3<T> {
    let zero = Vector3::zeros();
    let s_flux = ctx.solar_flux;
    let st2 = ctx.diffuse.sin_t0 * ctx.diffuse.sin_t0;
    let (direct, reflected) = if ctx.in_shadow {
        (zero, zero)
    } else {
        let r = match ctx.reflection {
            Reflection::Specular { k, glint } => glint * k,
            Reflection::Shadow => zero,
            Reflection::Diffuse | Reflection::Quadrature => phi2_odd(ctx),
        };
        (ctx.sun * s_flux, r * (ctx.albedo * s_flux))
    };
    let mut ir = nadir::<T>() * (ctx.ir_c1 * st2);
    if ctx.ir_c2 != T::zero() {
        ir += phi2_odd(ctx) * ctx.ir_c2;
    }
    (direct + reflected) * absorptivity + ir * emissivity
}
