//! Window-fit tests on the physical plate model over simulated passes of the dissertation's case-1 orbit.

extern crate std;

use super::*;
use crate::attitude::{Loss, NoiseModel, PlateModel};
use crate::epoch::EpochGeometry;
use crate::flux::{cubesat6, EpochContext, FluxEnvironment, Plate};
use crate::orbit::{KeplerOrbit, OrbitElements};
use crate::planet::{Planet, SOLAR_CONSTANT_DISSERTATION_W_M2};
use crate::sun::{FluxDistance, SunModel};
use rand_xoshiro::rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::vec::Vec;

/// A simulated pass: per-epoch contexts, B matrices and times.
pub(crate) struct Pass {
    pub contexts: Vec<EpochContext<f64>>,
    pub b: Vec<Matrix3<f64>>,
    pub times: Vec<f64>,
    pub plates: [Plate<f64>; 6],
}

/// Case 1 of the dissertation (500 km circular, Ω = 30°, i = 20°, Δt = 0, fixtures/dissertation/case-1-3.toml)
/// starting at argument of latitude `u0_deg`, sampled every `step_s` for `duration_s`.
pub(crate) fn case1_pass(u0_deg: f64, duration_s: f64, step_s: f64) -> Pass {
    let orbit = KeplerOrbit::new(
        OrbitElements::from_km_deg(500.0, 500.0, 30.0, 20.0, 0.0),
        &Planet::Earth.constants(),
    )
    .unwrap();
    let t0 = orbit.time_since_node_at_arg_latitude(u0_deg.to_radians()).unwrap();
    let mut pass = Pass {
        contexts: Vec::new(),
        b: Vec::new(),
        times: Vec::new(),
        plates: cubesat6(),
    };
    let steps = (duration_s / step_s).round() as usize;
    for i in 0..=steps {
        let t = i as f64 * step_s;
        let state = orbit.state_at_time_since_node(t0 + t).unwrap();
        let sun = SunModel::Equinox {
            days_since_vernal_equinox: t / 86400.0,
        }
        .geometry(Planet::Earth)
        .unwrap();
        let g = EpochGeometry::new(
            Planet::Earth,
            &state,
            &sun,
            SOLAR_CONSTANT_DISSERTATION_W_M2,
            FluxDistance::Mean,
        )
        .unwrap();
        let env = FluxEnvironment::for_planet(&g.planet_constants, g.solar_flux_w_m2);
        pass.contexts
            .push(EpochContext::new(&env, &g.b_matrix, &g.sun_eq, g.radius_m).unwrap());
        pass.b.push(g.b_matrix);
        pass.times.push(t);
    }
    pass
}

/// The truth at epoch k by the documented mapping A_k = P_k A_r M_k (written out here independently of
/// [`Window::attitude_at`]).
pub(crate) fn truth_at(pass: &Pass, motion: &Motion<f64>, truth_ref: &Attitude<f64>, k: usize) -> Attitude<f64> {
    let dt = pass.times[k] - pass.times[0];
    let p = Rotation3::from_scaled_axis(-(motion.body_rate_rad_s * dt)).into_inner();
    let m = match motion.frame {
        Frame::Inertial => pass.b[0] * pass.b[k].transpose(),
        Frame::Orbital => Matrix3::identity(),
    };
    Attitude::from_matrix_a(&(p * truth_ref.matrix_a() * m)).unwrap()
}

