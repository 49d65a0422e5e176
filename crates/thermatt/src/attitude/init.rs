//! A closed-form initial attitude from the pair-difference ("odd part") of the measured fluxes, so that a cold
//! solve needs a few descents instead of the dissertation's 1000 random restarts (issue 10; not in the
//! dissertation, see `docs/INIT.md`).
//!
//! ## The odd-part identity
//!
//! Every flux term the models use is, on a plate with orbital-frame unit normal N, either a clipped cosine
//! toward a fixed direction, q = C max(0, N·u), or an integral of clipped cosines over the visible planet cap,
//! q = ∫ L(ω) max(0, N·ω) dΩ. Because max(0, x) − max(0, −x) = x, the **odd part** of each is linear in N:
//!
//! ```text
//! q(N) − q(−N) = N · v,      v = C u   or   v = ∫ L(ω) ω dΩ.
//! ```
//!
//! * **Direct sunlight** (1.40): v = S ŝ.
//! * **Planet IR of a uniformly emitting sphere** (1.73, type 1): φ₁(N) = (1/π) ∫_cap max(0, N·ω) dΩ over the
//!   cap of half-angle θ₀ about nadir n̂. Its first moment is ∫_cap ω dΩ = n̂ · 2π ∫₀^θ₀ cos θ sin θ dθ
//!   = π sin²θ₀ n̂, hence **φ₁(N) − φ₁(−N) = sin²θ₀ (N·n̂)** exactly, whether N sees the whole cap, part of
//!   it or none. In the variable c = cos ψ_n of (1.73) this reads φ₁(c) − φ₁(−c) = c sin²θ₀; the tests check
//!   it on the closed form and on a brute-force integral.
//! * **Diffuse albedo** (1.68): φ₂ = (f₂/sin²θ₀) cos γ_S φ₁ + f₃* (N·ŝ_h), with ŝ_h = (s_n, 0, s_b) the Sun's
//!   horizontal part. The first term is odd through the φ₁ identity; for the second, f₃*(c) + f₃*(−c) = f₃
//!   for every c (1.71: the two partial-range ramps sum to f₃, and a full-range normal's opposite sees
//!   nothing). So, before the clamp φ₂ ≥ 0, φ₂(N) − φ₂(−N) = N · (f₂ cos γ_S n̂ + f₃ ŝ_h).
//! * **Specular albedo** (1.74): v = A_α S k d̂ (glint direction), except that the face turned away from the
//!   glint falls back to diffuse (§1.4.2), which this vector ignores.
//! * **Lambertian quadrature albedo**: linear by construction; v is read off by probing the six orbital axes.
//!
//! With q_Σ = A_S (q_S + q_R) + ε q_e (3.1) and one coating on every plate, the body-frame pair difference
//! **d = A v** (v in orbital components, A of (1.14)), exact up to the φ₂ clamp and the specular fall-back.
//!
//! ## The algorithm
//!
//! 1. **Difference vector.** Fit q_m ≈ c₀ + N_m·w over all sensors by least squares (4 unknowns); d = 2w. For
//!    a layout of opposite pairs (the cube) this is exactly d_i = q(+e_i) − q(−e_i); for other layouts it is the
//!    best linear fit.
//! 2. **Two of three angles.** d = A v fixes the rotation except for a turn about d. The Sun and nadir body
//!    vectors lie on cones about d̂ at their known angles from v̂; for each azimuth φ of a sampled set (36, 10°
//!    apart, by default) the
//!    attitude follows by **TRIAD** from the primary pair (d̂ ↔ v̂) and a secondary pair on the cone.
//! 3. **The third angle.** The pair sums (the even part: |N·ŝ|, the view-factor sums) select φ: the scan keeps
//!    the local minima of J over φ.
//! 4. **Albedo iteration.** At the best scan attitude the model's own difference vector is compared with A v;
//!    the mismatch (φ₂ clamp, specular fall-back) is subtracted from the measured d and the scan repeated.
//! 5. **Shadow.** Only planet IR remains and d = ε c₁ sin²θ₀ (A n̂): the body nadir vector is d̂ and, with yaw
//!    held at 0, pitch and roll follow in closed form (yaw is unobservable, §2.3).
//!
//! The starts are then refined by the conjugate-direction descent ([`super::solve`] with
//! [`super::Policy::Smart`]), which adds a few jitter descents around the refined best (±10° per angle), checks
//! the residual and falls back to random restarts when it is poor.
//!
//! Cost: two scans of 36 samples with one Gauss–Newton step each (≈ 150 model evaluations), then the descents; a
//! cold `Smart` solve with k = 0 averages 245 evaluations noise-free against 20 701 for 1000 random restarts
//! (`docs/INIT.md`).

