//! The per-epoch context: everything that depends on the orbit position, the Sun and the planet but not on the
//! attitude, computed once in f64 and stored in the evaluation precision `T`.
//!
//! In the orbital frame (n, r, b) the radial unit vector is always r̂ = (0, 1, 0) and nadir is (0, −1, 0), so the
//! context only needs the Sun direction S_orb = B S_eq (1.20–1.21); one evaluation then needs only
//! N_orb = Aᵀ N_C (1.15–1.16) per sensor.

use super::albedo::{reflection_angle, specular_k, DiffuseConstants};
use super::planet_ir::PlanetIr;
use super::quadrature::{QuadratureTable, NODES};
use super::view_factor::{f2, f2_over_sin2, f3};
use super::FluxError;
use crate::planet::{IrModel, PlanetConstants};
use core::fmt;
use nalgebra::{convert, Matrix3, RealField, Vector3};

/// γ_S at and below which the dissertation's reflection is diffuse; above it, specular (§1.4.2).
pub const SPECULAR_ABOVE_GAMMA_S_RAD: f64 = core::f64::consts::FRAC_PI_3;

/// Which albedo model the context evaluates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AlbedoModel {
    /// The dissertation's: diffuse φ₂ (1.68) for γ_S ≤ 60°, specular (1.74–1.78) above, with the diffuse fall-back
    /// of §1.4.2 when the glint is behind the plate. The default, so that replays match the source.
    #[default]
    Dissertation,
    /// Lambertian at every Sun angle, φ₂ by the fixed-order quadrature of [`super::quadrature`]. Also used for
    /// the φ₂ of the type-2 and type-3 planet IR.
    Quadrature,
}

impl AlbedoModel {
    /// The name used on the command line and in files: `dissertation` or `quadrature`.
    pub fn name(self) -> &'static str {
        match self {
            AlbedoModel::Dissertation => "dissertation",
            AlbedoModel::Quadrature => "quadrature",
        }
    }

    /// Parses [`AlbedoModel::name`], case-insensitively.
    pub fn parse(name: &str) -> Option<Self> {
        [AlbedoModel::Dissertation, AlbedoModel::Quadrature]
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(name.trim()))
    }
}

impl fmt::Display for AlbedoModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The planet and Sun constants the flux models need (f64, SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FluxEnvironment {
    /// Reflecting radius R̄ (m), in θ₀ (1.52) and b₀ (1.77).
    pub reflecting_radius_m: f64,
    /// Planet albedo A_α.
    pub albedo: f64,
    /// Solar flux S at the planet (W/m²), e.g. S₀/L² (1.41). The caller decides S₀ and L.
    pub solar_flux_w_m2: f64,
    /// The planet-IR model (1.80–1.82).
    pub ir: PlanetIr,
    /// The albedo model.
    pub albedo_model: AlbedoModel,
}

impl FluxEnvironment {
    /// The environment of a Table 4.2 planet with solar flux S (W/m²) and the dissertation's albedo model. A
    /// type-3 (Mars) planet gets the C₁, C₂ of [`PlanetIr::mars`].
    pub fn for_planet(planet: &PlanetConstants, solar_flux_w_m2: f64) -> Self {
        FluxEnvironment {
            reflecting_radius_m: planet.reflecting_radius_m,
            albedo: planet.albedo,
            solar_flux_w_m2,
            ir: match planet.ir_model {
                IrModel::Uniform => PlanetIr::Uniform,
                IrModel::Insolation => PlanetIr::Insolation,
                IrModel::Mixed => PlanetIr::mars(),
            },
            albedo_model: AlbedoModel::Dissertation,
        }
    }

    /// The same environment with another albedo model.
    pub fn with_albedo_model(mut self, model: AlbedoModel) -> Self {
        self.albedo_model = model;
        self
    }
}

/// How the dissertation model reflects at this epoch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reflection<T> {
    /// γ_S ≤ 60°: diffuse φ₂ (1.68).
    Diffuse,
    /// γ_S > 60°: specular, q_R = A_α S k max(0, N·d) (1.74) with the glint direction d.
    Specular {
        /// k (1.76).
        k: T,
        /// Unit direction from the spacecraft to the glint, orbital frame.
        glint: Vector3<T>,
    },
    /// In shadow (1.79): no reflected sunlight.
    Shadow,
    /// Quadrature Lambertian model (not the dissertation's).
    Quadrature,
}

/// Per-epoch quantities in f64, for reports and diagnostics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpochInfo {
    /// Orbit radius r = R + H (m).
    pub radius_m: f64,
    /// θ₀ (rad), sin θ₀ = R̄/r (1.52).
    pub theta0_rad: f64,
    /// γ_S (rad), angle between r̂ and S (1.61).
    pub gamma_s_rad: f64,
    /// The shadow test (1.79).
    pub in_shadow: bool,
    /// f₂(θ₀) (1.70).
    pub f2: f64,
    /// f₃(θ₀) (1.72).
    pub f3: f64,
    /// Specular reflection angle β (rad) of (1.78), when the specular model is active.
    pub beta_rad: Option<f64>,
    /// Specular k (1.76), when the specular model is active.
    pub k: Option<f64>,
    /// Sun unit vector in orbital (n, r, b) components.
    pub sun_orbital: Vector3<f64>,
    /// The environment it was built from.
    pub environment: FluxEnvironment,
}

