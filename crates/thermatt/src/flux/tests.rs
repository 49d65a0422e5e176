//! Tests of the flux models: brute-force verification of φ₁ and the quadrature, analytic gradients against
//! central differences, physical sanity checks and bad input.

extern crate std;

use super::brute_force::view_factors;
use super::view_factor::{f3_star, phi1};
use super::*;
use crate::planet::{Planet, SOLAR_CONSTANT_DISSERTATION_W_M2};
use core::f64::consts::{FRAC_PI_2, PI};
use nalgebra::Vector3;
use proptest::prelude::*;

const RBAR: f64 = 6_377e3;
const R_MEAN: f64 = 6_371e3;
const S0: f64 = SOLAR_CONSTANT_DISSERTATION_W_M2;

fn earth() -> FluxEnvironment {
    FluxEnvironment::for_planet(&Planet::Earth.constants(), S0)
}

fn ctx_at<T: RealField + Copy>(env: &FluxEnvironment, sun_orb: Vector3<f64>, altitude_m: f64) -> EpochContext<T> {
    EpochContext::from_orbital_sun(env, &sun_orb, R_MEAN + altitude_m).unwrap()
}

/// A unit normal at nadir angle ψ_n and azimuth `az` about r̂.
fn normal_at(psi: f64, az: f64) -> Vector3<f64> {
    Vector3::new(psi.sin() * az.cos(), -psi.cos(), psi.sin() * az.sin())
}

/// Deterministic pseudo-random numbers for the brute-force sweeps (SplitMix64).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn unit(&mut self) -> Vector3<f64> {
        let z = 2.0 * self.next() - 1.0;
        let a = 2.0 * PI * self.next();
        let r = (1.0 - z * z).sqrt();
        Vector3::new(r * a.cos(), z, r * a.sin())
    }
}

// ---------------------------------------------------------------------------------------------------------------
// φ₁ against brute force.

#[test]
fn phi1_matches_brute_force_at_all_altitudes_and_tilts() {
    // Requirement: 1e-4 absolute. The midpoint rule's own error is O(h²): with 400 × 800 cells the worst
    // difference is 2.2e-5, with 1600 × 3200 it drops to 1.4e-6 (measured once), so the closed form (1.73)
    // agrees to ≤ 1.4e-6 and the 1e-4 test has a 5× margin at the resolution kept for speed.
    let mut worst = 0.0f64;
    let mut rng = Rng(1);
    for &h_km in &[300.0, 500.0, 1000.0, 5000.0, 20000.0, 36000.0] {
        let r = R_MEAN + h_km * 1e3;
        let st = RBAR / r;
        let ct = (1.0 - st * st).sqrt();
        let t0 = st.asin();
        // Full visibility, the partial range densely (incl. near both ends), and none.
        let mut psis = std::vec![0.0, 0.5 * (FRAC_PI_2 - t0), FRAC_PI_2 - t0 - 1e-3];
        for k in 0..=8 {
            psis.push(FRAC_PI_2 - t0 + 2.0 * t0 * (f64::from(k) + 0.5) / 9.0);
        }
        psis.push(FRAC_PI_2 + t0 + 1e-3);
        for psi in psis {
            let n = normal_at(psi, 2.0 * PI * rng.next());
            let (exact, _, _) = phi1(psi.cos(), st, ct);
            let (bf, _) = view_factors([n.x, n.y, n.z], [0.0, 1.0, 0.0], st, 400);
            let err = (exact - bf).abs();
            worst = worst.max(err);
            assert!(err < 1e-4, "h = {h_km} km, ψ_n = {psi}: φ₁ = {exact}, brute force {bf}");
        }
    }
    std::println!("φ₁ vs brute force: worst |error| = {worst:.2e}");
}

// ---------------------------------------------------------------------------------------------------------------
// Quadrature albedo against brute force.

