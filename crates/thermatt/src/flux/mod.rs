//! External heat fluxes on the sensor plates (§1.4) and their analytic attitude gradients (3.7–3.60).
//!
//! ## Flow
//!
//! 1. Once per epoch, build an [`EpochContext`] from the B matrix (or the Sun already in orbital components),
//!    the Sun direction, the orbit radius and a [`FluxEnvironment`] (planet constants, solar flux S, IR model,
//!    albedo model). It holds θ₀, γ_S, the shadow flag, f₂(θ₀), f₃(θ₀), the specular β and k, the glint
//!    direction, and the quadrature table if selected.
//! 2. Per attitude, [`absorbed`] writes one [`FluxSample`] per [`Plate`]: the incident direct, albedo and planet
//!    IR fluxes (before A_S and ε), the albedo regime, the absorbed flux q_Σm = A_S (q_S + q_R) + ε q_e (3.1) and
//!    its gradient ∂q_Σm/∂(ϑ, ψ, γ). [`absorbed_with_jacobian`] writes just the flux and the Jacobian rows,
//!    the shape a least-squares solver wants.
//!
//! ## Gradients
//!
//! Every model is a function of the orbital-frame unit normal N_orb = Aᵀ N_C (1.15–1.16). [`incident`] returns
//! each term's ∂q/∂N_orb, and the attitude gradient follows by the chain rule
//! ∂q/∂ξ = (∂q/∂N_orb) · (∂Aᵀ/∂ξ) N_C, ξ ∈ {ϑ, ψ, γ}, with ∂A/∂ξ from
//! [`crate::frames::Attitude::matrix_a_partials`]. At a kink or a model switch the one-sided value of the branch
//! that produced the flux is returned (never NaN):
//!
//! | where | value | gradient |
//! |---|---|---|
//! | N·S = 0 (direct clip) | continuous | 0 on the clipped side |
//! | ψ_n = π/2 ± θ₀ (φ₁ ranges) | C¹ | φ₁ is C¹; f₃* (1.71) has a kink, its branch's slope is used |
//! | φ₂ = 0 clamp | continuous | 0 on the clamped side |
//! | specular incidence = 90° (diffuse fall-back) | **jumps** to diffuse | of the active branch |
//! | quadrature node on the plate horizon | continuous | of the active node set |
//!
//! γ_S = 60° and the shadow boundary depend on the epoch only, so they are not attitude kinks.

pub mod albedo;
pub mod direct;
pub mod epoch;
mod error;
pub mod odd;
pub mod planet_ir;
pub mod plate;
pub mod quadrature;
pub mod view_factor;

#[cfg(test)]
mod brute_force;
#[cfg(test)]
mod tests;

pub use epoch::{AlbedoModel, CompactEpochContext, EpochContext, EpochInfo, FluxEnvironment, Reflection};
pub use error::FluxError;
pub use planet_ir::PlanetIr;
pub use plate::{cubesat6, Plate};

use crate::frames::Attitude;
use core::fmt;
use nalgebra::{RealField, Vector3};
use view_factor::{phi1, Visibility};

/// Which model produced a plate's reflected (albedo) flux.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AlbedoRegime {
    /// Dissertation diffuse φ₂ (1.68), γ_S ≤ 60°.
    Diffuse,
    /// Dissertation specular (1.74–1.78), γ_S > 60°.
    Specular,
    /// γ_S > 60° but the glint is behind the plate (incidence > 90°): diffuse φ₂ per §1.4.2.
    DiffuseFallback,
    /// The Lambertian quadrature.
    Quadrature,
    /// The spacecraft is in shadow (1.79): no reflected sunlight.
    Shadow,
    /// The planet is entirely behind the plate (ψ_n ≥ π/2 + θ₀).
    NotVisible,
}

impl AlbedoRegime {
    /// A short lower-case name (`diffuse`, `specular`, `diffuse-fallback`, `quadrature`, `shadow`,
    /// `not-visible`).
    pub fn name(self) -> &'static str {
        match self {
            AlbedoRegime::Diffuse => "diffuse",
            AlbedoRegime::Specular => "specular",
            AlbedoRegime::DiffuseFallback => "diffuse-fallback",
            AlbedoRegime::Quadrature => "quadrature",
            AlbedoRegime::Shadow => "shadow",
            AlbedoRegime::NotVisible => "not-visible",
        }
    }
}