/// An epoch context without room for the quadrature table: the dissertation's albedo model only, about 200 bytes
/// instead of 6 KB (f32) / 12 KB (f64). For MCU stacks; asking it for [`AlbedoModel::Quadrature`] is
/// [`FluxError::QuadratureUnavailable`].
pub type CompactEpochContext<T> = EpochContext<T, 0>;

/// The per-epoch context. Build once per epoch; evaluate with [`super::absorbed`] or [`super::incident`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpochContext<T, const Q: usize = NODES> {
    pub(crate) sun: Vector3<T>,
    pub(crate) solar_flux: T,
    pub(crate) albedo: T,
    pub(crate) diffuse: DiffuseConstants<T>,
    pub(crate) reflection: Reflection<T>,
    pub(crate) in_shadow: bool,
    /// q_e = c₁ φ₁ + c₂ φ₂ (W/m²).
    pub(crate) ir_c1: T,
    pub(crate) ir_c2: T,
    pub(crate) model: AlbedoModel,
    pub(crate) quadrature: QuadratureTable<T, Q>,
    info: EpochInfo,
}

fn unit(v: &Vector3<f64>) -> Result<Vector3<f64>, FluxError> {
    let n = v.norm();
    if !(n.is_finite() && n > 0.0) {
        return Err(FluxError::DegenerateSunVector { norm: n });
    }
    Ok(v / n)
}

impl<T: RealField + Copy, const Q: usize> EpochContext<T, Q> {
    /// Builds the context from the matrix B (1.20) (`v_orb = B v_eq`, e.g. [`crate::frames::equatorial_to_orbital`]),
    /// the Sun direction in equatorial XYZ (any non-zero length; normalised here) and the orbit radius r (m).
    ///
    /// Errors: B not a rotation within 1e-9, a degenerate Sun vector, and everything
    /// [`EpochContext::from_orbital_sun`] rejects.
    pub fn new(
        env: &FluxEnvironment,
        equatorial_to_orbital: &Matrix3<f64>,
        sun_equatorial: &Vector3<f64>,
        radius_m: f64,
    ) -> Result<Self, FluxError> {
        let b = equatorial_to_orbital;
        let err = (b * b.transpose() - Matrix3::identity()).iter().fold(0.0f64, |m, v| {
            if v.is_nan() {
                f64::NAN
            } else {
                m.max(v.abs())
            }
        });
        if !(err <= 1e-9) || !(b.determinant() > 0.0) {
            return Err(FluxError::NotARotation {
                orthogonality_error: err,
            });
        }
        let s_eq = unit(sun_equatorial)?;
        Self::from_orbital_sun(env, &(b * s_eq), radius_m)
    }

