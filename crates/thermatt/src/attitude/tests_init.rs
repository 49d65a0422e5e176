//! Tests of the closed-form initializer ([`super::init`]) and the `Smart` policy on the physical model.
//!
//! The dissertation's nine cases are replayed through `Smart` in `host-tests/tests/smart_init.rs`.

use super::init::{difference_vector, shadow_starts, triad};
use super::*;
use crate::flux::albedo::diffuse_phi2;
use crate::flux::odd::odd_vector;
use crate::flux::view_factor::{f3, f3_star, phi1, Visibility};
use crate::flux::{absorbed, cubesat6, incident, EpochContext, FluxEnvironment, FluxSample, Plate};
use crate::frames::{equatorial_to_orbital, Attitude};
use crate::planet::{Planet, SOLAR_CONSTANT_DISSERTATION_W_M2};
use nalgebra::{RealField, Vector3};
use rand_xoshiro::rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

const PI: f64 = core::f64::consts::PI;

fn uniform(rng: &mut Xoshiro256PlusPlus) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

fn unit_vector(rng: &mut Xoshiro256PlusPlus) -> Vector3<f64> {
    let z = 2.0 * uniform(rng) - 1.0;
    let a = 2.0 * PI * uniform(rng);
    let r = (1.0 - z * z).sqrt();
    Vector3::new(r * a.cos(), r * a.sin(), z)
}

fn random_attitude(rng: &mut Xoshiro256PlusPlus) -> Attitude<f64> {
    let q = [0; 4].map(|_| uniform(rng) - 0.5);
    Attitude::from_quaternion(q).unwrap()
}

fn earth() -> FluxEnvironment {
    FluxEnvironment::for_planet(&Planet::Earth.constants(), SOLAR_CONSTANT_DISSERTATION_W_M2)
}

/// A context with the Sun at angle γ_S from the radial axis, at altitude `h_km`.
fn context(gamma_s_deg: f64, h_km: f64) -> EpochContext<f64> {
    let g = gamma_s_deg.to_radians();
    let sun = Vector3::new(g.sin() * 0.6, g.cos(), g.sin() * 0.8);
    EpochContext::from_orbital_sun(&earth(), &sun, 6_371e3 + h_km * 1e3).unwrap()
}

#[test]
fn phi1_odd_part_is_sin2_theta0_cos_psi_exactly() {
    // The closed form (1.73) against the identity φ₁(c) − φ₁(−c) = c sin²θ₀ over all three ranges. 1e-14 is
    // a few ulps of φ₁ ≤ 1 (the partial range sums three O(1) terms).
    for &st in &[0.02f64, 0.3, 0.6, 0.86, 0.95, 0.999] {
        let ct = (1.0 - st * st).sqrt();
        for i in 0..=2000 {
            let c = -1.0 + 2.0 * f64::from(i) / 2000.0;
            let (plus, _, _) = phi1(c, st, ct);
            let (minus, _, _) = phi1(-c, st, ct);
            let err = plus - minus - c * st * st;
            assert!(err.abs() <= 1e-14, "sin θ₀ {st}, c {c}: error {err:e}");
        }
    }
}

/// φ₁ by brute force: (1/π) ∫_cap max(0, N·ω) dΩ over the cap of half-angle θ₀ about nadir (−y), midpoint
/// rule in (polar angle from nadir, azimuth).
fn phi1_brute(n: &Vector3<f64>, theta0: f64) -> f64 {
    let (nt, na) = (400, 800);
    let (dt, da) = (theta0 / f64::from(nt), 2.0 * PI / f64::from(na));
    let mut sum = 0.0;
    for i in 0..nt {
        let t = (f64::from(i) + 0.5) * dt;
        let (st, ct) = t.sin_cos();
        for j in 0..na {
            let a = (f64::from(j) + 0.5) * da;
            let w = Vector3::new(st * a.cos(), -ct, st * a.sin());
            sum += n.dot(&w).max(0.0) * st;
        }
    }
    sum * dt * da / PI
}

#[test]
fn phi1_odd_identity_holds_on_a_brute_force_integral_with_partial_visibility() {
    // Independent of (1.73): integrate the cap directly. Normals at ψ_n = 70°…110° are in the partial range for
    // θ₀ = 60° (π/2 ± θ₀ = 30°…150°), where the plate's horizon cuts the cap. The midpoint rule's error is
    // O(h²) ≈ 1e-5 here, and the clipped integrand's kink adds O(h); 2e-4 bounds both with margin.
    let theta0 = 60f64.to_radians();
    let st2 = theta0.sin().powi(2);
    for &psi_deg in &[0.0f64, 40.0, 70.0, 90.0, 110.0] {
        let psi = psi_deg.to_radians();
        let n = Vector3::new(psi.sin(), -psi.cos(), 0.0);
        let plus = phi1_brute(&n, theta0);
        let minus = phi1_brute(&(-n), theta0);
        let closed = phi1(psi.cos(), theta0.sin(), theta0.cos()).0;
        assert!(
            (plus - closed).abs() <= 2e-4,
            "ψ {psi_deg}: brute {plus} vs (1.73) {closed}"
        );
        let odd = plus - minus;
        assert!(
            (odd - st2 * psi.cos()).abs() <= 2e-4,
            "ψ {psi_deg}: odd part {odd} vs {}",
            st2 * psi.cos()
        );
    }
}