pub(crate) fn gaussian(rng: &mut Xoshiro256PlusPlus) -> f64 {
    let u = |r: &mut Xoshiro256PlusPlus| ((r.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
    let (u1, u2) = (u(rng), u(rng));
    (-2.0 * u1.ln()).sqrt() * (2.0 * core::f64::consts::PI * u2).cos()
}

/// Fluxes at the truth of every epoch, plus noise σ = noise.sigma(q_true) · N(0, 1) when `rng` is given; returns
/// (measured, σ) per epoch.
pub(crate) fn measure(
    pass: &Pass,
    motion: &Motion<f64>,
    truth_ref: &Attitude<f64>,
    noise: &NoiseModel<f64>,
    mut rng: Option<&mut Xoshiro256PlusPlus>,
) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let mut meas = Vec::new();
    let mut sig = Vec::new();
    for k in 0..pass.times.len() {
        let model = PlateModel::new(&pass.contexts[k], &pass.plates);
        let mut q = [0.0; 6];
        let mut j = [[0.0; 3]; 6];
        model
            .evaluate(&truth_at(pass, motion, truth_ref, k), &mut q, &mut j)
            .unwrap();
        let s: Vec<f64> = q.iter().map(|&v| noise.sigma(v)).collect();
        let m: Vec<f64> = q
            .iter()
            .zip(&s)
            .map(|(&v, &sd)| match rng.as_deref_mut() {
                Some(r) => v + sd * gaussian(r),
                None => v,
            })
            .collect();
        meas.push(m);
        sig.push(s);
    }
    (meas, sig)
}

pub(crate) fn models(pass: &Pass) -> Vec<PlateModel<'_, f64>> {
    pass.contexts.iter().map(|c| PlateModel::new(c, &pass.plates)).collect()
}

pub(crate) fn epochs<'a>(
    pass: &Pass,
    models: &'a [PlateModel<'a, f64>],
    meas: &'a [Vec<f64>],
    sig: &'a [Vec<f64>],
) -> Vec<WindowEpoch<'a, f64, PlateModel<'a, f64>>> {
    (0..models.len())
        .map(|k| WindowEpoch {
            model: &models[k],
            measured_w_m2: &meas[k],
            sigma_w_m2: &sig[k],
            time_s: pass.times[k],
            equatorial_to_orbital: pass.b[k],
        })
        .collect()
}

fn truth_1_3() -> Attitude<f64> {
    Attitude::from_degrees(-40.0, 0.0, 110.0).unwrap()
}

fn noise3() -> NoiseModel<f64> {
    NoiseModel::new(0.03, 0.5).unwrap()
}

#[test]
fn noise_free_windows_recover_the_truth_in_every_mode() {
    let pass = case1_pass(0.0, 300.0, 30.0);
    let truth = truth_1_3();
    let rate = Vector3::new(0.4_f64, -0.25, 0.15).map(f64::to_radians);
    for motion in [Motion::inertial(), Motion::orbital(), Motion::rate(rate)] {
        let (meas, sig) = measure(&pass, &motion, &truth, &noise3(), None);
        let ms = models(&pass);
        let ep = epochs(&pass, &ms, &meas, &sig);
        let window = Window::new(&ep, motion, 0).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let fit = window.fit(&WindowConfig::default(), &[], &mut rng).unwrap();
        let err = fit.attitude.rotation_angle_to(&truth).to_degrees();
        // 0.01° is the requirement; noise-free, the optimum is the truth to the solver's tolerance.
        assert!(err < 0.01, "{motion:?}: {err}° off, fit {fit:?}");
        assert!(fit.cost < 1e-8, "{motion:?}: J_w = {}", fit.cost);
        assert_eq!(fit.measurements, 6 * pass.times.len());
        // The mapping agrees with the test's own A_k = P_k A_r M_k at the last epoch.
        let last = pass.times.len() - 1;
        let mapped = window.attitude_at(&truth, last).unwrap();
        assert!(mapped.rotation_angle_to(&truth_at(&pass, &motion, &truth, last)) < 1e-10);
        let back = window.reference_from(&mapped, last).unwrap();
        assert!(back.rotation_angle_to(&truth) < 1e-10);
    }
}

