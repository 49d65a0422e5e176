//! Replay of the dissertation's nine reference cases (SPEC §7) through the attitude solver.
//!
//! For each case the measured fluxes are the forward model's at the true angles. Then:
//! * each published starting point converges, to the truth (rotation error ≤ 0.01° in f64 and ≤ 0.05° in f32,
//!   with J tiny against the flux scale) or to a distinct local minimum (see `published_starts_converge`);
//! * the restart solver with a fixed seed finds the truth;
//! * case 2.2 (shadow) is solved with yaw held; its pitch and roll match and yaw is reported as undetermined.
//!
//! Rotations, not raw angles, are compared (case 1.2 may converge to ψ = ±180°).

use host_tests::{dissertation_cases, expected_starts_deg, expected_str};
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use thermatt::attitude::{descend, solve, DescentConfig, PlateModel, Problem, RestartConfig, StopReason};
use thermatt::flux::{AlbedoModel, Plate};
use thermatt::frames::Attitude;
use thermatt::nalgebra::RealField;
use thermatt_cli::scenario::Scenario;

struct Case<T> {
    name: String,
    shadow: bool,
    ctx: thermatt::flux::EpochContext<T>,
    plates: Vec<Plate<T>>,
    truth: Attitude<T>,
    measured: Vec<T>,
    starts: Vec<Attitude<T>>,
}

fn load<T: RealField + Copy>(stem: &str, s: &Scenario) -> Case<T> {
    let epoch = s.resolve_epoch().unwrap();
    let ctx = epoch.flux_context::<T>(AlbedoModel::Dissertation).unwrap();
    let plates: Vec<Plate<T>> = s.plates::<T>().unwrap().into_iter().map(|p| p.plate).collect();
    let truth = s.attitude::<T>().unwrap().unwrap();
    let mut samples = vec![thermatt::flux::FluxSample::default(); plates.len()];
    thermatt::flux::absorbed(&ctx, &plates, &truth, &mut samples).unwrap();
    let measured = samples.iter().map(|x| x.absorbed_w_m2).collect();
    let starts = expected_starts_deg(s)
        .into_iter()
        .map(|[p, y, r]| {
            Attitude::from_degrees(
                thermatt::nalgebra::convert(p),
                thermatt::nalgebra::convert(y),
                thermatt::nalgebra::convert(r),
            )
            .unwrap()
        })
        .collect();
    Case {
        name: format!("{stem} ({})", expected_str(s, "case")),
        shadow: epoch.geometry.in_shadow,
        ctx,
        plates,
        truth,
        measured,
        starts,
    }
}

fn deg<T: RealField + Copy>(x: T) -> f64 {
    f(x).to_degrees()
}

/// The error that matters: the full rotation when yaw is observable; pitch and roll when it is held.
fn error_deg<T: RealField + Copy>(case: &Case<T>, found: &Attitude<T>) -> f64 {
    if case.shadow {
        let dp = deg(found.pitch - case.truth.pitch).abs();
        let dr = deg(thermatt::frames::wrap_pi(found.roll - case.truth.roll)).abs();
        dp.max(dr)
    } else {
        deg(found.rotation_angle_to(&case.truth))
    }
}

