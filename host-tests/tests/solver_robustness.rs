//! Robustness of the restart solver on random lit, non-degenerate LEO geometries (issue 4): with noise-free fluxes
//! the solver recovers the truth within 0.01°.

use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use thermatt::attitude::{solve, PlateModel, Problem, RestartConfig};
use thermatt::flux::{absorbed, cubesat6, AlbedoModel, FluxSample};
use thermatt_cli::commands::restart_study::{study, RestartStudyArgs};
use thermatt_cli::random_geometry::draw;

#[test]
fn restart_solver_recovers_noise_free_truth_on_random_geometries() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
    let plates = cubesat6::<f64>();
    for k in 0..25 {
        let geo = draw(&mut rng, true);
        let ctx = geo.context::<f64>(AlbedoModel::Dissertation).unwrap();
        let mut samples = [FluxSample::default(); 6];
        absorbed(&ctx, &plates, &geo.truth, &mut samples).unwrap();
        let measured = samples.map(|s| s.absorbed_w_m2);
        let model = PlateModel::new(&ctx, &plates);
        let problem = Problem::new(&model, &measured).unwrap();
        // 100 restarts: the study (docs/PERFORMANCE.md) finds 100 % success from 30 restarts on.
        let cfg = RestartConfig {
            restarts: 100,
            ..RestartConfig::default()
        };
        let sol = solve(&problem, &cfg, &[], &mut Xoshiro256PlusPlus::seed_from_u64(k)).unwrap();
        let err = sol.attitude.rotation_angle_to(&geo.truth).to_degrees();
        assert!(
            err <= 0.01,
            "geometry {k} ({:?}, day {:.1}): error {err}°, J {}",
            geo.elements_km_deg,
            geo.days,
            sol.cost
        );
        assert!(sol.attitude.pitch.is_finite() && sol.cost.is_finite());
    }
}

#[test]
fn success_rate_grows_with_restarts() {
    let r = study(&RestartStudyArgs {
        geometries: 20,
        seed: 9,
        tolerance_deg: 0.01,
        counts: vec![1, 3, 10, 30, 100],
        json: true,
    })
    .unwrap();
    let rates: Vec<f64> = r.rows.iter().map(|row| row.success_rate).collect();
    // More restarts can only help on average; allow one geometry of slack between neighbours (pruning and seeds
    // differ per count).
    for w in rates.windows(2) {
        assert!(w[1] + 1.0 / 20.0 >= w[0], "{rates:?}");
    }
    assert!(rates[rates.len() - 1] >= 0.99, "{rates:?}");
    assert!(rates[0] < 1.0, "one restart should sometimes miss: {rates:?}");
}