    /// Builds the context from the Sun direction already in orbital (n, r, b) components (any non-zero length)
    /// and the orbit radius r (m).
    ///
    /// Errors: a degenerate Sun vector; r not finite or not above R̄; S negative or not finite; A_α outside
    /// [0, 1]; type-3 constants negative or not finite.
    pub fn from_orbital_sun(
        env: &FluxEnvironment,
        sun_orbital: &Vector3<f64>,
        radius_m: f64,
    ) -> Result<Self, FluxError> {
        let sun = unit(sun_orbital)?;
        let rbar = env.reflecting_radius_m;
        if !(radius_m.is_finite() && rbar.is_finite() && rbar > 0.0 && radius_m > rbar) {
            return Err(FluxError::InsidePlanet {
                radius_m,
                reflecting_radius_m: rbar,
            });
        }
        let s_flux = env.solar_flux_w_m2;
        if !(s_flux.is_finite() && s_flux >= 0.0) {
            return Err(FluxError::InvalidSolarFlux {
                solar_flux_w_m2: s_flux,
            });
        }
        if !(env.albedo >= 0.0 && env.albedo <= 1.0) {
            return Err(FluxError::AlbedoOutOfRange { albedo: env.albedo });
        }
        if let PlanetIr::Mixed { night_w_m2, day_w_m2 } = env.ir {
            if !(night_w_m2.is_finite() && night_w_m2 >= 0.0 && day_w_m2.is_finite() && day_w_m2 >= 0.0) {
                return Err(FluxError::InvalidIrConstants { night_w_m2, day_w_m2 });
            }
        }
        // sin θ₀ = R̄/r (1.52); cos θ₀ = √(x(2 − x)) with x = 1 − sin θ₀ = (r − R̄)/r (1.54): accurate near the
        // surface (r − R̄ is exact there) and free of overflow for any finite r.
        let sin_t0 = rbar / radius_m;
        let x = (radius_m - rbar) / radius_m;
        let cos_t0 = libm::sqrt(x * (2.0 - x)).min(1.0);
        let theta0 = libm::atan2(sin_t0, cos_t0);
        // γ_S (1.61–1.62), via atan2 for accuracy near 0 and π.
        let gamma_s = libm::atan2(libm::hypot(sun.x, sun.z), sun.y);
        let in_shadow = crate::shadow::in_shadow(gamma_s, theta0);
        let f2v = f2(sin_t0, cos_t0);
        let f3v = f3(sin_t0, cos_t0);
        let mut beta_rad = None;
        let mut k_out = None;
        let reflection = if in_shadow {
            Reflection::Shadow
        } else if env.albedo_model == AlbedoModel::Quadrature {
            Reflection::Quadrature
        } else if gamma_s <= SPECULAR_ABOVE_GAMMA_S_RAD {
            Reflection::Diffuse
        } else {
            let beta = reflection_angle(gamma_s, theta0);
            let k = specular_k(gamma_s, beta, sin_t0);
            // Glint direction: nadir tilted by η = 2β − γ_S toward the Sun's horizontal direction ĥ_S.
            let eta = 2.0 * beta - gamma_s;
            let s_h = libm::hypot(sun.x, sun.z);
            let h = Vector3::new(sun.x / s_h, 0.0, sun.z / s_h);
            let glint = Vector3::new(0.0, -libm::cos(eta), 0.0) + h * libm::sin(eta);
            beta_rad = Some(beta);
            k_out = Some(k);
            Reflection::Specular {
                k: convert(k),
                glint: glint.map(convert),
            }
        };
        let (c1, c2) = env.ir.coefficients(env.albedo, s_flux);
        let needs_table = env.albedo_model == AlbedoModel::Quadrature;
        if needs_table && Q < NODES {
            return Err(FluxError::QuadratureUnavailable {
                capacity: Q,
                needed: NODES,
            });
        }
        let quadrature = if needs_table {
            QuadratureTable::build(&sun, sin_t0)
        } else {
            QuadratureTable::empty()
        };
        Ok(EpochContext {
            sun: sun.map(convert),
            solar_flux: convert(s_flux),
            albedo: convert(env.albedo),
            diffuse: DiffuseConstants {
                sin_t0: convert(sin_t0),
                cos_t0: convert(cos_t0),
                theta0: convert(theta0),
                f2_over_sin2: convert(f2_over_sin2(sin_t0, cos_t0)),
                f3: convert(f3v),
            },
            reflection,
            in_shadow,
            ir_c1: convert(c1),
            ir_c2: convert(c2),
            model: env.albedo_model,
            quadrature,
            info: EpochInfo {
                radius_m,
                theta0_rad: theta0,
                gamma_s_rad: gamma_s,
                in_shadow,
                f2: f2v,
                f3: f3v,
                beta_rad,
                k: k_out,
                sun_orbital: sun,
                environment: *env,
            },
        })
    }

    /// `true` if the spacecraft is in the planet's shadow (1.79).
    pub fn in_shadow(&self) -> bool {
        self.in_shadow
    }

    /// The albedo model.
    pub fn albedo_model(&self) -> AlbedoModel {
        self.model
    }

    /// The dissertation-model reflection regime of this epoch.
    pub fn reflection(&self) -> &Reflection<T> {
        &self.reflection
    }

    /// The Sun unit vector in orbital (n, r, b) components.
    pub fn sun_orbital(&self) -> Vector3<T> {
        self.sun
    }

    /// The solar flux S (W/m²).
    pub fn solar_flux_w_m2(&self) -> T {
        self.solar_flux
    }

    /// The quadrature table (empty unless the model is [`AlbedoModel::Quadrature`]).
    pub fn quadrature(&self) -> &QuadratureTable<T, Q> {
        &self.quadrature
    }

    /// The epoch's f64 quantities (θ₀, γ_S, β, k, …).
    pub fn info(&self) -> &EpochInfo {
        &self.info
    }
}

impl<T: RealField + Copy, const Q: usize> crate::integrity::Visit for EpochContext<T, Q> {
    fn visit<V: crate::integrity::Visitor>(&mut self, v: &mut V) {
        use crate::integrity::vector3;
        let EpochContext {
            sun,
            solar_flux,
            albedo,
            diffuse,
            reflection,
            in_shadow,
            ir_c1,
            ir_c2,
            model,
            quadrature,
            info: _,
        } = self;
        vector3(sun, v);
        v.real(solar_flux);
        v.real(albedo);
        let DiffuseConstants {
            sin_t0,
            cos_t0,
            theta0,
            f2_over_sin2,
            f3,
        } = diffuse;
        for x in [sin_t0, cos_t0, theta0, f2_over_sin2, f3] {
            v.real(x);
        }
        match reflection {
            Reflection::Diffuse => v.tag(0),
            Reflection::Specular { k, glint } => {
                v.tag(1);
                v.real(k);
                vector3(glint, v);
            }
            Reflection::Shadow => v.tag(2),
            Reflection::Quadrature => v.tag(3),
        }
        crate::integrity::Visit::visit(in_shadow, v);
        v.real(ir_c1);
        v.real(ir_c2);
        v.tag(match model {
            AlbedoModel::Dissertation => 0,
            AlbedoModel::Quadrature => 1,
        });
        crate::integrity::Visit::visit(quadrature, v);
    }
}