use super::descent::gauss_newton_step;
use super::problem::{to_f64, FluxModel, Problem};
use super::AttitudeError;
use crate::frames::Attitude;
use nalgebra::{convert, Matrix3, Matrix4, RealField, Vector3, Vector4};

/// The most starting attitudes one initialization returns.
pub const MAX_INIT_STARTS: usize = 4;
/// The most azimuth samples of the scan.
pub const MAX_AZIMUTH_SAMPLES: usize = 72;

/// What the initializer needs to know about the flux model at this epoch, in orbital (n, r, b) components.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitGeometry<T> {
    /// The odd-part vector v (W/m²): q_Σ(N) − q_Σ(−N) = N·v for a unit orbital-frame normal N (see the module
    /// docs and [`crate::flux::odd::odd_vector`]), exact up to the φ₂ clamp and the specular fall-back.
    pub odd_orbital: Vector3<T>,
    /// The Sun unit vector ŝ.
    pub sun_orbital: Vector3<T>,
    /// In the planet's shadow (1.79): no direct or reflected sunlight.
    pub in_shadow: bool,
}

/// Nadir n̂ = −r̂ in orbital components (the orbital frame's r axis is radial, SPEC §2).
pub fn nadir_orbital<T: RealField + Copy>() -> Vector3<T> {
    Vector3::new(T::zero(), -T::one(), T::zero())
}

/// Settings of the initializer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitConfig<T> {
    /// Azimuth samples of the scan about d̂ (capped at [`MAX_AZIMUTH_SAMPLES`]).
    pub azimuth_samples: usize,
    /// Local minima of the scan returned as starts (capped at [`MAX_INIT_STARTS`]).
    pub starts: usize,
    /// Albedo iterations: re-estimate d after subtracting the modelled non-linear remainder.
    pub albedo_iterations: usize,
    /// Take one Gauss–Newton step from every scan sample and score the better point (doubles the scan's
    /// evaluations; makes the scan robust to a tilted family).
    pub gauss_newton_scan: bool,
    /// Local descents from the refined best with each angle moved by ±[`InitConfig::jitter_rad`]: up to 6 (3
    /// angles × 2 signs; 4 with yaw held). They step over a nearby false minimum of the piecewise model (a plate
    /// at the specular fall-back jump or the Sun's terminator) that the initial descent can stop at.
    pub jitter_starts: usize,
    /// The jitter angle (rad).
    pub jitter_rad: T,
    /// The residual check: the initialized solution is accepted when √(J / Σ q_m²) ≤ this; otherwise
    /// [`super::Policy::Smart`] falls back to random restarts.
    pub residual_tolerance: T,
}

impl<T: RealField + Copy> Default for InitConfig<T> {
    /// 36 azimuths (10°), 4 starts, 1 albedo iteration, a Gauss–Newton step per sample, 6 jitter starts at
    /// 10°, residual tolerance 0.1.
    ///
    /// 10° samples: over 10 000 noise-free random geometries, 36 samples reach 99.90 % of Faithful 1000's
    /// basins against 99.79 % with 24 (15°), for +52 evaluations (`docs/INIT.md` §3). 0.1 relative RMS is over three times the 3 % flux-recovery error the method is specified for
    /// (SPEC §1), so a right basin passes with noise, while the distinct minima of J seen in the replays fit
    /// far worse.
    fn default() -> Self {
        InitConfig {
            azimuth_samples: 36,
            starts: 4,
            albedo_iterations: 1,
            gauss_newton_scan: true,
            jitter_starts: 6,
            jitter_rad: convert(10f64.to_radians()),
            residual_tolerance: convert(0.1),
        }
    }
}