/// Every published start converges, by (3.79)/(3.80), either to the truth or to a distinct local minimum that the
/// restart solver can tell apart from it (J above the ambiguity floor of 1 W²/m⁴ per sensor). Returns how many
/// reached the truth.
///
/// The dissertation reports that all 27 published starts reach the truth. On the corrected model (errata §8) several
/// of them lie in the basin of a genuine local minimum (a smooth minimum: zero gradient, every neighbour higher);
/// no local descent can leave it, so this test checks what must hold instead. docs/DEVIATIONS.md ("Attitude
/// solver") lists the starts and their minima; `thermatt replay` prints the table.
fn published_starts_converge<T: RealField + Copy>(tolerance_deg: f64, cost_scale: f64, faithful: bool) -> usize {
    let mut reached = 0;
    for (stem, s) in dissertation_cases() {
        let case = load::<T>(&stem, &s);
        let model = PlateModel::new(&case.ctx, &case.plates);
        let problem = Problem::new(&model, &case.measured).unwrap();
        let mut cfg = DescentConfig::<T> {
            faithful_steps: faithful,
            max_iterations: 400,
            ..DescentConfig::default()
        };
        if case.shadow {
            cfg.free[1] = false;
        }
        let flux_scale: f64 = case.measured.iter().map(|q| f(*q).powi(2)).sum::<f64>();
        for start in &case.starts {
            let start = if case.shadow {
                Attitude {
                    yaw: T::zero(),
                    ..*start
                }
            } else {
                *start
            };
            let d = descend(&problem, &start, &cfg).unwrap();
            let err = error_deg(&case, &d.attitude);
            let cost = f(d.cost);
            let what = format!(
                "{}: start {:?} → {:?} err {err:.6}° J {cost:e} stop {:?} after {} iterations",
                case.name,
                start.to_degrees().map(f),
                d.attitude.to_degrees().map(f),
                d.stop,
                d.iterations
            );
            assert!(
                matches!(d.stop, StopReason::GradientSmall | StopReason::AnglesStuck),
                "{what}"
            );
            if err <= tolerance_deg {
                assert!(
                    cost <= cost_scale * flux_scale,
                    "{what}: J against Σq² = {flux_scale:e}"
                );
                reached += 1;
            } else {
                assert!(
                    err > 1.0 && cost > 6.0,
                    "{what}: neither the truth nor a distinct minimum"
                );
            }
        }
    }
    reached
}

#[test]
fn published_starts_converge_f64() {
    // 0.01° is the requirement; J/Σq² ≤ 1e-20 is f64 rounding (ε² ≈ 5e-32 per term, with margin for the
    // conditioning of the fit). At least half of the 27 starts reach the truth in either step mode.
    assert!(published_starts_converge::<f64>(0.01, 1e-20, false) >= 14);
    assert!(published_starts_converge::<f64>(0.01, 1e-20, true) >= 14);
}

#[test]
fn published_starts_converge_f32() {
    // 0.05° is the requirement; J/Σq² ≤ 1e-10 is f32 rounding (ε ≈ 6e-8 per flux, squared, with margin).
    assert!(published_starts_converge::<f32>(0.05, 1e-10, false) >= 14);
}

#[test]
fn published_starts_plus_restarts_find_the_truth_in_f32() {
    for (stem, s) in dissertation_cases() {
        let case = load::<f32>(&stem, &s);
        let model = PlateModel::new(&case.ctx, &case.plates);
        let problem = Problem::new(&model, &case.measured).unwrap();
        let cfg = RestartConfig {
            restarts: 100,
            ..RestartConfig::default()
        };
        let sol = solve(&problem, &cfg, &case.starts, &mut Xoshiro256PlusPlus::seed_from_u64(7)).unwrap();
        let err = error_deg(&case, &sol.attitude);
        assert!(err <= 0.05, "{}: f32 solution off by {err}°", case.name);
        assert_eq!(sol.restarts, 103);
    }
}

#[test]
fn restarts_with_fixed_seed_find_the_truth() {
    for (stem, s) in dissertation_cases() {
        let case = load::<f64>(&stem, &s);
        let model = PlateModel::new(&case.ctx, &case.plates);
        let problem = Problem::new(&model, &case.measured).unwrap();
        let cfg = RestartConfig {
            restarts: 200,
            ..RestartConfig::default()
        };
        let sol = solve(&problem, &cfg, &[], &mut Xoshiro256PlusPlus::seed_from_u64(2020)).unwrap();
        let err = error_deg(&case, &sol.attitude);
        assert!(err <= 0.01, "{}: restart solution off by {err}°", case.name);
        assert_eq!(sol.determined[1], !case.shadow, "{}", case.name);
        assert_eq!(sol.observability.yaw_observable, !case.shadow, "{}", case.name);
        if case.shadow {
            assert_eq!(sol.attitude.yaw, 0.0, "{}: yaw must be held at 0", case.name);
        }
    }
}

fn f<T: RealField + Copy>(x: T) -> f64 {
    x.to_subset().unwrap()
}