#[test]
fn f3_star_of_opposite_normals_sums_to_f3() {
    // (1.71): the partial-range ramps of N and −N sum to f₃; a full-range normal's opposite sees nothing.
    for &st in &[0.1f64, 0.5, 0.9] {
        let ct = (1.0 - st * st).sqrt();
        let (t0, f3v) = (st.asin(), f3(st, ct));
        for i in 0..=400 {
            let c = -1.0 + 2.0 * f64::from(i) / 400.0;
            let sum = f3_star(c, st, t0, f3v).0 + f3_star(-c, st, t0, f3v).0;
            assert!((sum - f3v).abs() <= 1e-14, "sin θ₀ {st}, c {c}: {sum} vs {f3v}");
        }
    }
}

/// q_Σ(N) for a coating on an orbital-frame normal, from the flux models.
fn absorbed_on(ctx: &EpochContext<f64>, n: &Vector3<f64>, a_s: f64, eps: f64) -> f64 {
    let i = incident(ctx, n);
    a_s * (i.direct_w_m2 + i.albedo_w_m2) + eps * i.planet_ir_w_m2
}

#[test]
fn odd_vector_is_exact_in_shadow_and_where_phi2_is_unclamped() {
    let (a_s, eps) = (0.96, 0.92);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(10);
    // Shadow (IR only): exact for every normal. 1e-10 W/m² is rounding on fluxes of ~200 W/m².
    let shadow = context(180.0, 500.0);
    assert!(shadow.in_shadow());
    let v = odd_vector(&shadow, a_s, eps);
    for _ in 0..2000 {
        let n = unit_vector(&mut rng);
        let odd = absorbed_on(&shadow, &n, a_s, eps) - absorbed_on(&shadow, &(-n), a_s, eps);
        assert!(
            (odd - n.dot(&v)).abs() <= 1e-10,
            "shadow, N {n:?}: {odd} vs {}",
            n.dot(&v)
        );
    }
    // Diffuse epochs: exact wherever neither φ₂(±N) is clamped at 0.
    for &(gamma, h) in &[(20.0, 400.0), (45.0, 800.0), (60.0, 1500.0)] {
        let ctx = context(gamma, h);
        let v = odd_vector(&ctx, a_s, eps);
        let sun = ctx.sun_orbital();
        let mut checked = 0;
        for _ in 0..2000 {
            let n = unit_vector(&mut rng);
            let unclamped = |m: &Vector3<f64>| {
                let (p, _, vis) = diffuse_phi2(&ctx.diffuse, m, &sun);
                p > 0.0 || vis == Visibility::None
            };
            if !(unclamped(&n) && unclamped(&(-n))) {
                continue;
            }
            checked += 1;
            let odd = absorbed_on(&ctx, &n, a_s, eps) - absorbed_on(&ctx, &(-n), a_s, eps);
            assert!(
                (odd - n.dot(&v)).abs() <= 1e-9,
                "γ_S {gamma}, N {n:?}: {odd} vs {}",
                n.dot(&v)
            );
        }
        // The clamp is the exception, not the rule: most normals are checked.
        assert!(checked >= 1000, "γ_S {gamma}: only {checked} normals unclamped");
    }
}

#[test]
fn triad_recovers_a_rotation_from_two_vector_pairs() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    for _ in 0..200 {
        let att = random_attitude(&mut rng);
        let a = att.matrix_a();
        let (r1, r2) = (unit_vector(&mut rng), unit_vector(&mut rng));
        let t = triad(&(a * r1), &(a * r2), &r1, &r2).unwrap();
        // Orthonormal frames built from exact pairs: rounding only.
        assert!((t - a).abs().max() <= 1e-12, "{t} vs {a}");
    }
    let x = Vector3::new(1.0, 0.0, 0.0);
    assert!(triad(&x, &(x * 2.0), &x, &Vector3::y()).is_none(), "parallel body pair");
}