impl fmt::Display for AlbedoRegime {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The incident fluxes on one unit normal and their gradients with respect to the orbital-frame normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Incident<T> {
    /// Direct solar q_S (W/m²) (1.40).
    pub direct_w_m2: T,
    /// Reflected solar q_R (W/m²) (1.51, 1.74).
    pub albedo_w_m2: T,
    /// Planet IR q_e (W/m²) (1.80–1.82).
    pub planet_ir_w_m2: T,
    /// The albedo regime.
    pub albedo_regime: AlbedoRegime,
    /// ∂q_S/∂N_orb (W/m²).
    pub d_direct: Vector3<T>,
    /// ∂q_R/∂N_orb (W/m²).
    pub d_albedo: Vector3<T>,
    /// ∂q_e/∂N_orb (W/m²).
    pub d_planet_ir: Vector3<T>,
}

/// The fluxes on a unit normal `n_orb` given in orbital (n, r, b) components.
///
/// `n_orb` should be unit (it is when it comes from Aᵀ N_C with a [`Plate`] normal).
pub fn incident<T: RealField + Copy, const Q: usize>(ctx: &EpochContext<T, Q>, n_orb: &Vector3<T>) -> Incident<T> {
    let zero = T::zero();
    let (q_s, d_s) = direct::direct(n_orb, &ctx.sun, ctx.solar_flux, ctx.in_shadow);
    // φ₁ (1.73) as a function of cos ψ_n = −n₂ (1.58).
    let (p1, dp1_dc, vis) = phi1(-n_orb.y, ctx.diffuse.sin_t0, ctx.diffuse.cos_t0);
    let d_p1 = Vector3::new(zero, -dp1_dc, zero);
    let phi2 = || -> (T, Vector3<T>) {
        match ctx.model {
            AlbedoModel::Dissertation => {
                let (v, g, _) = albedo::diffuse_phi2(&ctx.diffuse, n_orb, &ctx.sun);
                (v, g)
            }
            AlbedoModel::Quadrature => ctx.quadrature.phi2(n_orb),
        }
    };
    let a_s = ctx.albedo * ctx.solar_flux;
    let mut phi2_cache: Option<(T, Vector3<T>)> = None;
    let (q_r, d_r, regime) = if ctx.in_shadow {
        (zero, Vector3::zeros(), AlbedoRegime::Shadow)
    } else if vis == Visibility::None {
        (zero, Vector3::zeros(), AlbedoRegime::NotVisible)
    } else {
        match ctx.reflection {
            Reflection::Specular { k, glint } => {
                // F^R = N·d, the 3-D (1.75) (SPEC §4); fall back to diffuse behind the plate (§1.4.2).
                let cos_inc = n_orb.dot(&glint);
                if cos_inc >= zero {
                    (a_s * k * cos_inc, glint * (a_s * k), AlbedoRegime::Specular)
                } else {
                    let p = phi2();
                    phi2_cache = Some(p);
                    (a_s * p.0, p.1 * a_s, AlbedoRegime::DiffuseFallback)
                }
            }
            Reflection::Diffuse | Reflection::Quadrature | Reflection::Shadow => {
                let p = phi2();
                phi2_cache = Some(p);
                let regime = if ctx.model == AlbedoModel::Quadrature {
                    AlbedoRegime::Quadrature
                } else {
                    AlbedoRegime::Diffuse
                };
                (a_s * p.0, p.1 * a_s, regime)
            }
        }
    };
    // q_e = c₁ φ₁ + c₂ φ₂ (1.80–1.82).
    let (mut q_e, mut d_e) = (ctx.ir_c1 * p1, d_p1 * ctx.ir_c1);
    if ctx.ir_c2 != zero && vis != Visibility::None {
        let (v, g) = phi2_cache.unwrap_or_else(phi2);
        q_e += ctx.ir_c2 * v;
        d_e += g * ctx.ir_c2;
    }
    Incident {
        direct_w_m2: q_s.max(zero),
        albedo_w_m2: q_r.max(zero),
        planet_ir_w_m2: q_e.max(zero),
        albedo_regime: regime,
        d_direct: d_s,
        d_albedo: d_r,
        d_planet_ir: d_e,
    }
}

/// One sensor's fluxes at one attitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FluxSample<T> {
    /// Incident direct solar q_S (W/m²), before A_S.
    pub direct_w_m2: T,
    /// Incident reflected solar q_R (W/m²), before A_S.
    pub albedo_w_m2: T,
    /// Incident planet IR q_e (W/m²), before ε.
    pub planet_ir_w_m2: T,
    /// The albedo regime.
    pub albedo_regime: AlbedoRegime,
    /// Absorbed q_Σm = A_S (q_S + q_R) + ε q_e (W/m²) (3.1).
    pub absorbed_w_m2: T,
    /// [∂q_Σm/∂ϑ, ∂q_Σm/∂ψ, ∂q_Σm/∂γ] (W/m² per rad).
    pub gradient_w_m2_per_rad: [T; 3],
    /// The plate normal in orbital (n, r, b) components, N_orb = Aᵀ N_C.
    pub normal_orbital: Vector3<T>,
}