/// The initializer's output: starting attitudes for the descent and the body vectors found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Initial<T> {
    /// Starting attitudes (the corrected scan's minima best first, then the first scan's best); `count` of them
    /// are valid.
    pub starts: [Option<Attitude<T>>; MAX_INIT_STARTS],
    /// Number of valid starts.
    pub count: usize,
    /// J at each start (W²/m⁴).
    pub costs: [T; MAX_INIT_STARTS],
    /// The body-frame difference vector d (W/m²) after the albedo iterations.
    pub difference_body: Vector3<T>,
    /// |d| / |v|: 1 when the measurement matches the model's scale (a coarse consistency check).
    pub scale_ratio: T,
    /// The Sun unit vector in body components at the best start, `None` in shadow.
    pub sun_body: Option<Vector3<T>>,
    /// The nadir unit vector in body components at the best start.
    pub nadir_body: Vector3<T>,
    /// Model evaluations used.
    pub evaluations: usize,
    /// The shadow branch was taken (nadir only, yaw held).
    pub shadow: bool,
}

impl<T: RealField + Copy> Initial<T> {
    /// The valid starts, best first.
    pub fn starts(&self) -> impl Iterator<Item = &Attitude<T>> {
        self.starts.iter().flatten()
    }
}

/// TRIAD: the rotation A (orbital → body, v_body = A v_orb, as (1.14)) with A r̂₁ = b̂₁ exactly and A r₂ in the
/// plane of b̂₁, b₂. `None` when a pair is parallel or zero.
pub fn triad<T: RealField + Copy>(
    b1: &Vector3<T>,
    b2: &Vector3<T>,
    r1: &Vector3<T>,
    r2: &Vector3<T>,
) -> Option<Matrix3<T>> {
    let eps: T = convert(1e-9);
    let frame = |v1: &Vector3<T>, v2: &Vector3<T>| -> Option<Matrix3<T>> {
        let t1 = v1.try_normalize(eps)?;
        let t2 = t1.cross(v2).try_normalize(eps)?;
        let t3 = t1.cross(&t2);
        Some(Matrix3::from_columns(&[t1, t2, t3]))
    };
    let mb = frame(b1, b2)?;
    let mr = frame(r1, r2)?;
    Some(mb * mr.transpose())
}

/// The least-squares fit q_m ≈ c₀ + N_m·w over all sensors; returns d = 2w (W/m²), the pair difference of a
/// cube (step 1 of the module docs).
///
/// Errors: a model without normals, or normals for which [1, Nᵀ] does not have rank 4 (fewer than four
/// sensors, or all normals in one plane through a common offset).
pub fn difference_vector<T: RealField + Copy, M: FluxModel<T>>(
    model: &M,
    flux_w_m2: &[T],
) -> Result<Vector3<T>, AttitudeError> {
    let mut normal = Matrix4::<T>::zeros();
    let mut rhs = Vector4::<T>::zeros();
    for (m, &q) in flux_w_m2.iter().enumerate() {
        let n = model.normal(m).ok_or(AttitudeError::InitUnavailable {
            what: "the model gives no sensor normals",
            value: m as f64,
        })?;
        let x = Vector4::new(T::one(), n.x, n.y, n.z);
        normal += x * x.transpose();
        rhs += x * q;
    }
    let chol = normal.cholesky().ok_or(AttitudeError::InitUnavailable {
        what: "sensor normals do not support the linear fit [1, N]",
        value: flux_w_m2.len() as f64,
    })?;
    let sol = chol.solve(&rhs);
    let two: T = convert(2.0);
    let d = Vector3::new(sol.y, sol.z, sol.w) * two;
    if d.iter().all(|v| v.is_finite()) {
        Ok(d)
    } else {
        Err(AttitudeError::NonFiniteStep)
    }
}