#[test]
fn quadrature_albedo_matches_brute_force() {
    // Requirement: ≤ 0.5 % relative where φ₂ > 1 % (flux above 1 % of A_α S). The brute force at 400 × 800
    // is good to ~1e-5 absolute (see above), i.e. ≤ 0.1 % of the smallest value tested.
    let env = earth().with_albedo_model(AlbedoModel::Quadrature);
    let mut rng = Rng(7);
    let (mut worst, mut tested) = (0.0f64, 0);
    for case in 0..300 {
        let h = (300e3f64.ln() + (36000e3f64.ln() - 300e3f64.ln()) * rng.next()).exp();
        let sun = rng.unit();
        let mut n = rng.unit();
        if n.y > 0.2 {
            n.y = -n.y; // most plates should see the planet
        }
        let ctx = match EpochContext::<f64>::from_orbital_sun(&env, &sun, R_MEAN + h) {
            Ok(c) => c,
            Err(e) => panic!("{e}"),
        };
        let (q, _) = ctx.quadrature().phi2(&n);
        let st = RBAR / (R_MEAN + h);
        let (_, bf) = view_factors([n.x, n.y, n.z], [sun.x, sun.y, sun.z], st, 400);
        if bf > 0.01 {
            tested += 1;
            let rel = (q - bf).abs() / bf;
            worst = worst.max(rel);
            assert!(rel < 5e-3, "case {case}: h = {h}, quadrature {q}, brute force {bf}");
        } else {
            // Below the threshold: still close in absolute terms.
            assert!((q - bf).abs() < 1e-3, "case {case}: {q} vs {bf}");
        }
    }
    assert!(tested >= 100, "only {tested} cases above the threshold");
    std::println!("quadrature vs brute force: {tested} cases, worst relative error {worst:.2e}");
}

