//! MEKF tests over simulated passes of the dissertation's case-1 orbit (helpers shared with the window tests).

extern crate std;

use super::*;
use crate::attitude::window::tests::{case1_pass, gaussian, measure, models, Pass};
use crate::attitude::window::Motion;
use crate::attitude::{NoiseModel, PlateModel};
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::vec::Vec;

fn truth() -> Attitude<f64> {
    Attitude::from_degrees(-40.0, 0.0, 110.0).unwrap()
}

/// A start 10° from `t` about a random axis.
fn perturbed(t: &Attitude<f64>, rng: &mut Xoshiro256PlusPlus) -> Attitude<f64> {
    let axis = Vector3::new(gaussian(rng), gaussian(rng), gaussian(rng)).normalize();
    let a = Rotation3::from_scaled_axis(-axis * 10f64.to_radians()).into_inner() * t.matrix_a();
    Attitude::from_matrix_a(&a).unwrap()
}

struct Run {
    final_error_rad: f64,
    final_sigma_rad: f64,
    nis: Vec<(f64, usize)>,
}

/// Runs the filter over the pass; with `gyro` the truth turns at `rate` and the gyro reads rate + bias + noise.
fn run(pass: &Pass, motion: &Motion<f64>, gyro: Option<(GyroNoise<f64>, Vector3<f64>)>, seed: u64) -> Run {
    let t = truth();
    let noise = NoiseModel::new(0.03, 0.5).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let (meas, sig) = measure(pass, motion, &t, &noise, Some(&mut rng));
    let ms: Vec<PlateModel<'_, f64>> = models(pass);
    let config = FilterConfig {
        gyro: gyro.map(|g| g.0),
        ..FilterConfig::default()
    };
    let p0 = Matrix3::identity() * 10f64.to_radians().powi(2);
    let mut f = Mekf::new(&perturbed(&t, &mut rng), &p0, pass.times[0], &pass.b[0], config).unwrap();
    let mut nis = Vec::new();
    for k in 0..pass.times.len() {
        if k > 0 {
            let reading = gyro.map(|(g, bias)| {
                let dt = pass.times[k] - pass.times[k - 1];
                let sd = (g.angle_random_walk_rad2_s / dt).sqrt();
                motion.body_rate_rad_s
                    + bias
                    + Vector3::new(gaussian(&mut rng), gaussian(&mut rng), gaussian(&mut rng)) * sd
            });
            f.predict(pass.times[k], &pass.b[k], reading).unwrap();
        }
        let r = f.update(&ms[k], &meas[k], &sig[k]).unwrap();
        nis.push((r.nis, r.accepted));
    }
    let last = pass.times.len() - 1;
    let truth_last = crate::attitude::window::tests::truth_at(pass, motion, &t, last);
    Run {
        final_error_rad: f.attitude().rotation_angle_to(&truth_last),
        final_sigma_rad: f.total_sigma_rad(),
        nis,
    }
}

/// Mean NIS per degree of freedom over the runs, skipping the first update (its 10° linearisation error is
/// outside the linear theory), and the total degrees of freedom.
fn nis_per_dof(runs: &[Run]) -> (f64, usize) {
    let (s, d) = runs
        .iter()
        .flat_map(|r| r.nis.iter().skip(1))
        .fold((0.0, 0usize), |(s, d), (n, k)| (s + n, d + k));
    (s / d as f64, d)
}

#[test]
fn mekf_without_gyro_converges_from_10_degrees_with_consistent_nis() {
    let pass = case1_pass(0.0, 1200.0, 30.0);
    let motion = Motion::inertial();
    let runs: Vec<Run> = (0..12).map(|s| run(&pass, &motion, None, 100 + s)).collect();
    for r in &runs {
        // Converged: within 5σ of its own covariance, and far below the 10° start.
        assert!(
            r.final_error_rad < 5.0 * r.final_sigma_rad && r.final_error_rad.to_degrees() < 1.0,
            "final error {}° vs 1σ {}°",
            r.final_error_rad.to_degrees(),
            r.final_sigma_rad.to_degrees()
        );
    }
    let (mean, dof) = nis_per_dof(&runs);
    // Σ NIS ~ χ²_dof: mean per dof has sd √(2/dof) (dof ≈ 12·40·6 = 2880, sd 0.026); ±4 sd.
    assert!(
        (mean - 1.0).abs() < 4.0 * (2.0 / dof as f64).sqrt(),
        "NIS/dof {mean} over {dof}"
    );
}

#[test]
fn mekf_with_gyro_tracks_a_rotating_body() {
    let pass = case1_pass(0.0, 1200.0, 30.0);
    let rate = Vector3::new(0.3_f64, -0.2, 0.1).map(f64::to_radians);
    let motion = Motion::rate(rate);
    let g = GyroNoise {
        angle_random_walk_rad2_s: 1e-8,
        bias_random_walk_rad2_s3: 1e-14,
        initial_bias_sigma_rad_s: 1e-4,
    };
    let bias = Vector3::new(5e-5, -3e-5, 2e-5);
    let runs: Vec<Run> = (0..12).map(|s| run(&pass, &motion, Some((g, bias)), 200 + s)).collect();
    for r in &runs {
        assert!(
            r.final_error_rad < 5.0 * r.final_sigma_rad && r.final_error_rad.to_degrees() < 1.0,
            "final error {}° vs 1σ {}°",
            r.final_error_rad.to_degrees(),
            r.final_sigma_rad.to_degrees()
        );
    }
    let (mean, dof) = nis_per_dof(&runs);
    assert!(
        (mean - 1.0).abs() < 4.0 * (2.0 / dof as f64).sqrt(),
        "NIS/dof {mean} over {dof}"
    );
}