/// A unit vector at angle α (cos α = `cos_a`) from the unit axis `axis`, at azimuth φ about it.
fn cone<T: RealField + Copy>(axis: &Vector3<T>, cos_a: T, phi: T) -> Vector3<T> {
    let sin_a = (T::one() - cos_a * cos_a).max(T::zero()).sqrt();
    // A perpendicular from the coordinate axis least aligned with `axis`.
    let (ax, ay, az) = (axis.x.abs(), axis.y.abs(), axis.z.abs());
    let o = T::zero();
    let l = T::one();
    let e = if ax <= ay && ax <= az {
        Vector3::new(l, o, o)
    } else if ay <= az {
        Vector3::new(o, l, o)
    } else {
        Vector3::new(o, o, l)
    };
    let u = axis.cross(&e).try_normalize(T::default_epsilon()).unwrap_or(e);
    let w = axis.cross(&u);
    let (sp, cp) = phi.sin_cos();
    *axis * cos_a + (u * cp + w * sp) * sin_a
}

/// The orbital unit axis least aligned with `v`: the TRIAD secondary, never parallel to the primary.
fn least_aligned_axis<T: RealField + Copy>(v: &Vector3<T>) -> Vector3<T> {
    let (o, l) = (T::zero(), T::one());
    let (ax, ay, az) = (v.x.abs(), v.y.abs(), v.z.abs());
    if ax <= ay && ax <= az {
        Vector3::new(l, o, o)
    } else if ay <= az {
        Vector3::new(o, l, o)
    } else {
        Vector3::new(o, o, l)
    }
}

/// The scan of step 2–3: attitudes with A v̂ = d̂ at `samples` azimuths, their J, and up to `keep` local
/// minima over the circle, best first.
pub(super) struct Scan<T> {
    pub(super) starts: [Option<Attitude<T>>; MAX_INIT_STARTS],
    pub(super) costs: [T; MAX_INIT_STARTS],
    pub(super) count: usize,
    pub(super) evaluations: usize,
}

fn scan<T: RealField + Copy, M: FluxModel<T>>(
    problem: &Problem<'_, T, M>,
    d_body: &Vector3<T>,
    v_orb: &Vector3<T>,
    samples: usize,
    keep: usize,
    gauss_steps: bool,
) -> Result<Scan<T>, AttitudeError> {
    let samples = samples.clamp(3, MAX_AZIMUTH_SAMPLES);
    let keep = keep.clamp(1, MAX_INIT_STARTS);
    let eps: T = convert(1e-9);
    let unavailable = |what| AttitudeError::InitUnavailable {
        what,
        value: to_f64(d_body.norm()),
    };
    let d = d_body
        .try_normalize(eps)
        .ok_or(unavailable("the difference vector is zero"))?;
    let v = v_orb
        .try_normalize(eps)
        .ok_or(unavailable("the model's odd-part vector is zero"))?;
    let r2 = least_aligned_axis(&v);
    let cos_a = v.dot(&r2);
    let mut atts = [Attitude {
        pitch: T::zero(),
        yaw: T::zero(),
        roll: T::zero(),
    }; MAX_AZIMUTH_SAMPLES];
    let mut costs = [T::max_value().unwrap_or(T::one()); MAX_AZIMUTH_SAMPLES];
    let step = T::two_pi() / convert(samples as f64);
    let mut evaluations = 0usize;
    for (k, (att, cost)) in atts.iter_mut().zip(costs.iter_mut()).take(samples).enumerate() {
        let phi = step * convert(k as f64);
        let b2 = cone(&d, cos_a, phi);
        let a = triad(&d, &b2, &v, &r2).ok_or(unavailable("TRIAD pair is degenerate"))?;
        *att = Attitude::from_matrix_a_unchecked(&a);
        evaluations += 1;
        let Ok(e) = problem.evaluate(att) else {
            continue;
        };
        *cost = e.cost;
        // One Gauss–Newton step per sample absorbs the small tilt of the family (noise in d, the model's
        // non-linear remainder), so that J along the scan measures the azimuth, not the tilt.
        if gauss_steps {
            if let Some(step) = gauss_newton_step(&e, [true; 3]) {
                if let Ok(trial) = Attitude::new(att.pitch + step.x, att.yaw + step.y, att.roll + step.z) {
                    let trial = trial.reduced();
                    evaluations += 1;
                    if let Ok(te) = problem.evaluate(&trial) {
                        if te.cost < *cost {
                            *att = trial;
                            *cost = te.cost;
                        }
                    }
                }
            }
        }
    }
    // Local minima on the circle, then the best `keep` of them.
    let mut out = Scan {
        starts: [None; MAX_INIT_STARTS],
        costs: [T::zero(); MAX_INIT_STARTS],
        count: 0,
        evaluations,
    };
    let at = |k: usize| costs.get(k % samples).copied().unwrap_or(T::zero());
    for k in 0..samples {
        let c = at(k);
        if !(c <= at(k + samples - 1) && c <= at(k + 1)) {
            continue;
        }
        let Some(&att) = atts.get(k) else { continue };
        // Insert sorted by cost, dropping the worst when full.
        let mut pos = out.count;
        while pos > 0 && out.costs.get(pos - 1).is_some_and(|&p| c < p) {
            pos -= 1;
        }
        if pos >= keep {
            continue;
        }
        let last = out.count.min(keep - 1);
        let mut j = last;
        while j > pos {
            out.starts.swap(j, j - 1);
            out.costs.swap(j, j - 1);
            j -= 1;
        }
        if let (Some(s), Some(sc)) = (out.starts.get_mut(pos), out.costs.get_mut(pos)) {
            *s = Some(att);
            *sc = c;
        }
        out.count = (out.count + 1).min(keep);
    }
    Ok(out)
}