#[test]
fn dissertation_phi2_is_exact_for_a_nadir_plate_under_a_fully_lit_cap() {
    // With no terminator in view cos Ψ₀ is linear in the surface normal, and for a nadir plate φ₂ = f₂ cos γ_S
    // exactly; the brute force confirms (1.70) and (1.68) there. 500 km: the cap reaches α_max = 22°, so the
    // cap is fully lit for γ_S < 68°.
    let st = RBAR / (R_MEAN + 500e3);
    for &gs_deg in &[0.0f64, 20.0, 45.0, 60.0] {
        let gs = gs_deg.to_radians();
        let sun = Vector3::new(gs.sin(), gs.cos(), 0.0);
        let ctx = ctx_at::<f64>(&earth(), sun, 500e3);
        let n = Vector3::new(0.0, -1.0, 0.0);
        let (p2, _, _) = albedo::diffuse_phi2(&ctx.diffuse, &n, &ctx.sun);
        let (_, bf) = view_factors([0.0, -1.0, 0.0], [sun.x, sun.y, sun.z], st, 400);
        assert!((p2 - bf).abs() < 2e-5, "γ_S = {gs_deg}: {p2} vs {bf}");
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Physical sanity.

fn zero_attitude() -> Attitude<f64> {
    Attitude::new(0.0, 0.0, 0.0).unwrap()
}

#[test]
fn plate_facing_the_sun_gets_s() {
    let sun = Vector3::new(0.6, 0.8, 0.0);
    let ctx = ctx_at::<f64>(&earth(), sun, 500e3);
    // A = I at zero attitude, so N_orb = N_C.
    let plate = Plate::new(sun, 1.0, 0.0).unwrap();
    let mut out = [FluxSample::default()];
    absorbed(&ctx, &[plate], &zero_attitude(), &mut out).unwrap();
    assert!((out[0].direct_w_m2 - S0).abs() < 1e-9 * S0);
}

#[test]
fn nadir_plate_at_500_km_gets_the_uniform_ir() {
    // q_e = (1 − A)/4 · S · sin²θ₀ for a nadir plate (φ₁ = sin²θ₀, full range of (1.73)).
    let ctx = ctx_at::<f64>(&earth(), Vector3::new(1.0, 0.0, 0.0), 500e3);
    let plate = Plate::new(Vector3::new(0.0, -1.0, 0.0), 0.96, 0.92).unwrap();
    let mut out = [FluxSample::default()];
    absorbed(&ctx, &[plate], &zero_attitude(), &mut out).unwrap();
    let st = RBAR / (R_MEAN + 500e3);
    let expected = (1.0 - 0.35) / 4.0 * S0 * st * st;
    assert!((out[0].planet_ir_w_m2 - expected).abs() < 1e-9 * expected);
    // ≈ 196 W/m², the familiar order of Earth IR at LEO.
    assert!((190.0..200.0).contains(&expected), "{expected}");
}

#[test]
fn in_shadow_only_planet_ir_remains() {
    for model in [AlbedoModel::Dissertation, AlbedoModel::Quadrature] {
        let env = earth().with_albedo_model(model);
        let ctx = ctx_at::<f64>(&env, Vector3::new(0.05, -1.0, 0.0), 500e3);
        assert!(ctx.in_shadow());
        let sensors = cubesat6::<f64>();
        let mut out = [FluxSample::default(); 6];
        let mut rng = Rng(3);
        for _ in 0..50 {
            let att = Attitude::new(PI * (rng.next() - 0.5), 2.0 * PI * rng.next(), 2.0 * PI * rng.next()).unwrap();
            absorbed(&ctx, &sensors, &att, &mut out).unwrap();
            let mut ir_total = 0.0;
            for s in &out {
                assert_eq!(s.direct_w_m2, 0.0);
                assert_eq!(s.albedo_w_m2, 0.0);
                assert_eq!(s.albedo_regime, AlbedoRegime::Shadow);
                assert!((s.absorbed_w_m2 - 0.92 * s.planet_ir_w_m2).abs() < 1e-12);
                ir_total += s.planet_ir_w_m2;
            }
            assert!(ir_total > 0.0);
        }
    }
}

#[test]
fn regimes_follow_the_epoch_and_the_plate() {
    // γ_S = 30°: diffuse. Zenith-facing plate: not visible.
    let gs = 30f64.to_radians();
    let ctx = ctx_at::<f64>(&earth(), Vector3::new(gs.sin(), gs.cos(), 0.0), 500e3);
    assert_eq!(*ctx.reflection(), Reflection::Diffuse);
    assert_eq!(
        incident(&ctx, &Vector3::new(0.0, -1.0, 0.0)).albedo_regime,
        AlbedoRegime::Diffuse
    );
    assert_eq!(
        incident(&ctx, &Vector3::new(0.0, 1.0, 0.0)).albedo_regime,
        AlbedoRegime::NotVisible
    );
    // γ_S = 80°: specular; a nadir plate sees the glint, a plate tilted 80° away from the Sun's side does not.
    let gs = 80f64.to_radians();
    let ctx = ctx_at::<f64>(&earth(), Vector3::new(gs.sin(), gs.cos(), 0.0), 500e3);
    let Reflection::Specular { glint, k } = *ctx.reflection() else {
        panic!("expected specular")
    };
    assert!(k > 0.0 && glint.x > 0.0 && glint.y < 0.0);
    let nadir = incident(&ctx, &Vector3::new(0.0, -1.0, 0.0));
    assert_eq!(nadir.albedo_regime, AlbedoRegime::Specular);
    assert!((nadir.albedo_w_m2 - 0.35 * S0 * k * (-glint.y)).abs() < 1e-9);
    let away = incident(&ctx, &normal_at(100f64.to_radians(), PI));
    assert_eq!(away.albedo_regime, AlbedoRegime::DiffuseFallback);
}

#[test]
fn three_d_specular_incidence_equals_the_printed_formula_in_the_sun_plane() {
    // SPEC §4: cos = cos ψ_n cos(2β − γ_S) + sin ψ_n cos δ_S sin(2β − γ_S); with δ_S = 0 this is (1.75),
    // cos(ψ_n − (2β − γ_S)). Check both the in-plane case and a δ_S = 90° case (cos = cos ψ_n cos η).
    let gs = 100f64.to_radians();
    let ctx = ctx_at::<f64>(&earth(), Vector3::new(gs.sin(), gs.cos(), 0.0), 800e3);
    let beta = ctx.info().beta_rad.unwrap();
    let k = ctx.info().k.unwrap();
    let eta = 2.0 * beta - gs;
    let a_s = 0.35 * S0;
    for &psi_deg in &[0.0f64, 20.0, 50.0] {
        let psi = psi_deg.to_radians();
        let inplane = incident(&ctx, &normal_at(psi, 0.0));
        assert!((inplane.albedo_w_m2 - a_s * k * (psi - eta).cos()).abs() < 1e-9);
        let side = incident(&ctx, &normal_at(psi, FRAC_PI_2));
        assert!((side.albedo_w_m2 - a_s * k * psi.cos() * eta.cos()).abs() < 1e-9);
    }
}

#[test]
fn values_are_continuous_across_the_visibility_ranges() {
    // φ₁ is C¹ and f₃* continuous: crossing ψ_n = π/2 ± θ₀ must not jump the IR or the diffuse albedo.
    let gs = 40f64.to_radians();
    let ctx = ctx_at::<f64>(&earth(), Vector3::new(gs.sin(), gs.cos(), 0.0), 700e3);
    let t0 = ctx.info().theta0_rad;
    for edge in [FRAC_PI_2 - t0, FRAC_PI_2 + t0] {
        let a = incident(&ctx, &normal_at(edge - 1e-9, 0.3));
        let b = incident(&ctx, &normal_at(edge + 1e-9, 0.3));
        assert!((a.planet_ir_w_m2 - b.planet_ir_w_m2).abs() < 1e-5);
        assert!((a.albedo_w_m2 - b.albedo_w_m2).abs() < 1e-5);
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Bad input.

#[test]
fn bad_calls_are_typed_errors() {
    let ctx = ctx_at::<f64>(&earth(), Vector3::new(1.0, 0.0, 0.0), 500e3);
    let sensors = cubesat6::<f64>();
    let mut out = [FluxSample::default(); 5];
    assert_eq!(
        absorbed(&ctx, &sensors, &zero_attitude(), &mut out),
        Err(FluxError::LengthMismatch { sensors: 6, outputs: 5 })
    );
    assert_eq!(
        absorbed(&ctx, &[], &zero_attitude(), &mut []),
        Err(FluxError::EmptySensorList)
    );
    let nan_att = Attitude {
        pitch: f64::NAN,
        yaw: 0.0,
        roll: 0.0,
    };
    let mut out6 = [FluxSample::default(); 6];
    assert!(matches!(
        absorbed(&ctx, &sensors, &nan_att, &mut out6),
        Err(FluxError::NonFiniteAttitude { .. })
    ));
    let (mut q, mut j) = ([0.0; 6], [[0.0; 3]; 5]);
    assert!(absorbed_with_jacobian(&ctx, &sensors, &zero_attitude(), &mut q, &mut j).is_err());
}

#[test]
fn bad_epochs_are_typed_errors() {
    let env = earth();
    let s = Vector3::new(1.0, 0.0, 0.0);
    let e = EpochContext::<f64>::from_orbital_sun(&env, &s, 6_000e3).unwrap_err();
    assert_eq!(
        e,
        FluxError::InsidePlanet {
            radius_m: 6_000e3,
            reflecting_radius_m: RBAR
        }
    );
    assert!(EpochContext::<f64>::from_orbital_sun(&env, &s, f64::NAN).is_err());
    assert_eq!(
        EpochContext::<f64>::from_orbital_sun(&env, &Vector3::zeros(), 7e6).unwrap_err(),
        FluxError::DegenerateSunVector { norm: 0.0 }
    );
    let mut bad = env;
    bad.solar_flux_w_m2 = -1.0;
    assert!(matches!(
        EpochContext::<f64>::from_orbital_sun(&bad, &s, 7e6),
        Err(FluxError::InvalidSolarFlux { .. })
    ));
    let mut bad = env;
    bad.albedo = 1.2;
    assert_eq!(
        EpochContext::<f64>::from_orbital_sun(&bad, &s, 7e6).unwrap_err(),
        FluxError::AlbedoOutOfRange { albedo: 1.2 }
    );
    let mut bad = env;
    bad.ir = PlanetIr::Mixed {
        night_w_m2: -1.0,
        day_w_m2: 0.0,
    };
    assert!(matches!(
        EpochContext::<f64>::from_orbital_sun(&bad, &s, 7e6),
        Err(FluxError::InvalidIrConstants { .. })
    ));
    let not_rot = nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 1.0);
    assert!(matches!(
        EpochContext::<f64>::new(&env, &not_rot, &s, 7e6),
        Err(FluxError::NotARotation { .. })
    ));
    // And the happy path through B agrees with the orbital form.
    let b = crate::frames::equatorial_to_orbital(0.5, 0.9, 1.3);
    let via_b = EpochContext::<f64>::new(&env, &b, &s, 7e6).unwrap();
    let direct = EpochContext::<f64>::from_orbital_sun(&env, &(b * s), 7e6).unwrap();
    assert!((via_b.sun_orbital() - direct.sun_orbital()).norm() < 1e-15);
}

// ---------------------------------------------------------------------------------------------------------------
// Gradients against central differences.

/// Band (in cosine units, ≈ radians of normal motion) kept clear around every kink of the model. A central
/// difference with step h moves the normal by ≤ h (each Euler-angle partial is a unit-rate rotation), and
/// every kink function below is O(1)-Lipschitz in N, so any band ≫ h suffices; 1e-4 is 100 h.
const KINK_BAND: f64 = 1e-4;

/// The distance of `n` (orbital frame) from the nearest kink of the model at this epoch, counting only the kinks
/// of terms that are active at this epoch.
fn kink_distance(ctx: &EpochContext<f64>, n: &Vector3<f64>) -> f64 {
    let mut d = f64::INFINITY;
    let shadow = ctx.in_shadow();
    if !shadow {
        d = d.min(n.dot(&ctx.sun_orbital()).abs());
    }
    let st = ctx.diffuse.sin_t0;
    let c = -n.y;
    d = d.min((c - st).abs()).min((c + st).abs());
    let visible = c > -st;
    let phi2_used = ctx.ir_c2 != 0.0 || !shadow;
    if visible && phi2_used {
        match ctx.albedo_model() {
            AlbedoModel::Dissertation => {
                // The raw (unclamped) diffuse φ₂, for its clamp at 0.
                let (p1, _, _) = phi1(c, st, ctx.diffuse.cos_t0);
                let (f3s, _) = f3_star(c, st, ctx.diffuse.theta0, ctx.diffuse.f3);
                let s = ctx.sun_orbital();
                let raw = ctx.diffuse.f2_over_sin2 * s.y * p1 + f3s * (n.x * s.x + n.z * s.z);
                d = d.min(raw.abs());
            }
            AlbedoModel::Quadrature => d = d.min(ctx.quadrature().kink_distance(n)),
        }
    }
    if let Reflection::Specular { glint, .. } = ctx.reflection() {
        d = d.min(n.dot(glint).abs());
    }
    d
}

fn absorbed_one<T: RealField + Copy>(ctx: &EpochContext<T>, plate: &Plate<T>, att: [T; 3]) -> FluxSample<T> {
    let mut out = [FluxSample::default()];
    absorbed(
        ctx,
        core::slice::from_ref(plate),
        &Attitude::new(att[0], att[1], att[2]).unwrap(),
        &mut out,
    )
    .unwrap();
    out[0]
}

fn central_difference(ctx: &EpochContext<f64>, plate: &Plate<f64>, att: [f64; 3], h: f64) -> [f64; 3] {
    let mut g = [0.0; 3];
    for (i, gi) in g.iter_mut().enumerate() {
        let (mut p, mut m) = (att, att);
        p[i] += h;
        m[i] -= h;
        *gi = (absorbed_one(ctx, plate, p).absorbed_w_m2 - absorbed_one(ctx, plate, m).absorbed_w_m2) / (2.0 * h);
    }
    g
}

fn environment(model: u8, ir: u8) -> FluxEnvironment {
    let mut env = earth().with_albedo_model(if model == 0 {
        AlbedoModel::Dissertation
    } else {
        AlbedoModel::Quadrature
    });
    env.ir = match ir {
        0 => PlanetIr::Uniform,
        1 => PlanetIr::Insolation,
        _ => PlanetIr::mars(),
    };
    env
}

fn unit_vec() -> impl Strategy<Value = Vector3<f64>> {
    (-1.0f64..1.0, 0.0..2.0 * PI).prop_map(|(z, a)| {
        let r = (1.0 - z * z).sqrt();
        Vector3::new(r * a.cos(), z, r * a.sin())
    })
}

fn attitude() -> impl Strategy<Value = [f64; 3]> {
    (-FRAC_PI_2..FRAC_PI_2, -PI..PI, -PI..PI).prop_map(|(a, b, c)| [a, b, c])
}

fn altitude() -> impl Strategy<Value = f64> {
    (300e3f64.ln()..36000e3f64.ln()).prop_map(f64::exp)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    /// f64: |g − fd| ≤ 1e-6 (|g| + S), S the solar flux as the natural W/m²-per-rad scale. The central
    /// difference with h = 1e-6 has truncation ~h² q''' ≲ 1e-9 S and rounding ~ε q/h ≈ 2e-10 S.
    #[test]
    fn gradient_matches_central_differences_f64(
        sun in unit_vec(), n_c in unit_vec(), att in attitude(), h in altitude(), model in 0u8..2, ir in 0u8..3,
    ) {
        let env = environment(model, ir);
        let ctx = ctx_at::<f64>(&env, sun, h);
        let plate = Plate::new(n_c, 0.96, 0.92).unwrap();
        let sample = absorbed_one(&ctx, &plate, att);
        prop_assume!(kink_distance(&ctx, &sample.normal_orbital) > KINK_BAND);
        let fd = central_difference(&ctx, &plate, att, 1e-6);
        for (g, f) in sample.gradient_w_m2_per_rad.iter().zip(fd) {
            prop_assert!((g - f).abs() <= 1e-6 * (g.abs() + S0), "analytic {:?} vs fd {:?}", sample.gradient_w_m2_per_rad, fd);
        }
    }

    /// f32 analytic gradient against the f64 central difference: |g₃₂ − fd₆₄| ≤ 5e-6 (|g| + S), about 40 ulps of
    /// f32 (ε = 1.2e-7): the chain (A and its partials, N, ~30 operations of the models, the epoch constants
    /// rounded to f32) is well conditioned, and the measured worst is 1.7e-7 (`gradient_error_statistics`). The
    /// band is 1e-3 because f32 rounding of N (~1e-7) and of the stored constants must not flip a branch.
    #[test]
    fn gradient_f32_matches_f64_central_differences(
        sun in unit_vec(), n_c in unit_vec(), att in attitude(), h in altitude(), model in 0u8..2, ir in 0u8..3,
    ) {
        let env = environment(model, ir);
        let ctx64 = ctx_at::<f64>(&env, sun, h);
        let ctx32 = ctx_at::<f32>(&env, sun, h);
        let plate64 = Plate::new(n_c, 0.96, 0.92).unwrap();
        let plate32 = Plate::new(n_c.map(|v| v as f32), 0.96f32, 0.92).unwrap();
        let s64 = absorbed_one(&ctx64, &plate64, att);
        prop_assume!(kink_distance(&ctx64, &s64.normal_orbital) > 1e-3);
        let s32 = absorbed_one(&ctx32, &plate32, att.map(|v| v as f32));
        let fd = central_difference(&ctx64, &plate64, att, 1e-6);
        for (g, f) in s32.gradient_w_m2_per_rad.iter().zip(fd) {
            let g = f64::from(*g);
            prop_assert!((g - f).abs() <= 5e-6 * (g.abs() + S0), "f32 {:?} vs fd {:?}", s32.gradient_w_m2_per_rad, fd);
        }
        prop_assert!((f64::from(s32.absorbed_w_m2) - s64.absorbed_w_m2).abs() <= 2e-5 * S0);
    }

    /// Never negative, never NaN, for any valid input, including extreme radii (from a rounding error above the
    /// reflecting surface to f64::MAX), Sun exactly along ±r̂, huge angles, A_α ∈ [0, 1] and S up to 1e5 W/m².
    #[test]
    fn fluxes_are_finite_and_non_negative_for_extreme_inputs(
        sun in prop_oneof![unit_vec(), Just(Vector3::new(0.0, 1.0, 0.0)), Just(Vector3::new(0.0, -1.0, 0.0)),
                            Just(Vector3::new(1.0, 0.0, 0.0))],
        n_c in prop_oneof![unit_vec(), Just(Vector3::new(0.0, -1.0, 0.0)), Just(Vector3::new(1.0, 0.0, 0.0))],
        att in prop_oneof![attitude(), (-1e6f64..1e6, -1e6f64..1e6, -1e6f64..1e6).prop_map(|(a, b, c)| [a, b, c])],
        radius in prop_oneof![Just(RBAR * (1.0 + 1e-15)), Just(RBAR + 1.0), (RBAR.ln()..1e300f64.ln()).prop_map(f64::exp), Just(f64::MAX)],
        albedo in 0.0f64..=1.0, flux in prop_oneof![Just(0.0), 0.0f64..1e5], model in 0u8..2, ir in 0u8..3,
    ) {
        let mut env = environment(model, ir);
        env.albedo = albedo;
        env.solar_flux_w_m2 = flux;
        let Ok(ctx64) = EpochContext::<f64>::from_orbital_sun(&env, &sun, radius) else {
            // Only a radius rounding onto R̄ may be rejected.
            prop_assert!(radius <= RBAR * (1.0 + 1e-15));
            return Ok(());
        };
        let ctx32 = EpochContext::<f32>::from_orbital_sun(&env, &sun, radius).unwrap();
        let s64 = absorbed_one(&ctx64, &Plate::new(n_c, 0.96, 0.92).unwrap(), att);
        let s32 = absorbed_one(&ctx32, &Plate::new(n_c.map(|v| v as f32), 0.96, 0.92).unwrap(), att.map(|v| v as f32));
        for v in [s64.direct_w_m2, s64.albedo_w_m2, s64.planet_ir_w_m2, s64.absorbed_w_m2] {
            prop_assert!(v.is_finite() && v >= 0.0, "{:?}", s64);
        }
        for v in [s32.direct_w_m2, s32.albedo_w_m2, s32.planet_ir_w_m2, s32.absorbed_w_m2] {
            prop_assert!(v.is_finite() && v >= 0.0, "{:?}", s32);
        }
        prop_assert!(s64.gradient_w_m2_per_rad.iter().all(|g| g.is_finite()));
        prop_assert!(s32.gradient_w_m2_per_rad.iter().all(|g| g.is_finite()));
    }
}

#[test]
fn edge_on_plate_at_the_largest_radius_is_finite() {
    // ψ_n = 90° exactly at r = f64::MAX: the partial range of (1.73) with sin θ₀ ~ 1e-302.
    for model in [AlbedoModel::Dissertation, AlbedoModel::Quadrature] {
        let env = environment(model as u8, 2);
        let ctx = EpochContext::<f64>::from_orbital_sun(&env, &Vector3::new(0.6, 0.8, 0.0), f64::MAX).unwrap();
        let inc = incident(&ctx, &Vector3::new(1.0, 0.0, 0.0));
        for v in [inc.direct_w_m2, inc.albedo_w_m2, inc.planet_ir_w_m2] {
            assert!(v.is_finite() && v >= 0.0);
        }
        assert!(inc.d_planet_ir.iter().chain(inc.d_albedo.iter()).all(|g| g.is_finite()));
    }
}

#[test]
fn planet_ir_types_for_a_nadir_plate_under_the_zenith_sun() {
    // Nadir plate, Sun at zenith, whole cap lit: φ₁ = sin²θ₀ and φ₂ = f₂(θ₀) exactly, so
    // type 1: (1 − A)S/4 · sin²θ₀; type 2: (1 − A) S f₂; type 3: C₁ sin²θ₀ + C₂ f₂ (1.80–1.82).
    let n = Vector3::new(0.0, -1.0, 0.0);
    for planet in [Planet::Venus, Planet::Moon, Planet::Mars] {
        let c = planet.constants();
        let s_flux = S0 / (c.mean_distance_au * c.mean_distance_au);
        let env = FluxEnvironment::for_planet(&c, s_flux);
        let r = c.mean_radius_m + 400e3;
        let ctx = EpochContext::<f64>::from_orbital_sun(&env, &Vector3::new(0.0, 1.0, 0.0), r).unwrap();
        let st = c.reflecting_radius_m / r;
        let f2 = ctx.info().f2;
        let expected = match planet {
            Planet::Venus => (1.0 - c.albedo) / 4.0 * s_flux * st * st,
            Planet::Moon => (1.0 - c.albedo) * s_flux * f2,
            _ => super::planet_ir::mars_c1_w_m2() * st * st + super::planet_ir::mars_c2_w_m2() * f2,
        };
        let got = incident(&ctx, &n).planet_ir_w_m2;
        assert!(
            (got - expected).abs() < 1e-9 * expected,
            "{planet:?}: {got} vs {expected}"
        );
        // And the quadrature model's φ₂ gives the same within its accuracy (5e-5 relative at low altitude).
        let ctx_q = EpochContext::<f64>::from_orbital_sun(
            &env.with_albedo_model(AlbedoModel::Quadrature),
            &Vector3::new(0.0, 1.0, 0.0),
            r,
        )
        .unwrap();
        let got_q = incident(&ctx_q, &n).planet_ir_w_m2;
        assert!(
            (got_q - expected).abs() < 2e-4 * expected,
            "{planet:?} quadrature: {got_q} vs {expected}"
        );
    }
}

#[test]
fn errors_display_their_values() {
    use core::fmt::Write;
    struct Buf([u8; 256], usize);
    impl Write for Buf {
        fn write_str(&mut self, s: &str) -> core::fmt::Result {
            for b in s.bytes() {
                if self.1 < self.0.len() {
                    self.0[self.1] = b;
                    self.1 += 1;
                }
            }
            Ok(())
        }
    }
    let cases: [(FluxError, &str); 5] = [
        (FluxError::DegenerateNormal { norm: 0.0 }, "norm 0"),
        (FluxError::AbsorptivityOutOfRange { absorptivity: 1.5 }, "1.5"),
        (FluxError::LengthMismatch { sensors: 6, outputs: 5 }, "6 sensors but 5"),
        (
            FluxError::InsidePlanet {
                radius_m: 6e6,
                reflecting_radius_m: 6.377e6,
            },
            "6000000 m",
        ),
        (FluxError::EmptySensorList, "empty"),
    ];
    for (e, needle) in cases {
        let mut b = Buf([0; 256], 0);
        write!(b, "{e}").unwrap();
        let text = core::str::from_utf8(&b.0[..b.1]).unwrap();
        assert!(text.contains(needle), "{text}");
    }
}

#[test]
fn jacobian_form_agrees_with_samples() {
    let ctx = ctx_at::<f64>(&earth(), Vector3::new(0.3, 0.5, 0.8), 600e3);
    let sensors = cubesat6::<f64>();
    let att = Attitude::from_degrees(20.0, 70.0, 10.0).unwrap();
    let mut out = [FluxSample::default(); 6];
    absorbed(&ctx, &sensors, &att, &mut out).unwrap();
    let (mut q, mut j) = ([0.0; 6], [[0.0; 3]; 6]);
    absorbed_with_jacobian(&ctx, &sensors, &att, &mut q, &mut j).unwrap();
    for ((s, qi), ji) in out.iter().zip(q).zip(j) {
        assert_eq!(s.absorbed_w_m2, qi);
        assert_eq!(s.gradient_w_m2_per_rad, ji);
    }
}

#[test]
fn gradient_error_statistics() {
    // The same comparison as the property tests over a fixed sample, to report the measured worst errors and
    // the fraction of samples inside the kink band.
    let mut rng = Rng(11);
    let (mut worst64, mut worst32, mut excluded, total) = (0.0f64, 0.0f64, 0usize, 2000usize);
    for i in 0..total {
        let env = environment((i % 2) as u8, (i % 3) as u8);
        let h = (300e3f64.ln() + (36000e3f64.ln() - 300e3f64.ln()) * rng.next()).exp();
        let sun = rng.unit();
        let n_c = rng.unit();
        let att = [
            PI * (rng.next() - 0.5),
            PI * (2.0 * rng.next() - 1.0),
            PI * (2.0 * rng.next() - 1.0),
        ];
        let ctx = ctx_at::<f64>(&env, sun, h);
        let ctx32 = ctx_at::<f32>(&env, sun, h);
        let plate = Plate::new(n_c, 0.96, 0.92).unwrap();
        let plate32 = Plate::new(n_c.map(|v| v as f32), 0.96f32, 0.92).unwrap();
        let s = absorbed_one(&ctx, &plate, att);
        let kd = kink_distance(&ctx, &s.normal_orbital);
        if kd <= KINK_BAND {
            excluded += 1;
            continue;
        }
        let fd = central_difference(&ctx, &plate, att, 1e-6);
        for (g, f) in s.gradient_w_m2_per_rad.iter().zip(fd) {
            worst64 = worst64.max((g - f).abs() / (g.abs() + S0));
        }
        if kd > 1e-3 {
            let s32 = absorbed_one(&ctx32, &plate32, att.map(|v| v as f32));
            for (g, f) in s32.gradient_w_m2_per_rad.iter().zip(fd) {
                let g = f64::from(*g);
                worst32 = worst32.max((g - f).abs() / (g.abs() + S0));
            }
        }
    }
    std::println!(
        "gradient vs central differences: f64 worst {worst64:.2e}, f32 worst {worst32:.2e} (of |g| + S); \
         {excluded}/{total} samples inside the 1e-4 kink band"
    );
    assert!(worst64 < 1e-6 && worst32 < 5e-6);
    assert!(excluded < total / 20, "kink band excludes too much: {excluded}");
}

#[test]
fn compact_context_matches_the_full_one_and_refuses_quadrature() {
    // The compact context is the full one without the quadrature table: the dissertation model must give
    // bit-identical fluxes and gradients.
    let env = earth();
    let sun = Vector3::new(0.3, -0.5, 0.812_403_840_463_596).normalize();
    let full: EpochContext<f32> = ctx_at(&env, sun, 500e3);
    let compact: CompactEpochContext<f32> = EpochContext::from_orbital_sun(&env, &sun, R_MEAN + 500e3).unwrap();
    let plates = cubesat6::<f32>();
    let att = crate::frames::Attitude::from_degrees(20.0f32, 70.0, 10.0).unwrap();
    let (mut a, mut b) = ([FluxSample::default(); 6], [FluxSample::default(); 6]);
    absorbed(&full, &plates, &att, &mut a).unwrap();
    absorbed(&compact, &plates, &att, &mut b).unwrap();
    assert_eq!(a, b);
    assert!(core::mem::size_of::<CompactEpochContext<f32>>() < 512);
    assert!(core::mem::size_of::<EpochContext<f32>>() > 6000);
    let quad = env.with_albedo_model(AlbedoModel::Quadrature);
    assert!(matches!(
        CompactEpochContext::<f32>::from_orbital_sun(&quad, &sun, R_MEAN + 500e3),
        Err(FluxError::QuadratureUnavailable { capacity: 0, .. })
    ));
}