#[test]
fn window_gradient_matches_central_differences() {
    let pass = case1_pass(10.0, 300.0, 60.0);
    let truth = truth_1_3();
    let motion = Motion::rate(Vector3::new(0.2_f64, 0.1, -0.3).map(f64::to_radians));
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let (meas, sig) = measure(&pass, &motion, &truth, &noise3(), Some(&mut rng));
    let ms = models(&pass);
    let ep = epochs(&pass, &ms, &meas, &sig);
    let window = Window::new(&ep, motion, 2).unwrap();
    // Away from the truth so that the gradient is not ~0; includes a point near gimbal lock (cos ϑ ≈ 2e-5 <
    // ε^¼), where the finite-difference fall-back runs.
    let points = [
        Attitude::from_degrees(-30.0_f64, 20.0, 100.0).unwrap(),
        Attitude::from_degrees(25.0_f64, -140.0, 40.0).unwrap(),
        Attitude::new(core::f64::consts::FRAC_PI_2 - 2e-5, 0.3, 1.0).unwrap(),
    ];
    for loss in [Loss::LeastSquares, Loss::huber(), Loss::cauchy()] {
        for p in &points {
            let a = p.matrix_a();
            let e = window.evaluate_matrix(&a, &loss).unwrap();
            let h = 1e-6;
            for i in 0..3 {
                let mut d = Vector3::zeros();
                d[i] = h;
                let ap = Rotation3::from_scaled_axis(-d).into_inner() * a;
                let am = Rotation3::from_scaled_axis(d).into_inner() * a;
                let fd = (window.evaluate_matrix(&ap, &loss).unwrap().cost
                    - window.evaluate_matrix(&am, &loss).unwrap().cost)
                    / (2.0 * h);
                // Central differences: truncation ~h²·J''' and rounding ~ε·J/h; with J up to ~1e5 and h = 1e-6
                // rounding is ~2e-5 absolute, so 1e-6 relative to |∇J| + 1 covers both with margin (the
                // gimbal-lock point uses ε^⅓ differences inside, ~1e-10 relative).
                let scale = e.gradient.norm() + 1.0;
                assert!(
                    (fd - e.gradient[i]).abs() < 1e-6 * scale + 1e-4,
                    "{loss:?} {p:?} axis {i}: fd {fd} vs {}",
                    e.gradient[i]
                );
            }
        }
    }
}

#[test]
fn window_crb_matches_the_empirical_covariance() {
    let pass = case1_pass(0.0, 300.0, 30.0);
    let truth = truth_1_3();
    let motion = Motion::inertial();
    let noise = noise3();
    let config = WindowConfig {
        seed_epochs: 0,
        random_starts: 0,
        ..WindowConfig::default()
    };
    let ms = models(&pass);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2026);
    let trials = 300;
    let mut mahalanobis = 0.0;
    let mut emp = Matrix3::zeros();
    let mut predicted = Matrix3::zeros();
    for _ in 0..trials {
        let (meas, sig) = measure(&pass, &motion, &truth, &noise, Some(&mut rng));
        let ep = epochs(&pass, &ms, &meas, &sig);
        let window = Window::new(&ep, motion, 0).unwrap();
        let fit = window.fit(&config, &[truth], &mut rng).unwrap();
        // Error rotation vector in the reference body frame: Â = exp(−[e×]) A.
        let err = -UnitQuaternion::from_matrix(&(fit.attitude.matrix_a() * truth.matrix_a().transpose())).scaled_axis();
        let info = window.evaluate(&truth, &Loss::LeastSquares).unwrap().information;
        mahalanobis += (err.transpose() * info * err).x;
        emp += err * err.transpose();
        predicted += info.try_inverse().unwrap();
    }
    let mean = mahalanobis / trials as f64;
    // eᵀ I e ~ χ²₃ if the CRB is attained: the mean of 300 has sd √(6/300) = 0.14; ±4 sd.
    assert!(
        (mean - 3.0).abs() < 4.0 * (6.0_f64 / trials as f64).sqrt(),
        "mean Mahalanobis {mean}"
    );
    // Total variance ratio: trace of the empirical covariance vs the bound's (a sum of ~3 χ² terms; 300 draws
    // give a relative sd ≤ √(2/300) = 8 %; allow 30 %).
    let ratio = emp.trace() / predicted.trace();
    assert!((ratio - 1.0).abs() < 0.3, "empirical / CRB variance {ratio}");
}