#[test]
fn the_gate_rejects_a_disturbed_sensor() {
    let pass = case1_pass(0.0, 60.0, 30.0);
    let t = truth();
    let noise = NoiseModel::new(0.03, 0.5).unwrap();
    let (mut meas, sig) = measure(&pass, &Motion::inertial(), &t, &noise, None);
    // +30 % on the sensor with the largest flux (SPEC §7(e)): ≈ 10σ at 3 % noise, far beyond the 99.9 % gate.
    let (big, _) = meas[0]
        .iter()
        .enumerate()
        .fold((0, 0.0), |b, (i, &v)| if v > b.1 { (i, v) } else { b });
    meas[0][big] *= 1.3;
    let ms = models(&pass);
    let p0 = Matrix3::identity() * 0.2f64.to_radians().powi(2);
    let mut f = Mekf::new(&t, &p0, 0.0, &pass.b[0], FilterConfig::default()).unwrap();
    let r = f.update(&ms[0], &meas[0], &sig[0]).unwrap();
    assert!(r.rejected[big], "{r:?}");
    assert_eq!(r.accepted, 5);
    assert!(f.attitude().rotation_angle_to(&t).to_degrees() < 0.5);
}

#[test]
fn filter_inputs_are_checked() {
    let pass = case1_pass(0.0, 60.0, 30.0);
    let t = truth();
    let p0 = Matrix3::identity() * 1e-4;
    let cfg = FilterConfig::default();
    assert!(matches!(
        Mekf::new(&t, &(-p0), 0.0, &pass.b[0], cfg).err(),
        Some(WindowError::InvalidParameter { value, .. }) if value < 0.0
    ));
    assert!(Mekf::new(&t, &p0, f64::NAN, &pass.b[0], cfg).is_err());
    assert!(matches!(
        Mekf::new(&t, &p0, 0.0, &(pass.b[0] * 2.0), cfg).err(),
        Some(WindowError::NotARotation { .. })
    ));
    let bad = FilterConfig { gate_chi2: 0.0, ..cfg };
    assert!(Mekf::new(&t, &p0, 0.0, &pass.b[0], bad).is_err());
    let mut f = Mekf::new(&t, &p0, 10.0, &pass.b[0], cfg).unwrap();
    assert!(matches!(
        f.predict(5.0, &pass.b[1], None).err(),
        Some(WindowError::TimeNotIncreasing { previous_s, time_s, .. }) if previous_s == 10.0 && time_s == 5.0
    ));
    let ms = models(&pass);
    let q = [1.0; 6];
    assert!(matches!(
        f.update(&ms[0], &q[..4], &q).err(),
        Some(WindowError::Count { measurements: 4, .. })
    ));
    let s = [1.0, 1.0, 1.0, -1.0, 1.0, 1.0];
    assert!(matches!(
        f.update(&ms[0], &q, &s).err(),
        Some(WindowError::BadSigma { sensor: 3, value_w_m2, .. }) if value_w_m2 == -1.0
    ));
    // A gyro filter needs a reading.
    let gcfg = FilterConfig {
        gyro: Some(GyroNoise {
            angle_random_walk_rad2_s: 1e-8,
            bias_random_walk_rad2_s3: 0.0,
            initial_bias_sigma_rad_s: 1e-4,
        }),
        ..cfg
    };
    let mut g = Mekf::new(&t, &p0, 0.0, &pass.b[0], gcfg).unwrap();
    assert!(g.predict(30.0, &pass.b[1], None).is_err());
    assert!(g
        .predict(30.0, &pass.b[1], Some(Vector3::new(f64::NAN, 0.0, 0.0)))
        .is_err());
    assert!(g.sigma_rad().is_some());
}

/// A rank-2 covariance (1° on two axes, nothing on the third, `axis`), as a snapshot bound with yaw held in
/// shadow gives.
fn rank2(axis: &Vector3<f64>) -> Matrix3<f64> {
    let a = axis.normalize();
    let s2 = 1f64.to_radians().powi(2);
    (Matrix3::identity() - a * a.transpose()) * s2
}