/// The shadow branch (step 5): with yaw held at 0, A(ϑ, 0, γ) = R_x(γ) R_z(ϑ) must carry v̂ to d̂.
///
/// The x component is invariant under R_x, so (R_z(ϑ) v̂)_x = cos ϑ v_x + sin ϑ v_y = d_x, i.e.
/// ϑ = μ ± acos(d_x/ρ) with v_x + i v_y = ρ e^{iμ}; then γ turns (u_y, u_z) = (R_z(ϑ) v̂)_{y,z} onto (d_y, d_z):
/// γ = atan2(u_z d_y − u_y d_z, u_y d_y + u_z d_z). For v̂ = n̂ this is ϑ = asin(−d_x), γ = atan2(d_z, −d_y).
/// Only the roots with ϑ ∈ [−90°, 90°] keep yaw at 0.
pub(super) fn shadow_starts<T: RealField + Copy>(
    d_body: &Vector3<T>,
    v_orb: &Vector3<T>,
) -> Result<Scan<T>, AttitudeError> {
    let eps: T = convert(1e-9);
    let unavailable = |what| AttitudeError::InitUnavailable {
        what,
        value: to_f64(d_body.norm()),
    };
    let d = d_body
        .try_normalize(eps)
        .ok_or(unavailable("the difference vector is zero"))?;
    let v = v_orb
        .try_normalize(eps)
        .ok_or(unavailable("the model's odd-part vector is zero"))?;
    let rho = v.x.hypot(v.y);
    if !(rho > eps) {
        return Err(unavailable("the odd-part vector is along b: pitch is not fixed by it"));
    }
    let mu = v.y.atan2(v.x);
    let delta = (d.x / rho).clamp(-T::one(), T::one()).acos();
    let mut out = Scan {
        starts: [None; MAX_INIT_STARTS],
        costs: [T::zero(); MAX_INIT_STARTS],
        count: 0,
        evaluations: 0,
    };
    let half = T::frac_pi_2();
    for sign in [T::one(), -T::one()] {
        let pitch = crate::frames::wrap_pi(mu + delta * sign);
        if !(pitch >= -half && pitch <= half) {
            continue;
        }
        let (sp, cp) = pitch.sin_cos();
        let (uy, uz) = (-sp * v.x + cp * v.y, v.z);
        let roll = (uz * d.y - uy * d.z).atan2(uy * d.y + uz * d.z);
        let att = Attitude {
            pitch,
            yaw: T::zero(),
            roll,
        };
        let duplicate = out
            .starts
            .iter()
            .flatten()
            .any(|s| s.rotation_angle_to(&att) < eps.sqrt());
        if duplicate {
            continue;
        }
        if let Some(slot) = out.starts.get_mut(out.count) {
            *slot = Some(att);
            out.count += 1;
        }
    }
    if out.count == 0 {
        return Err(unavailable("no pitch in range carries the odd-part vector to d"));
    }
    Ok(out)
}

