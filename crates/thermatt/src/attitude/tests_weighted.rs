//! Tests of the weighted fit, the robust loss, the information bound and the verdict (issue 12), on the synthetic
//! two-vector model of [`super::tests`].

use super::tests::{measure, TwoVector};
use super::*;
use crate::frames::Attitude;
use rand_xoshiro::rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// A standard normal (Box–Muller).
fn normal(rng: &mut Xoshiro256PlusPlus) -> f64 {
    let u = |r: &mut Xoshiro256PlusPlus| ((r.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
    let (a, b) = (u(rng), u(rng));
    (-2.0 * a.ln()).sqrt() * (2.0 * core::f64::consts::PI * b).cos()
}

fn signed_errors(est: &Attitude<f64>, truth: &Attitude<f64>) -> [f64; 3] {
    [
        est.pitch - truth.pitch,
        crate::frames::wrap_pi(est.yaw - truth.yaw),
        crate::frames::wrap_pi(est.roll - truth.roll),
    ]
}

#[test]
fn crb_matches_the_empirical_covariance_of_noisy_solves() {
    // 400 noisy weighted solves (one descent from the truth, so the basin is right) of the two-vector model at
    // 1 % relative noise with the true σ_m. For a near-linear problem the ML estimate is Gaussian with covariance
    // F⁻¹; the empirical variance over N draws is σ² χ²_N / N, 1σ √(2/N) = 0.071 for N = 400. The band
    // [0.70, 1.30] is ±4.2σ of that (false alarm < 1e-4 per angle), and the same Monte Carlo seed makes it
    // deterministic.
    let model = TwoVector::<f64>::cube();
    let truth = Attitude::from_degrees(20.0, 70.0, 10.0).unwrap();
    let q = measure(&model, &truth);
    let sigma: [f64; 6] = q.map(|x| 0.01 * x + 0.5);
    let n = 400;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(12);
    let mut sum2 = [0.0_f64; 3];
    let mut predicted = [0.0_f64; 3];
    for _ in 0..n {
        let noisy: [f64; 6] = core::array::from_fn(|m| q[m] + sigma[m] * normal(&mut rng));
        let problem = Problem::with_noise(&model, &noisy, &sigma).unwrap();
        let cfg = RestartConfig {
            restarts: 0,
            confidence_restarts: 0,
            ..RestartConfig::default()
        };
        let sol = solve(&problem, &cfg, &[truth], &mut rng).unwrap();
        let b = sol.bound.expect("bound at a well-determined attitude");
        let e = signed_errors(&sol.attitude, &truth);
        for i in 0..3 {
            sum2[i] += e[i] * e[i];
            predicted[i] += b.sigma_rad[i].unwrap().powi(2);
        }
    }
    for i in 0..3 {
        let ratio = (sum2[i] / n as f64) / (predicted[i] / n as f64);
        assert!(
            (0.70..=1.30).contains(&ratio),
            "angle {i}: empirical/predicted variance {ratio}"
        );
    }
}

#[test]
fn equal_sigmas_give_the_unweighted_solution() {
    // Whitening by a common σ scales J by 1/σ² and leaves the minimiser alone. The descents differ only by
    // rounding in the scaled sums; 1e-9 rad is far above that (~1e-13) and far below any real difference.
    let model = TwoVector::<f64>::cube();
    let truth = Attitude::from_degrees(-40.0, 0.0, 110.0).unwrap();
    let mut q = measure(&model, &truth);
    q[0] *= 1.02;
    q[3] *= 0.99;
    let plain = Problem::new(&model, &q).unwrap();
    let sigma = [3.0_f64; 6];
    let weighted = Problem::with_noise(&model, &q, &sigma).unwrap();
    let cfg = RestartConfig {
        restarts: 30,
        ..RestartConfig::default()
    };
    let a = solve(&plain, &cfg, &[], &mut Xoshiro256PlusPlus::seed_from_u64(3)).unwrap();
    let b = solve(&weighted, &cfg, &[], &mut Xoshiro256PlusPlus::seed_from_u64(3)).unwrap();
    assert!(a.attitude.rotation_angle_to(&b.attitude) < 1e-9);
    assert!(
        (a.cost - b.cost).abs() <= 1e-9 * a.cost.max(1.0),
        "{} vs {}",
        a.cost,
        b.cost
    );
    assert!((b.weighted_cost - a.cost / 9.0).abs() <= 1e-9 * b.weighted_cost.max(1.0));
    assert!(b.weighted && !a.weighted);
    // The same σ from a noise model with δ = 0 and σ₀ = 3.
    let cfg_model = RestartConfig {
        noise: Some(NoiseModel::new(0.0, 3.0).unwrap()),
        ..cfg
    };
    let c = solve(&plain, &cfg_model, &[], &mut Xoshiro256PlusPlus::seed_from_u64(3)).unwrap();
    assert_eq!(c.attitude, b.attitude);
    // Evaluations: residuals and rows are divided by σ.
    let (ea, eb) = (plain.evaluate(&truth).unwrap(), weighted.evaluate(&truth).unwrap());
    assert!((ea.residual[0] / 3.0 - eb.residual[0]).abs() < 1e-12);
    assert!((ea.jacobian[2][1] / 3.0 - eb.jacobian[2][1]).abs() < 1e-12);
    assert_eq!(ea.flux, eb.flux);
}

#[test]
fn robust_losses_resist_one_disturbed_sensor() {
    // +30 % on the brightest sensor (SPEC §7(e)) with 1 % noise model: least squares is dragged, Huber and Cauchy
    // much less. Cauchy redescends, so it must be at least as good as Huber here.
    let model = TwoVector::<f64>::cube();
    let truth = Attitude::from_degrees(20.0, 70.0, 10.0).unwrap();
    let mut q = measure(&model, &truth);
    let brightest = (0..6).max_by(|&a, &b| q[a].total_cmp(&q[b])).unwrap();
    q[brightest] *= 1.3;
    let problem = Problem::new(&model, &q).unwrap();
    let noise = NoiseModel::new(0.01, 0.5).unwrap();
    let err = |loss| {
        let cfg = RestartConfig {
            restarts: 30,
            noise: Some(noise),
            loss,
            ..RestartConfig::default()
        };
        let s = solve(&problem, &cfg, &[], &mut Xoshiro256PlusPlus::seed_from_u64(5)).unwrap();
        (s.attitude.rotation_angle_to(&truth), s)
    };
    let (ls, s_ls) = err(Loss::LeastSquares);
    let (hu, s_hu) = err(Loss::huber());
    let (ca, s_ca) = err(Loss::cauchy());
    assert!(hu < 0.5 * ls, "Huber {hu} vs LS {ls}");
    assert!(ca < 0.5 * ls && ca <= hu * 1.01, "Cauchy {ca} vs LS {ls}, Huber {hu}");
    assert_eq!(s_ls.irls_passes, 0);
    assert!(s_hu.irls_passes > 0 && s_ca.irls_passes <= MAX_IRLS_PASSES * MAX_CANDIDATES);
    // Least squares sees the disturbance as a poor fit: J_w/dof far above 1.
    assert_eq!(s_ls.verdict.doubt, Doubt::PoorFit);
}

#[test]
fn bad_noise_and_loss_parameters_are_typed_errors() {
    let model = TwoVector::<f64>::cube();
    let truth = Attitude::from_degrees(20.0, 70.0, 10.0).unwrap();
    let q = measure(&model, &truth);
    let mut sigma = [1.0_f64; 6];
    sigma[4] = -2.0;
    assert!(matches!(
        Problem::with_noise(&model, &q, &sigma),
        Err(AttitudeError::InvalidSigma { sensor: 4, value_w_m2 }) if value_w_m2 == -2.0
    ));
    sigma[4] = f64::NAN;
    assert!(matches!(
        Problem::with_noise(&model, &q, &sigma),
        Err(AttitudeError::InvalidSigma { sensor: 4, .. })
    ));
    assert!(matches!(
        Problem::with_noise(&model, &q, &[1.0; 5]),
        Err(AttitudeError::MeasurementCount {
            measurements: 5,
            sensors: 6
        })
    ));
    let problem = Problem::new(&model, &q).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let robust_unweighted = RestartConfig {
        restarts: 2,
        loss: Loss::huber(),
        ..RestartConfig::default()
    };
    assert!(matches!(
        solve(&problem, &robust_unweighted, &[], &mut rng),
        Err(AttitudeError::InvalidParameter { value, .. }) if value == 1.345
    ));
    let bad_loss = RestartConfig {
        restarts: 2,
        noise: Some(NoiseModel::new(0.01, 0.5).unwrap()),
        loss: Loss::Cauchy { c: -1.0 },
        ..RestartConfig::default()
    };
    assert!(matches!(
        solve(&problem, &bad_loss, &[], &mut rng),
        Err(AttitudeError::InvalidParameter { value, .. }) if value == -1.0
    ));
    let bad_noise = RestartConfig {
        restarts: 2,
        noise: Some(NoiseModel {
            relative: 0.01,
            floor_w_m2: 0.0,
        }),
        ..RestartConfig::default()
    };
    assert!(matches!(
        solve(&problem, &bad_noise, &[], &mut rng),
        Err(AttitudeError::InvalidParameter { value, .. }) if value == 0.0
    ));
    let mut bad_conf = RestartConfig::<f64> {
        restarts: 2,
        ..RestartConfig::default()
    };
    bad_conf.confidence.max_cost_per_dof = f64::NAN;
    assert!(solve_faithful(&problem, &bad_conf, &[], &mut rng).is_err());
}

#[test]
fn no_nan_leaks_and_the_bound_is_absent_when_undetermined() {
    // Noise-free, unweighted: σ̂ is floored (ε·Σq²/M), the bound is finite and tiny, never NaN.
    let model = TwoVector::<f64>::cube();
    let truth = Attitude::from_degrees(20.0, 70.0, 10.0).unwrap();
    let q = measure(&model, &truth);
    let problem = Problem::new(&model, &q).unwrap();
    let cfg = RestartConfig {
        restarts: 20,
        ..RestartConfig::default()
    };
    let s = solve(&problem, &cfg, &[], &mut Xoshiro256PlusPlus::seed_from_u64(9)).unwrap();
    let b = s.bound.expect("bound");
    assert!(b.covariance_rad2.iter().all(|v| v.is_finite()));
    assert!(b.total_sigma_rad < 1e-6, "{}", b.total_sigma_rad);
    assert!(s.weighted_cost.is_finite() && s.sigma_hat_w_m2.is_some_and(|x| x > 0.0));
    for c in s.candidates() {
        assert!(c.weighted_cost.is_finite() && (0.0..=1.0).contains(&c.likelihood_ratio));
    }
    // Three sensors, three angles: M − n = 0, σ̂ is unknown, so there is no bound and the verdict says so.
    let mut three = TwoVector::<f64>::cube();
    three.count = 3;
    let q3 = measure(&three, &truth);
    let p3 = Problem::new(&three, &q3[..3]).unwrap();
    let s3 = solve(&p3, &cfg, &[], &mut Xoshiro256PlusPlus::seed_from_u64(9)).unwrap();
    assert!(s3.bound.is_none() && s3.sigma_hat_w_m2.is_none());
    assert_eq!(s3.verdict.doubt, Doubt::NoBound);
    assert!(!s3.verdict.confident);
    // solve_faithful leaves bound and verdict to qualify.
    let mut f = solve_faithful(&problem, &cfg, &[], &mut Xoshiro256PlusPlus::seed_from_u64(9)).unwrap();
    assert!(f.bound.is_none() && f.verdict.doubt == Doubt::NoBound);
    qualify(&problem, &cfg, &mut f).unwrap();
    assert!(f.bound.is_some());
}

#[test]
fn unweighted_solutions_are_bit_identical_to_the_default_path() {
    // The default configuration is the unweighted functional: attitude and J equal those of a problem whose
    // evaluation never touches the weights (same seed, same descents).
    let model = TwoVector::<f64>::cube();
    let truth = Attitude::from_degrees(80.0, 180.0, 50.0).unwrap();
    let mut q = measure(&model, &truth);
    q[1] *= 1.01;
    let problem = Problem::new(&model, &q).unwrap();
    let cfg = RestartConfig {
        restarts: 40,
        ..RestartConfig::default()
    };
    let s = solve(&problem, &cfg, &[], &mut Xoshiro256PlusPlus::seed_from_u64(2)).unwrap();
    assert!(!s.weighted && s.irls_passes == 0);
    assert_eq!(s.cost, s.best_descent.cost);
    // Each candidate's J_w is J/σ̂², so the likelihood ratios follow the unweighted costs.
    let s2 = s.sigma_hat_w_m2.unwrap().powi(2);
    for c in s.candidates() {
        assert!((c.weighted_cost - c.cost / s2).abs() <= 1e-12 * c.weighted_cost.max(1.0));
    }
}
