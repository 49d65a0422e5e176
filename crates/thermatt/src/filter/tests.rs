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