#[test]
fn shadow_closed_form_inverts_pitch_and_roll_with_yaw_held() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(12);
    let nadir = Vector3::new(0.0, -1.0, 0.0);
    for k in 0..500 {
        // A nadir odd vector (Earth) and, every other case, a tilted one (a planet with φ₂-type IR).
        let v = if k % 2 == 0 {
            nadir * 150.0
        } else {
            Vector3::new(0.3, -1.0, 0.2) * 120.0
        };
        let pitch = (uniform(&mut rng) - 0.5) * PI * 0.999;
        let roll = (uniform(&mut rng) - 0.5) * 2.0 * PI;
        let truth = Attitude::new(pitch, 0.0, roll).unwrap();
        let d = truth.matrix_a() * v;
        let scan = shadow_starts(&d, &v).unwrap();
        let best = scan
            .starts
            .iter()
            .flatten()
            .map(|s| s.rotation_angle_to(&truth))
            .fold(f64::INFINITY, f64::min);
        // Closed form: atan2/acos rounding, amplified near the pitch limits.
        assert!(best <= 1e-6, "({pitch}, 0, {roll}): {best} rad");
        assert!(scan.starts.iter().flatten().all(|s| s.yaw == 0.0));
    }
}

#[test]
fn difference_vector_is_the_pair_difference_on_the_cube() {
    let ctx = context(30.0, 500.0);
    let plates = cubesat6::<f64>();
    let model = PlateModel::new(&ctx, &plates);
    let q = [700.0, 10.0, 300.0, 5.0, 160.0, 40.0];
    let d = difference_vector(&model, &q).unwrap();
    let expected = Vector3::new(700.0 - 5.0, 10.0 - 160.0, 300.0 - 40.0);
    assert!((d - expected).norm() <= 1e-10, "{d} vs {expected}");
}

/// Fluxes of `plates` at `truth` in epoch `ctx`, with optional relative noise.
fn measure<T: RealField + Copy>(ctx: &EpochContext<T>, plates: &[Plate<T>; 6], truth: &Attitude<T>) -> [T; 6] {
    let mut out = [FluxSample::<T>::default(); 6];
    absorbed(ctx, plates, truth, &mut out).unwrap();
    out.map(|s| s.absorbed_w_m2)
}

fn smart(k: usize) -> RestartConfig<f64> {
    RestartConfig {
        policy: Policy::Smart { restarts: k },
        ..RestartConfig::default()
    }
}

#[test]
fn faithful_is_the_default_policy() {
    assert_eq!(RestartConfig::<f64>::default().policy, Policy::Faithful);
    assert_eq!(Policy::default(), Policy::Faithful);
}

#[test]
fn smart_k0_recovers_random_lit_geometries() {
    // Noise-free, random lit LEO epochs and attitudes: the initializer plus one or two descents reaches the
    // truth, with no random restart in most cases. This is the
    // quick in-crate version of the 10 000-geometry study (crates/thermatt-cli/examples/smart_study.rs).
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(13);
    let plates = cubesat6::<f64>();
    let (mut tried, mut fell_back, mut missed) = (0, 0, 0);
    while tried < 100 {
        let sun = unit_vector(&mut rng);
        let h = 300e3 + 1200e3 * uniform(&mut rng);
        let ctx = EpochContext::from_orbital_sun(&earth(), &sun, 6_371e3 + h).unwrap();
        if ctx.in_shadow() {
            continue;
        }
        tried += 1;
        let truth = random_attitude(&mut rng);
        let q = measure(&ctx, &plates, &truth);
        let model = PlateModel::new(&ctx, &plates);
        let problem = Problem::new(&model, &q).unwrap();
        let sol = solve(&problem, &smart(0), &[], &mut rng).unwrap();
        fell_back += usize::from(sol.fell_back);
        let err = sol.attitude.rotation_angle_to(&truth).to_degrees();
        // The study's success: the truth's basin (1°), or a fit within the ambiguity floor (1 W²/m⁴ per sensor)
        // of the truth's J = 0.
        if !(err <= 1.0 || sol.cost <= 6.0) {
            missed += 1;
        }
    }
    // Over 2000 such geometries 1.1 % were missed by k = 0 (a nearby minimum of the piecewise model, often at
    // a specular fall-back jump); 3 of 100 bounds that with margin and still fails if the initializer breaks.
    assert!(missed <= 3, "{missed} of 100 missed");
    // The fall-back exists for the rare poor residual; noise-free it should almost never run.
    assert!(fell_back <= 2, "{fell_back} of 100 fell back");
}