#[test]
fn window_resolves_the_ambiguous_snapshot_of_case_1_3() {
    let truth = truth_1_3();
    let motion = Motion::inertial();
    let noise = noise3();
    let config = WindowConfig::default();
    // One epoch: the weighted snapshot of case 1.3, noise-free; the alternative 166° away is a plausible rival.
    let pass1 = case1_pass(0.0, 0.0, 30.0);
    let (meas, sig) = measure(&pass1, &motion, &truth, &noise, None);
    let ms1 = models(&pass1);
    let ep1 = epochs(&pass1, &ms1, &meas, &sig);
    let snap = Window::new(&ep1, motion, 0).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let s = snap.fit(&config, &[], &mut rng).unwrap();
    let far = s
        .candidates()
        .skip(1)
        .find(|c| c.attitude.rotation_angle_to(&truth).to_degrees() > 150.0);
    assert!(far.is_some(), "the snapshot should find the far alternative: {s:?}");
    assert!(
        !s.verdict.confident,
        "the snapshot must not be confident: {:?}",
        s.verdict
    );
    assert_eq!(s.verdict.doubt, crate::attitude::Doubt::Rival);
    // 20 minutes inertially fixed, 3 % noise: confident and right, the rival gone.
    let pass = case1_pass(0.0, 1200.0, 60.0);
    let (meas, sig) = measure(&pass, &motion, &truth, &noise, Some(&mut rng));
    let ms = models(&pass);
    let ep = epochs(&pass, &ms, &meas, &sig);
    let window = Window::new(&ep, motion, 0).unwrap();
    let w = window.fit(&config, &[], &mut rng).unwrap();
    let bound = w.bound.unwrap();
    let err = w.attitude.rotation_angle_to(&truth);
    assert!(w.verdict.confident, "{:?}", w.verdict);
    assert!(
        err < 5.0 * bound.total_sigma_rad,
        "error {err} rad vs 1σ {}",
        bound.total_sigma_rad
    );
    assert_eq!(w.verdict.plausible_rivals, 0);
    // The snapshot's rival, held inertially over the window, is implausible: likelihood ratio below the threshold.
    let rival = far.unwrap().attitude;
    let jr = window.evaluate(&rival, &Loss::LeastSquares).unwrap().cost;
    assert!(
        jr - w.cost > -2.0 * config.confidence.min_likelihood_ratio.ln(),
        "rival J_w {jr} vs {}",
        w.cost
    );
}

