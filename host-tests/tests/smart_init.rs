//! The `Smart` policy (issue 10) on the dissertation's nine cases: the closed-form initializer plus refinement,
//! with no random restart at all (k = 0), must find the truth without falling back, and in shadow (case 2.2)
//! pitch and roll with yaw held.

use host_tests::{dissertation_cases, expected_str};
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use thermatt::attitude::{initial_attitude, solve, InitConfig, PlateModel, Policy, Problem, RestartConfig};
use thermatt::flux::{AlbedoModel, FluxSample, Plate};
use thermatt::frames::{wrap_pi, Attitude};

struct Case {
    name: String,
    shadow: bool,
    ctx: thermatt::flux::EpochContext<f64>,
    plates: Vec<Plate<f64>>,
    truth: Attitude<f64>,
    measured: Vec<f64>,
}

fn cases() -> Vec<Case> {
    dissertation_cases()
        .into_iter()
        .map(|(stem, s)| {
            let epoch = s.resolve_epoch().unwrap();
            let ctx = epoch.flux_context::<f64>(AlbedoModel::Dissertation).unwrap();
            let plates: Vec<Plate<f64>> = s.plates::<f64>().unwrap().into_iter().map(|p| p.plate).collect();
            let truth = s.attitude::<f64>().unwrap().unwrap();
            let mut samples = vec![FluxSample::default(); plates.len()];
            thermatt::flux::absorbed(&ctx, &plates, &truth, &mut samples).unwrap();
            Case {
                name: format!("{stem} ({})", expected_str(&s, "case")),
                shadow: epoch.geometry.in_shadow,
                ctx,
                plates,
                truth,
                measured: samples.iter().map(|x| x.absorbed_w_m2).collect(),
            }
        })
        .collect()
}

fn error_deg(case: &Case, found: &Attitude<f64>) -> f64 {
    if case.shadow {
        let dp = (found.pitch - case.truth.pitch).abs();
        let dr = wrap_pi(found.roll - case.truth.roll).abs();
        dp.max(dr).to_degrees()
    } else {
        found.rotation_angle_to(&case.truth).to_degrees()
    }
}

#[test]
fn smart_k0_finds_the_truth_in_every_case_without_fallback() {
    for case in cases() {
        let model = PlateModel::new(&case.ctx, &case.plates);
        let problem = Problem::new(&model, &case.measured).unwrap();
        let cfg = RestartConfig {
            policy: Policy::Smart { restarts: 0 },
            ..RestartConfig::default()
        };
        let sol = solve(&problem, &cfg, &[], &mut Xoshiro256PlusPlus::seed_from_u64(1)).unwrap();
        let err = error_deg(&case, &sol.attitude);
        println!(
            "{}: err {err:.2e}° J {:.2e} descents {} evaluations {} fell back {}",
            case.name, sol.cost, sol.restarts, sol.evaluations, sol.fell_back
        );
        // 0.01° is the replay's requirement for f64 (issue 4).
        assert!(err <= 0.01, "{}: off by {err}°", case.name);
        assert!(sol.initialized && !sol.fell_back, "{}: fell back", case.name);
        // At most the initializer's starts and the jitter descents, no random restart.
        let most = thermatt::attitude::init::MAX_INIT_STARTS + cfg.init.jitter_starts;
        assert!(sol.restarts <= most, "{}: {} descents", case.name, sol.restarts);
        assert_eq!(sol.determined[1], !case.shadow, "{}", case.name);
        if case.shadow {
            assert_eq!(sol.attitude.yaw, 0.0, "{}: yaw must stay held", case.name);
        }
    }
}

#[test]
fn initializer_alone_lands_near_the_truth() {
    for case in cases() {
        let model = PlateModel::new(&case.ctx, &case.plates);
        let problem = Problem::new(&model, &case.measured).unwrap();
        let init = initial_attitude(&problem, &InitConfig::default(), !case.shadow).unwrap();
        let best = init.starts().map(|s| error_deg(&case, s)).fold(f64::INFINITY, f64::min);
        println!(
            "{}: closest start {best:.2}° of {} starts, scale {:.4}",
            case.name, init.count, init.scale_ratio
        );
        // The scan's azimuth step is 10°, and each sample takes one Gauss–Newton step, which removes most of
        // the remaining error: the nearest start is within 0.12° of the truth in every lit case (1° leaves
        // margin; without the step it would be several degrees).
        assert!(best <= 1.0, "{}: nearest start {best}°", case.name);
        if case.shadow {
            // In shadow d = ε c₁ sin²θ₀ A n̂ exactly: the closed form is exact.
            assert!(best <= 1e-9, "{}: shadow closed form off by {best}°", case.name);
        }
    }
}

#[test]
fn cli_solve_with_policy_smart() {
    use thermatt_cli::commands::solve::{report, SolveArgs};
    let (_, scenario) = dissertation_cases()
        .into_iter()
        .find(|(stem, _)| stem == "case-2-1")
        .unwrap();
    let args = |policy: &str| SolveArgs {
        file: "unused.toml".into(),
        json: true,
        restarts: 50,
        seed: 1,
        noise_rel: 0.0,
        albedo: AlbedoModel::Dissertation,
        precision: "f64".into(),
        faithful_steps: false,
        policy: policy.into(),
        smart_restarts: 2,
        sigma_rel: None,
        sigma_floor: None,
        loss: "ls".into(),
    };
    let smart = report(&scenario, &args("smart")).unwrap();
    assert_eq!(smart.policy, "smart");
    assert!(!smart.fell_back);
    // 0.01° as the replay; the initializer's ≤ 10 descents plus k = 2 restarts, not the 50 of --restarts.
    assert!(smart.error_deg.unwrap() <= 0.01, "{:?}", smart.error_deg);
    assert!(smart.restarts <= 12, "{} descents", smart.restarts);
    let faithful = report(&scenario, &args("faithful")).unwrap();
    assert_eq!(faithful.restarts, 50);
    assert!(faithful.error_deg.unwrap() <= 0.01);
}