#[test]
fn smart_in_f32_reaches_the_truth() {
    // Case 2.1's epoch (as the benchmark builds it), f32: 0.05° is the issue-4 f32 requirement.
    let deg = PI / 180.0;
    let b = equatorial_to_orbital(40.0 * deg, 50.0 * deg, 81.0 * deg);
    let ctx = EpochContext::<f32>::new(&earth(), &b, &Vector3::new(1.0, 0.0, 0.0), 6_371e3 + 406.458e3).unwrap();
    let plates = cubesat6::<f32>();
    let truth = Attitude::<f32>::from_degrees(50.0, 50.0, 50.0).unwrap();
    let q = measure(&ctx, &plates, &truth);
    let model = PlateModel::new(&ctx, &plates);
    let problem = Problem::new(&model, &q).unwrap();
    let cfg = RestartConfig::<f32> {
        policy: Policy::Smart { restarts: 0 },
        ..RestartConfig::default()
    };
    let sol = solve(&problem, &cfg, &[], &mut Xoshiro256PlusPlus::seed_from_u64(1)).unwrap();
    let err = sol.attitude.rotation_angle_to(&truth).to_degrees();
    assert!(err <= 0.05, "f32 off by {err}°");
    assert!(!sol.fell_back);
}

/// The physical model without the initializer's geometry (as any other [`FluxModel`] by default).
struct NoHint<'a>(PlateModel<'a, f64>);

impl FluxModel<f64> for NoHint<'_> {
    fn sensor_count(&self) -> usize {
        self.0.sensor_count()
    }
    fn evaluate(&self, a: &Attitude<f64>, f: &mut [f64], j: &mut [[f64; 3]]) -> Result<(), AttitudeError> {
        self.0.evaluate(a, f, j)
    }
    fn normal(&self, sensor: usize) -> Option<Vector3<f64>> {
        self.0.normal(sensor)
    }
}

#[test]
fn smart_falls_back_without_a_hint_and_on_a_poor_residual() {
    let ctx = context(40.0, 500.0);
    let plates = cubesat6::<f64>();
    let truth = Attitude::from_degrees(20.0, 70.0, 10.0).unwrap();
    let q = measure(&ctx, &plates, &truth);
    let cfg = RestartConfig {
        restarts: 30,
        ..smart(2)
    };
    // No hint: k = 2 random starts, then the 30 fall-back restarts.
    let plain = PlateModel::new(&ctx, &plates);
    let model = NoHint(plain);
    let problem = Problem::new(&model, &q).unwrap();
    let sol = solve(&problem, &cfg, &[], &mut Xoshiro256PlusPlus::seed_from_u64(3)).unwrap();
    assert!(!sol.initialized && sol.fell_back);
    assert_eq!(sol.restarts, 32);
    assert!(matches!(
        initial_attitude(&problem, &InitConfig::default(), true),
        Err(AttitudeError::InitUnavailable { .. })
    ));
    // A measurement no attitude explains (one face tripled): the residual check fails and the restarts run.
    let mut bad = q;
    // Opposite faces both brightly lit: no attitude has that.
    bad[0] = 1500.0;
    bad[3] = 1500.0;
    let problem = Problem::new(&plain, &bad).unwrap();
    let sol = solve(&problem, &cfg, &[], &mut Xoshiro256PlusPlus::seed_from_u64(3)).unwrap();
    let scale: f64 = bad.iter().map(|x| x * x).sum();
    assert!(
        (sol.cost / scale).sqrt() > 0.1,
        "the corrupted measurement fits too well"
    );
    assert!(sol.initialized && sol.fell_back);
    assert!(sol.restarts >= 32);
}

#[test]
fn smart_uses_far_fewer_evaluations_than_faithful() {
    let ctx = context(40.0, 500.0);
    let plates = cubesat6::<f64>();
    let truth = Attitude::from_degrees(-40.0, 0.0, 110.0).unwrap();
    let q = measure(&ctx, &plates, &truth);
    let model = PlateModel::new(&ctx, &plates);
    let problem = Problem::new(&model, &q).unwrap();
    let faithful = solve(
        &problem,
        &RestartConfig::default(),
        &[],
        &mut Xoshiro256PlusPlus::seed_from_u64(4),
    )
    .unwrap();
    let sol = solve(&problem, &smart(0), &[], &mut Xoshiro256PlusPlus::seed_from_u64(4)).unwrap();
    assert!(sol.attitude.rotation_angle_to(&faithful.attitude) < 1e-6);
    // 1000 restarts use ~20 000 evaluations; the initializer's two scans (2 × 36 samples, each with a
    // Gauss–Newton step) plus up to 4 + 6 short descents, about 250 (the study's mean is 245).
    assert!(sol.evaluations <= 400, "{} evaluations", sol.evaluations);
    assert!(
        faithful.evaluations > 20 * sol.evaluations,
        "{} vs {}",
        faithful.evaluations,
        sol.evaluations
    );
}