#[test]
fn bad_inputs_are_typed_errors_with_the_value() {
    let pass = case1_pass(0.0, 60.0, 30.0);
    let truth = truth_1_3();
    let (meas, sig) = measure(&pass, &Motion::inertial(), &truth, &noise3(), None);
    let ms = models(&pass);
    let ep = epochs(&pass, &ms, &meas, &sig);
    let empty: [WindowEpoch<'_, f64, PlateModel<'_, f64>>; 0] = [];
    assert_eq!(
        Window::new(&empty, Motion::inertial(), 0).err(),
        Some(WindowError::Empty)
    );
    assert!(matches!(
        Window::new(&ep, Motion::inertial(), 5).err(),
        Some(WindowError::ReferenceOutOfRange { index: 5, count: 3 })
    ));
    let mut bad = ep.clone();
    bad[1].measured_w_m2 = &meas[1][..5];
    assert!(matches!(
        Window::new(&bad, Motion::inertial(), 0).err(),
        Some(WindowError::Count {
            epoch: 1,
            measurements: 5,
            sensors: 6,
            ..
        })
    ));
    let nan = [f64::NAN, 1.0, 1.0, 1.0, 1.0, 1.0];
    let mut bad = ep.clone();
    bad[2].measured_w_m2 = &nan;
    assert!(matches!(
        Window::new(&bad, Motion::inertial(), 0).err(),
        Some(WindowError::NonFiniteMeasurement { epoch: 2, sensor: 0, value_w_m2 }) if value_w_m2.is_nan()
    ));
    let zero = [1.0, 1.0, 0.0, 1.0, 1.0, 1.0];
    let mut bad = ep.clone();
    bad[0].sigma_w_m2 = &zero;
    assert!(matches!(
        Window::new(&bad, Motion::inertial(), 0).err(),
        Some(WindowError::BadSigma { epoch: 0, sensor: 2, value_w_m2 }) if value_w_m2 == 0.0
    ));
    let mut bad = ep.clone();
    bad[2].time_s = bad[1].time_s;
    assert!(matches!(
        Window::new(&bad, Motion::inertial(), 0).err(),
        Some(WindowError::TimeNotIncreasing { epoch: 2, previous_s, time_s }) if previous_s == 30.0 && time_s == 30.0
    ));
    let mut bad = ep.clone();
    bad[1].equatorial_to_orbital *= 1.01;
    assert!(matches!(
        Window::new(&bad, Motion::inertial(), 0).err(),
        Some(WindowError::NotARotation { epoch: 1, orthogonality_error }) if orthogonality_error > 0.01
    ));
    assert!(matches!(
        Window::new(&ep, Motion::rate(Vector3::new(0.0, f64::INFINITY, 0.0)), 0).err(),
        Some(WindowError::NonFiniteRate { value_rad_s }) if value_rad_s == f64::INFINITY
    ));
    let window = Window::new(&ep, Motion::inertial(), 0).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let none = WindowConfig {
        seed_epochs: 0,
        random_starts: 0,
        ..WindowConfig::default()
    };
    assert_eq!(window.fit(&none, &[], &mut rng).err(), Some(WindowError::NoStarts));
    let bad_loss = WindowConfig {
        loss: Loss::Huber { k: -1.0 },
        ..WindowConfig::default()
    };
    assert!(window.fit(&bad_loss, &[], &mut rng).is_err());
}

#[test]
fn shadowed_orbital_window_holds_yaw_and_leaks_no_nan() {
    // Argument of latitude 200°–215° of case 1 is in the umbra (γ_S > 180° − θ₀ there).
    let pass = case1_pass(200.0, 300.0, 30.0);
    assert!(pass.contexts.iter().all(|c| c.in_shadow()));
    let truth = truth_1_3();
    for motion in [Motion::orbital(), Motion::inertial()] {
        let (meas, sig) = measure(&pass, &motion, &truth, &noise3(), None);
        let ms = models(&pass);
        let ep = epochs(&pass, &ms, &meas, &sig);
        let window = Window::new(&ep, motion, 0).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let fit = window.fit(&WindowConfig::default(), &[], &mut rng).unwrap();
        assert_eq!(fit.shadow_epochs, pass.times.len());
        assert!(fit.cost.is_finite() && fit.attitude.as_array().iter().all(|v| v.is_finite()));
        if motion.frame == Frame::Orbital {
            assert_eq!(fit.determined, [true, false, true]);
        }
        // In shadow yaw is weak at best: never confident about a wrong attitude, whatever the mode. The body
        // nadir direction (what IR determines) is right.
        let nadir = |a: &Attitude<f64>| a.matrix_a() * Vector3::new(0.0, -1.0, 0.0);
        let nadir_err = nadir(&fit.attitude).angle(&nadir(&truth)).to_degrees();
        assert!(nadir_err < 0.01, "{motion:?}: nadir {nadir_err}°");
        if fit.verdict.confident {
            assert!(fit.attitude.rotation_angle_to(&truth) < 5.0 * fit.bound.unwrap().total_sigma_rad);
        }
    }
}