impl<T: RealField + Copy> Default for FluxSample<T> {
    fn default() -> Self {
        FluxSample {
            direct_w_m2: T::zero(),
            albedo_w_m2: T::zero(),
            planet_ir_w_m2: T::zero(),
            albedo_regime: AlbedoRegime::NotVisible,
            absorbed_w_m2: T::zero(),
            gradient_w_m2_per_rad: [T::zero(); 3],
            normal_orbital: Vector3::zeros(),
        }
    }
}

fn as_f64<T: RealField + Copy>(x: T) -> f64 {
    x.to_subset().unwrap_or(f64::NAN)
}

/// Validates the call and runs `sink(index, sample)` for every sensor.
fn for_each_sensor<T: RealField + Copy, const Q: usize>(
    ctx: &EpochContext<T, Q>,
    sensors: &[Plate<T>],
    attitude: &Attitude<T>,
    outputs: usize,
    mut sink: impl FnMut(usize, FluxSample<T>),
) -> Result<(), FluxError> {
    if sensors.is_empty() {
        return Err(FluxError::EmptySensorList);
    }
    if outputs != sensors.len() {
        return Err(FluxError::LengthMismatch {
            sensors: sensors.len(),
            outputs,
        });
    }
    if !(attitude.pitch.is_finite() && attitude.yaw.is_finite() && attitude.roll.is_finite()) {
        return Err(FluxError::NonFiniteAttitude {
            pitch_rad: as_f64(attitude.pitch),
            yaw_rad: as_f64(attitude.yaw),
            roll_rad: as_f64(attitude.roll),
        });
    }
    let a = attitude.matrix_a();
    let [pa_pitch, pa_yaw, pa_roll] = attitude.matrix_a_partials();
    for (index, plate) in sensors.iter().enumerate() {
        let n_c = plate.normal_body();
        // N_orb = Aᵀ N_C (1.15–1.16); ∂N_orb/∂ξ = (∂A/∂ξ)ᵀ N_C.
        let n = a.tr_mul(&n_c);
        let inc = incident(ctx, &n);
        let (a_s, eps) = (plate.absorptivity(), plate.emissivity());
        // ∂q_Σ/∂N_orb = A_S (∂q_S + ∂q_R) + ε ∂q_e (3.1)
        let g = (inc.d_direct + inc.d_albedo) * a_s + inc.d_planet_ir * eps;
        let grad = [
            g.dot(&pa_pitch.tr_mul(&n_c)),
            g.dot(&pa_yaw.tr_mul(&n_c)),
            g.dot(&pa_roll.tr_mul(&n_c)),
        ];
        sink(
            index,
            FluxSample {
                direct_w_m2: inc.direct_w_m2,
                albedo_w_m2: inc.albedo_w_m2,
                planet_ir_w_m2: inc.planet_ir_w_m2,
                albedo_regime: inc.albedo_regime,
                absorbed_w_m2: a_s * (inc.direct_w_m2 + inc.albedo_w_m2) + eps * inc.planet_ir_w_m2,
                gradient_w_m2_per_rad: grad,
                normal_orbital: n,
            },
        );
    }
    Ok(())
}

/// The fluxes of every sensor at `attitude`, written to `out` (one slot per sensor).
///
/// Errors: an empty sensor list, `out.len() != sensors.len()`, a non-finite attitude angle. Nothing is written
/// on error.
pub fn absorbed<T: RealField + Copy, const Q: usize>(
    ctx: &EpochContext<T, Q>,
    sensors: &[Plate<T>],
    attitude: &Attitude<T>,
    out: &mut [FluxSample<T>],
) -> Result<(), FluxError> {
    let len = out.len();
    let mut slots = out.iter_mut();
    for_each_sensor(ctx, sensors, attitude, len, |_, sample| {
        if let Some(slot) = slots.next() {
            *slot = sample;
        }
    })
}

/// The absorbed flux q_Σm (W/m²) of every sensor into `flux` and its gradient rows [∂/∂ϑ, ∂/∂ψ, ∂/∂γ]
/// (W/m² per rad) into `jacobian`; the form a least-squares attitude solver uses.
///
/// Errors as [`absorbed`]; `jacobian` must have the same length as `flux`.
pub fn absorbed_with_jacobian<T: RealField + Copy, const Q: usize>(
    ctx: &EpochContext<T, Q>,
    sensors: &[Plate<T>],
    attitude: &Attitude<T>,
    flux: &mut [T],
    jacobian: &mut [[T; 3]],
) -> Result<(), FluxError> {
    if flux.len() != jacobian.len() {
        return Err(FluxError::LengthMismatch {
            sensors: sensors.len(),
            outputs: flux.len().min(jacobian.len()),
        });
    }
    let len = flux.len();
    let mut slots = flux.iter_mut().zip(jacobian.iter_mut());
    for_each_sensor(ctx, sensors, attitude, len, |_, sample| {
        if let Some((q, row)) = slots.next() {
            *q = sample.absorbed_w_m2;
            *row = sample.gradient_w_m2_per_rad;
        }
    })
}