#[test]
fn singular_or_rounding_indefinite_initial_covariance_gets_the_prior_on_the_unobserved_axis() {
    let pass = case1_pass(0.0, 60.0, 30.0);
    let t = truth();
    let cfg: FilterConfig<f64> = FilterConfig::default();
    let axis = Vector3::new(0.3, -0.8, 0.5).normalize();
    let s2 = 1f64.to_radians().powi(2);
    let prior = cfg.unobserved_sigma_rad.powi(2);
    // Exactly singular (nothing about z), and singular plus a rounding-sized negative eigenvalue (−1e-14 rad²,
    // inside √ε·λ_max = 1.5e-8 · 3.0e-4 = 4.6e-12): both used to be rejected (no Cholesky factor).
    let z = Vector3::z();
    for (axis, p0) in [(z, rank2(&z)), (axis, rank2(&axis) - axis * axis.transpose() * 1e-14)] {
        assert!(
            p0.cholesky().is_none(),
            "the test covariance must be singular or indefinite"
        );
        let f = Mekf::new(&t, &p0, 0.0, &pass.b[0], cfg).unwrap();
        assert_eq!(f.initial_prior_axes(), 1);
        let p = f.covariance();
        // The unobserved axis carries the prior (30°)², the observed ones keep their 1° (relative tolerance 1e-9:
        // an eigen-decomposition and reassembly in f64 round at ~1e-15 of λ_max).
        assert!((axis.dot(&(p * axis)) - prior).abs() < 1e-9 * prior, "{p}");
        let other = axis.cross(&Vector3::x()).normalize();
        assert!((other.dot(&(p * other)) - s2).abs() < 1e-9 * prior, "{p}");
        assert!(p.cholesky().is_some());
    }
    // A positive-definite start is untouched.
    let pd = Matrix3::identity() * s2;
    let f = Mekf::new(&t, &pd, 0.0, &pass.b[0], cfg).unwrap();
    assert_eq!(f.initial_prior_axes(), 0);
    assert!((f.covariance() - pd).abs().max() < 1e-12 * s2);
    // No information at all: every axis gets the prior.
    let f = Mekf::new(&t, &Matrix3::zeros(), 0.0, &pass.b[0], cfg).unwrap();
    assert_eq!(f.initial_prior_axes(), 3);
    assert!((f.covariance() - Matrix3::identity() * prior).abs().max() < 1e-12 * prior);
    // The prior follows the configuration, and is floored at the largest observed variance.
    let wide = FilterConfig {
        unobserved_sigma_rad: 0.1f64.to_radians(),
        ..cfg
    };
    let f = Mekf::new(&t, &rank2(&axis), 0.0, &pass.b[0], wide).unwrap();
    assert!((axis.dot(&(f.covariance() * axis)) - s2).abs() < 1e-9 * s2);
    // Truly invalid input stays a typed error carrying the offending value.
    let negative = rank2(&axis) - axis * axis.transpose() * 1e-6;
    assert!(matches!(
        Mekf::new(&t, &negative, 0.0, &pass.b[0], cfg).err(),
        Some(WindowError::InvalidParameter { value, .. }) if (value + 1e-6).abs() < 1e-12
    ));
    let mut nan = pd;
    nan.m23 = f64::NAN;
    assert!(matches!(
        Mekf::new(&t, &nan, 0.0, &pass.b[0], cfg).err(),
        Some(WindowError::InvalidParameter { value, .. }) if value.is_nan()
    ));
    let bad_prior = FilterConfig {
        unobserved_sigma_rad: -1.0,
        ..cfg
    };
    assert!(matches!(
        Mekf::new(&t, &pd, 0.0, &pass.b[0], bad_prior).err(),
        Some(WindowError::InvalidParameter { value, .. }) if value == -1.0
    ));
}

#[test]
fn mekf_started_with_an_unobserved_axis_converges_on_sunlit_epochs() {
    // Started 10° off about the axis the initial covariance says nothing about: the prior (30°) lets the sunlit
    // updates correct it, where a zero variance would have frozen that error.
    let pass = case1_pass(0.0, 1200.0, 30.0);
    let motion = Motion::inertial();
    let t = truth();
    let noise = NoiseModel::new(0.03, 0.5).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let (meas, sig) = measure(&pass, &motion, &t, &noise, Some(&mut rng));
    let ms: Vec<PlateModel<'_, f64>> = models(&pass);
    let axis = Vector3::new(0.3, -0.8, 0.5).normalize();
    let start =
        Attitude::from_matrix_a(&(Rotation3::from_scaled_axis(-axis * 10f64.to_radians()).into_inner() * t.matrix_a()))
            .unwrap();
    let mut f = Mekf::new(
        &start,
        &rank2(&axis),
        pass.times[0],
        &pass.b[0],
        FilterConfig::default(),
    )
    .unwrap();
    for k in 0..pass.times.len() {
        if k > 0 {
            f.predict(pass.times[k], &pass.b[k], None).unwrap();
        }
        f.update(&ms[k], &meas[k], &sig[k]).unwrap();
    }
    let last = pass.times.len() - 1;
    let truth_last = crate::attitude::window::tests::truth_at(&pass, &motion, &t, last);
    let err = f.attitude().rotation_angle_to(&truth_last);
    // Same criterion as the 10° start with a full covariance above: within 5σ of its own covariance and < 1°.
    assert!(
        err < 5.0 * f.total_sigma_rad() && err.to_degrees() < 1.0,
        "final error {}° vs 1σ {}°",
        err.to_degrees(),
        f.total_sigma_rad().to_degrees()
    );
}