#[test]
fn f32_window_fit_runs_and_recovers_the_truth() {
    let pass = case1_pass(0.0, 300.0, 60.0);
    let truth = truth_1_3();
    let motion = Motion::inertial();
    let (meas, sig) = measure(&pass, &motion, &truth, &noise3(), None);
    let ctx32: Vec<EpochContext<f32>> = (0..pass.times.len())
        .map(|k| {
            let info = pass.contexts[k].info();
            EpochContext::from_orbital_sun(&info.environment, &info.sun_orbital, info.radius_m).unwrap()
        })
        .collect();
    let plates: [Plate<f32>; 6] = cubesat6();
    let ms: Vec<PlateModel<'_, f32>> = ctx32.iter().map(|c| PlateModel::new(c, &plates)).collect();
    let m32: Vec<Vec<f32>> = meas.iter().map(|v| v.iter().map(|&x| x as f32).collect()).collect();
    let s32: Vec<Vec<f32>> = sig.iter().map(|v| v.iter().map(|&x| x as f32).collect()).collect();
    let ep: Vec<WindowEpoch<'_, f32, PlateModel<'_, f32>>> = (0..ms.len())
        .map(|k| WindowEpoch {
            model: &ms[k],
            measured_w_m2: &m32[k],
            sigma_w_m2: &s32[k],
            time_s: pass.times[k] as f32,
            equatorial_to_orbital: pass.b[k].map(|x| x as f32),
        })
        .collect();
    let window = Window::new(&ep, Motion::inertial(), 0).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let fit = window.fit(&WindowConfig::default(), &[], &mut rng).unwrap();
    let t32 = Attitude::new(truth.pitch as f32, truth.yaw as f32, truth.roll as f32).unwrap();
    // f32 flux rounding (≈1e-7 relative) against 3 % σ: the optimum moves by ≪ 0.01°; 0.05° allows for the f32
    // B matrices' rounding (1e-7) amplified by the descent's √ε stopping.
    assert!(fit.attitude.rotation_angle_to(&t32).to_degrees() < 0.05, "{fit:?}");
}

#[test]
fn chi2_quantile_matches_tables() {
    // Tabulated upper quantiles (Abramowitz & Stegun Table 26.8): ν = 3, α = 1e-3: 16.266; ν = 10, α = 0.05:
    // 18.307; ν = 100, α = 1e-3: 149.449. Wilson–Hilferty is within 2 % at ν = 3 (conservative: above) and far better at larger ν.
    for (dof, alpha, table, tol) in [
        (3.0, 1e-3, 16.266, 0.02),
        (10.0, 0.05, 18.307, 0.002),
        (100.0, 1e-3, 149.449, 0.002),
    ] {
        let q = chi2_upper_quantile(dof, alpha);
        assert!((q / table - 1.0).abs() < tol, "ν = {dof}, α = {alpha}: {q} vs {table}");
    }
    assert!(chi2_upper_quantile(0.0, 0.1).is_nan() && chi2_upper_quantile(5.0, 1.0).is_nan());
}

#[test]
fn an_inconsistent_fit_is_not_confident() {
    // 20 minutes inertially fixed at 3 % noise, but the fit is told σ/√2: J_w/ν ≈ 2, below the fixed bound of 4
    // per dof yet far above the χ² quantile of ν ≈ 120 (1.4 at α = 1e-3), so the verdict must be a poor fit.
    let pass = case1_pass(0.0, 1200.0, 60.0);
    let truth = truth_1_3();
    let motion = Motion::inertial();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(77);
    let (meas, sig) = measure(&pass, &motion, &truth, &noise3(), Some(&mut rng));
    let shrunk: Vec<Vec<f64>> = sig
        .iter()
        .map(|v| v.iter().map(|s| s / 2f64.sqrt()).collect())
        .collect();
    let ms = models(&pass);
    let ep = epochs(&pass, &ms, &meas, &shrunk);
    let window = Window::new(&ep, motion, 0).unwrap();
    let fit = window.fit(&WindowConfig::default(), &[], &mut rng).unwrap();
    let per_dof = fit.verdict.cost_per_dof;
    assert!(per_dof > 1.5 && per_dof < 4.0, "J_w/ν = {per_dof}");
    assert_eq!(fit.verdict.doubt, crate::attitude::Doubt::PoorFit);
    let loose = WindowConfig {
        fit_significance: None,
        ..WindowConfig::default()
    };
    let fit = window.fit(&loose, &[], &mut rng).unwrap();
    assert!(fit.verdict.confident, "{:?}", fit.verdict);
}