/// The closed-form initial attitude (module docs): starting attitudes for the descent, best J first.
///
/// `yaw_free = false` (shadow) takes the nadir-only branch with yaw held at 0.
///
/// Errors: [`AttitudeError::InitUnavailable`] when the model gives no [`InitGeometry`] or normals, the layout
/// does not support the linear fit, or a vector is degenerate; model errors propagate.
pub fn initial_attitude<T: RealField + Copy, M: FluxModel<T>>(
    problem: &Problem<'_, T, M>,
    config: &InitConfig<T>,
    yaw_free: bool,
) -> Result<Initial<T>, AttitudeError> {
    let model = problem.model();
    let geometry = model.init_geometry().ok_or(AttitudeError::InitUnavailable {
        what: "the flux model gives no initializer geometry",
        value: 0.0,
    })?;
    let v = geometry.odd_orbital;
    let measured_d = difference_vector(model, problem.measured())?;
    let shadow = geometry.in_shadow || !yaw_free;
    let mut d = measured_d;
    let mut evaluations = 0usize;
    let mut result = if shadow {
        shadow_starts(&d, &v)?
    } else {
        scan(
            problem,
            &d,
            &v,
            config.azimuth_samples,
            config.starts,
            config.gauss_newton_scan,
        )?
    };
    evaluations += result.evaluations;
    if shadow {
        for (start, cost) in result.starts.iter().zip(result.costs.iter_mut()) {
            if let Some(s) = start {
                *cost = problem.evaluate(s)?.cost;
                evaluations += 1;
            }
        }
    } else {
        for _ in 0..config.albedo_iterations {
            let Some(Some(best)) = result.starts.first().copied() else {
                break;
            };
            // The model's own difference vector at the estimate, against the linear part A v: their mismatch is
            // the non-linear remainder (φ₂ clamp, specular fall-back), removed from the measured d.
            let e = problem.evaluate(&best)?;
            evaluations += 1;
            let flux = e.flux.get(..e.count).unwrap_or(&[]);
            let d_model = difference_vector(model, flux)?;
            let remainder = d_model - best.matrix_a() * v;
            d = measured_d - remainder;
            let again = scan(
                problem,
                &d,
                &v,
                config.azimuth_samples,
                config.starts,
                config.gauss_newton_scan,
            )?;
            evaluations += again.evaluations;
            // Keep the corrected scan's minima, plus the first scan's best if there is room and it differs.
            let mut merged = again;
            let merge_rad: T = convert(1e-3);
            let present = merged
                .starts
                .iter()
                .flatten()
                .any(|s| s.rotation_angle_to(&best) < merge_rad);
            if !present && merged.count < MAX_INIT_STARTS {
                if let (Some(s), Some(c)) = (merged.starts.get_mut(merged.count), merged.costs.get_mut(merged.count)) {
                    *s = Some(best);
                    *c = result.costs.first().copied().unwrap_or(e.cost);
                    merged.count += 1;
                }
            }
            merged.evaluations = 0;
            result = merged;
        }
    }
    let best = result
        .starts
        .first()
        .copied()
        .flatten()
        .ok_or(AttitudeError::InitUnavailable {
            what: "the scan found no start",
            value: 0.0,
        })?;
    let a = best.matrix_a();
    let v_norm = v.norm();
    Ok(Initial {
        starts: result.starts,
        count: result.count,
        costs: result.costs,
        difference_body: d,
        scale_ratio: if v_norm > T::zero() {
            measured_d.norm() / v_norm
        } else {
            T::zero()
        },
        sun_body: (!geometry.in_shadow).then(|| a * geometry.sun_orbital),
        nadir_body: a * nadir_orbital::<T>(),
        evaluations,
        shadow,
    })
}