#[test]
fn a_single_epoch_window_searches_like_the_weighted_snapshot_and_finds_the_rival() {
    // Case 1's orbit at u = 40°, 5 % noise (σ₀ 0.5 W/m²), uniformly random true attitudes: with the longer
    // windows' search (one snapshot seed solve + 8 random starts) these two snapshots were confident and more
    // than 20° off, no plausible rival on the table (found by scanning 1500 seeds: 7 failed so; with the wider
    // search 5 of the 7 are no longer confident). With the snapshot solver's 100 random descents the true basin
    // is on the table and the verdict no longer trusts the wrong minimum.
    let motion = Motion::inertial();
    let noise = NoiseModel::new(0.05, 0.5).unwrap();
    let pass = case1_pass(40.0, 0.0, 30.0);
    let ms = models(&pass);
    let config = WindowConfig::default();
    assert_eq!(config.random_starts_for(1), 100);
    assert_eq!(config.random_starts_for(3), config.random_starts);
    let mut narrow = WindowConfig::default();
    narrow.snapshot.confidence_restarts = 0;
    assert_eq!(narrow.random_starts_for(1), 8);
    for seed in [75u64, 1423] {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            gaussian(&mut rng),
            gaussian(&mut rng),
            gaussian(&mut rng),
            gaussian(&mut rng),
        ));
        let truth = Attitude::from_matrix_a(&q.to_rotation_matrix().into_inner()).unwrap();
        let (meas, sig) = measure(&pass, &motion, &truth, &noise, Some(&mut rng));
        let ep = epochs(&pass, &ms, &meas, &sig);
        let window = Window::new(&ep, motion, 0).unwrap();
        let error_deg = |f: &WindowFit<f64>| f.attitude.rotation_angle_to(&truth).to_degrees();
        // The old search: confident and wrong (this is the failure the fix removes).
        let old = window
            .fit(&narrow, &[], &mut Xoshiro256PlusPlus::seed_from_u64(seed ^ 77))
            .unwrap();
        assert!(
            old.verdict.confident && error_deg(&old) > 20.0,
            "seed {seed}: the narrow search should reproduce the confident-wrong snapshot: {:?}, {}°",
            old.verdict,
            error_deg(&old)
        );
        // The default for one epoch: same stream, a superset of the old starts.
        let fit = window
            .fit(&config, &[], &mut Xoshiro256PlusPlus::seed_from_u64(seed ^ 77))
            .unwrap();
        assert!(fit.starts >= 100, "{} starts", fit.starts);
        let true_basin = fit
            .candidates()
            .any(|c| c.attitude.rotation_angle_to(&truth).to_degrees() < 5.0);
        assert!(true_basin, "seed {seed}: the true basin must be on the table: {fit:?}");
        // Not confident-wrong (the issue-12 definition: confident and > 5 σ or > 20° off).
        let sigma_deg = fit.bound.map_or(f64::INFINITY, |b| b.total_sigma_rad.to_degrees());
        let wrong = error_deg(&fit) > 20.0 || error_deg(&fit) > 5.0 * sigma_deg;
        assert!(
            !(fit.verdict.confident && wrong),
            "seed {seed}: confident and wrong: {:?}, {}° vs 1σ {sigma_deg}°",
            fit.verdict,
            error_deg(&fit)
        );
        assert!(
            !fit.verdict.confident,
            "seed {seed}: a rival must cast doubt: {:?}",
            fit.verdict
        );
    }
}
