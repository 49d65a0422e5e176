//! Estimator tests on short simulated passes (the long passes run in the CLI; see `docs/ESTIMATOR.md`).
//!
//! The simulator here integrates each ДРТП-1 plate with the forward lumped model (RK4, 0.1 s flux steps) under
//! the fluxes of the physical model at the true attitude, and samples it at 1 Hz with Gaussian noise and a
//! quantum, so that the estimator's backward-Euler inverse at 1 s never sees its own model (no inverse crime).

extern crate std;

use super::*;
use crate::flux::{absorbed, cubesat6, FluxSample};
use crate::orbit::{KeplerOrbit, OrbitElements};
use crate::planet::Planet;
use crate::sensor::{drtp1, LumpedPlate};
use crate::sun::FluxDistance;
use nalgebra::RealField;
use rand_xoshiro::rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::format;
use std::vec::Vec;

const DT_S: f64 = 1.0;
const SUBSTEPS: usize = 10;
const SIGMA_K: f64 = 0.05;
const QUANTUM_K: f64 = 0.01;
const FUTURE_STEPS: usize = 10;

fn truth() -> Attitude<f64> {
    Attitude::from_degrees(50.0, 50.0, 50.0).unwrap()
}

/// The case-2 orbit with estimator time 0 at argument of latitude `u0_deg`.
fn provider(u0_deg: f64) -> EpochProvider {
    let planet = Planet::Earth;
    let orbit = KeplerOrbit::new(
        OrbitElements::from_km_deg(400.0, 600.0, 40.0, 50.0, 60.0),
        &planet.constants(),
    )
    .unwrap();
    let t0 = orbit.time_since_node_at_arg_latitude(u0_deg.to_radians()).unwrap();
    EpochProvider {
        planet,
        orbit: OrbitSource::Kepler {
            orbit,
            time_since_node_at_zero_s: t0,
        },
        sun: SunSource::Equinox {
            days_since_vernal_equinox_at_zero: 0.0,
        },
        solar_constant_w_m2: 1398.0,
        flux_distance: FluxDistance::Mean,
        albedo_model: crate::flux::AlbedoModel::Dissertation,
    }
}

fn true_fluxes(p: &EpochProvider, t_s: f64) -> [f64; 6] {
    let g = p.geometry(t_s).unwrap();
    let ctx = p.context::<f64>(&g).unwrap();
    let plates = cubesat6::<f64>();
    let mut out = [FluxSample::<f64>::default(); 6];
    absorbed(&ctx, &plates, &truth(), &mut out).unwrap();
    out.map(|s| s.absorbed_w_m2)
}

/// Noisy, quantised readings (K) of the six plates at 1 Hz for `seconds`, with `fault(channel, t, clean)`
/// returning what the channel reads instead (`None` for no sample).
fn simulate(
    u0_deg: f64,
    seconds: usize,
    seed: u64,
    sigma_k: f64,
    fault: &dyn Fn(usize, f64, f64) -> Option<f64>,
) -> Vec<(f64, [Option<f64>; 6])> {
    let p = provider(u0_deg);
    let spec = drtp1();
    let mut plates = [LumpedPlate::<f64>::new(&spec, 293.15).unwrap(); 6];
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut gauss = || {
        let u = |r: &mut Xoshiro256PlusPlus| ((r.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        let (a, b) = (u(&mut rng), u(&mut rng));
        (-2.0 * a.ln()).sqrt() * (core::f64::consts::TAU * b).cos()
    };
    let h = DT_S / SUBSTEPS as f64;
    let mut q_prev = true_fluxes(&p, 0.0);
    let mut rows = Vec::new();
    for k in 0..=seconds {
        let t = k as f64 * DT_S;
        if k > 0 {
            for j in 1..=SUBSTEPS {
                let tj = t - DT_S + j as f64 * h;
                let q = true_fluxes(&p, tj);
                for (m, plate) in plates.iter_mut().enumerate() {
                    plate.advance(h, q_prev[m], q[m]).unwrap();
                }
                q_prev = q;
            }
        }
        let mut row = [None; 6];
        for (m, plate) in plates.iter().enumerate() {
            let noisy = plate.temp_k() + sigma_k * gauss();
            let read = if sigma_k > 0.0 {
                (noisy / QUANTUM_K).round() * QUANTUM_K
            } else {
                noisy
            };
            row[m] = fault(m, t, read);
        }
        rows.push((t, row));
    }
    rows
}

/// Fault-free readings of `seconds` seconds from argument of latitude `u0_deg` (seed 3).
pub(super) fn simulate_rows(u0_deg: f64, seconds: usize) -> Vec<(f64, [Option<f64>; 6])> {
    simulate(u0_deg, seconds, 3, SIGMA_K, &no_fault)
}

fn no_fault(_: usize, _: f64, v: f64) -> Option<f64> {
    Some(v)
}

fn estimator<T: RealField + Copy>(u0_deg: f64, seed: u64) -> Estimator<T, Xoshiro256PlusPlus> {
    estimator_with(u0_deg, seed, crate::integrity::Protection::STANDARD)
}

/// [`estimator`] with the given upset protection.
pub(super) fn estimator_with<T: RealField + Copy>(
    u0_deg: f64,
    seed: u64,
    protection: crate::integrity::Protection,
) -> Estimator<T, Xoshiro256PlusPlus> {
    estimator_configured(u0_deg, seed, |cfg| cfg.protection = protection)
}

/// [`estimator_with`] with any change to the default configuration.
pub(super) fn estimator_configured<T: RealField + Copy>(
    u0_deg: f64,
    seed: u64,
    change: impl FnOnce(&mut EstimatorConfig<T>),
) -> Estimator<T, Xoshiro256PlusPlus> {
    let mut cfg = EstimatorConfig::for_interval(DT_S, FUTURE_STEPS);
    change(&mut cfg);
    let mut e = Estimator::new(provider(u0_deg), cfg, Xoshiro256PlusPlus::seed_from_u64(seed));
    let spec = drtp1();
    let mut beck = BeckConfig::new(&spec, DT_S, SIGMA_K, FUTURE_STEPS);
    beck.quantum_k = QUANTUM_K;
    for plate in cubesat6::<T>() {
        e.add_channel(&spec, plate.normal_body(), beck).unwrap();
    }
    e
}

/// Runs the estimator over the readings, estimating every `every` samples once all channels have estimates.
fn run<T: RealField + Copy>(
    rows: &[(f64, [Option<f64>; 6])],
    u0_deg: f64,
    every: usize,
) -> Vec<Result<Estimate<T>, EstimatorError>> {
    let mut e = estimator::<T>(u0_deg, 7);
    let mut out = Vec::new();
    for (k, (t, row)) in rows.iter().enumerate() {
        for (m, v) in row.iter().enumerate() {
            if let Some(v) = v {
                e.push(m, Sample::new(*t, nalgebra::convert(*v))).unwrap();
            }
        }
        if k >= 56 && k % every == 0 {
            out.push(e.estimate_latest());
        }
    }
    out
}

fn error_deg<T: RealField + Copy>(est: &Estimate<T>) -> f64 {
    let a = Attitude::new(
        to_f64(est.attitude.pitch),
        to_f64(est.attitude.yaw),
        to_f64(est.attitude.roll),
    )
    .unwrap();
    a.rotation_angle_to(&truth()).to_degrees()
}

fn nadir_error_deg(e: &Estimate<f64>, t: &Attitude<f64>) -> f64 {
    let r = nalgebra::Vector3::new(0.0, 1.0, 0.0);
    let a = e.dcm_orbital_to_body * r;
    let b = t.matrix_a() * r;
    a.dot(&b).clamp(-1.0, 1.0).acos().to_degrees()
}

fn assert_finite<T: RealField + Copy>(e: &Estimate<T>) {
    for x in [e.attitude.pitch, e.attitude.yaw, e.attitude.roll, e.cost] {
        assert!(x.is_finite());
    }
    assert!(e.residuals_w_m2.iter().chain(&e.measured_w_m2).all(|x| x.is_finite()));
    assert!(e.dcm_orbital_to_body.iter().all(|x| x.is_finite()));
    assert!(e.data_age_s.is_finite());
}

#[test]
fn noise_free_sunlit_pass_recovers_attitude_with_all_channels() {
    let rows = simulate(218.0, 110, 1, 0.0, &no_fault);
    let est = run::<f64>(&rows, 218.0, 5);
    assert!(est.len() >= 10);
    for e in &est {
        let e = e.as_ref().unwrap();
        assert_finite(e);
        // Without noise only the inverse solver's own error remains (backward Euler at 1 s against the RK4 truth,
        // ≲ 1 W/m² on slowly varying fluxes): a tenth of a degree, with margin.
        assert!(error_deg(e) < 0.3, "t {} error {}", e.t_s, error_deg(e));
        assert_eq!(e.used.count(), 6, "{:?}", e.exclusions);
        assert!(!e.in_shadow && e.determined == [true; 3]);
        // The estimate lags the newest sample by the solver's latency (r − ½) Δt plus at most the hold.
        assert!(
            (e.data_age_s - (FUTURE_STEPS as f64 - 0.5)).abs() <= 0.5 + 1e-9,
            "{}",
            e.data_age_s
        );
    }
    // After the first (cold) estimate every estimate is warm.
    assert_eq!(est[0].as_ref().unwrap().start, StartKind::Cold);
    assert!(est[1..].iter().all(|e| e.as_ref().unwrap().start == StartKind::Warm));
}

/// Per-estimate bound at σ_T = 0.05 K. At this epoch (u ≈ 218°) rotation about the Sun line is seen only through
/// the planet terms on the dark faces (15–140 W/m²), so σ_q ≈ 2–3 W/m² moves the attitude by ≈ 1–3° (see
/// `docs/ESTIMATOR.md`), with single estimates reaching 6° in the seeded runs here (seed 9, t = 70.5 s, all six
/// channels healthy). 8° bounds that tail; a wrong minimum or a faulty channel left in is tens of degrees off.
const NOISY_BOUND_DEG: f64 = 8.0;

#[test]
fn noisy_sunlit_pass_stays_within_bound() {
    let rows = simulate(218.0, 120, 1, SIGMA_K, &no_fault);
    let est = run::<f64>(&rows, 218.0, 5);
    let errs: Vec<f64> = est.iter().map(|e| error_deg(e.as_ref().unwrap())).collect();
    assert!(errs.iter().all(|&e| e < NOISY_BOUND_DEG), "{errs:?}");
    let mean = errs.iter().sum::<f64>() / errs.len() as f64;
    assert!(mean < 3.0, "mean {mean}");
}

#[test]
fn warm_start_is_cheaper_than_cold() {
    let rows = simulate(218.0, 90, 2, SIGMA_K, &no_fault);
    let est = run::<f64>(&rows, 218.0, 5);
    let cold = est[0].as_ref().unwrap().evaluations;
    let warm = est[1..].iter().map(|e| e.as_ref().unwrap().evaluations).max().unwrap();
    // 200 cold restarts against 1 warm start + 4 restarts: at least ten times fewer evaluations.
    assert!(warm * 10 < cold, "warm {warm} cold {cold}");
}

#[test]
fn deterministic_bit_identical() {
    let rows = simulate(218.0, 90, 3, SIGMA_K, &no_fault);
    let a = run::<f64>(&rows, 218.0, 5);
    let b = run::<f64>(&rows, 218.0, 5);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        let (x, y) = (x.as_ref().unwrap(), y.as_ref().unwrap());
        for (p, q) in [
            (x.attitude.pitch, y.attitude.pitch),
            (x.attitude.yaw, y.attitude.yaw),
            (x.attitude.roll, y.attitude.roll),
            (x.cost, y.cost),
        ] {
            assert_eq!(p.to_bits(), q.to_bits());
        }
        assert_eq!(x.evaluations, y.evaluations);
        for (p, q) in x.residuals_w_m2.iter().zip(&y.residuals_w_m2) {
            assert_eq!(p.to_bits(), q.to_bits());
        }
    }
}

#[test]
fn f32_matches_f64_closely() {
    let rows = simulate(218.0, 90, 4, SIGMA_K, &no_fault);
    let a = run::<f32>(&rows, 218.0, 10);
    for e in &a {
        let e = e.as_ref().unwrap();
        assert_finite(e);
        assert!(error_deg(e) < NOISY_BOUND_DEG, "f32 error {}", error_deg(e));
    }
}

/// Runs a faulted pass; returns the estimates at or after `from_s`.
fn faulted(fault: &dyn Fn(usize, f64, f64) -> Option<f64>, from_s: f64) -> Vec<Estimate<f64>> {
    let rows = simulate(218.0, 100, 5, SIGMA_K, fault);
    run::<f64>(&rows, 218.0, 2)
        .into_iter()
        .map(|e| e.unwrap())
        .inspect(assert_finite)
        .filter(|e| e.t_s >= from_s)
        .collect()
}

#[test]
fn open_thermocouple_nan_is_excluded() {
    let est = faulted(&|m, t, v| Some(if m == 0 && t >= 50.0 { f64::NAN } else { v }), 50.0);
    assert!(!est.is_empty());
    for e in &est {
        assert!(!e.used.contains(0));
        assert_eq!(e.exclusions[0], Some(Exclusion::NonFinite), "t {}", e.t_s);
        assert!(e.faulted().contains(0));
        assert!(error_deg(e) < NOISY_BOUND_DEG, "t {} error {}", e.t_s, error_deg(e));
    }
}

#[test]
fn open_thermocouple_full_scale_is_excluded() {
    // A type K front end with an open junction typically rails to full scale: 1372 °C.
    // On a sunlit face (−Y): losing a dark, planet-facing face costs more accuracy (see docs/ESTIMATOR.md).
    let est = faulted(&|m, t, v| Some(if m == 4 && t >= 50.0 { 1645.15 } else { v }), 50.0);
    for e in &est {
        assert_eq!(e.exclusions[4], Some(Exclusion::OutOfRange), "t {}", e.t_s);
        assert!(error_deg(e) < NOISY_BOUND_DEG, "t {} error {}", e.t_s, error_deg(e));
    }
}

#[test]
fn stuck_channel_is_excluded() {
    let est = faulted(&|m, t, v| Some(if m == 2 && t >= 50.0 { 300.0 } else { v }), 50.0);
    // Detected after `stuck_samples` (10) identical readings; before that the outlier test may catch it.
    for e in est.iter().filter(|e| e.t_s >= 60.0) {
        assert_eq!(e.exclusions[2], Some(Exclusion::Stuck), "t {}", e.t_s);
    }
    for e in &est {
        assert!(error_deg(e) < NOISY_BOUND_DEG, "t {} error {}", e.t_s, error_deg(e));
    }
}

#[test]
fn large_spike_is_rejected_and_channel_recovers() {
    let est = faulted(&|m, t, v| Some(if m == 0 && t == 60.0 { v + 30.0 } else { v }), 40.0);
    let around: Vec<_> = est.iter().filter(|e| (60.0..=64.0).contains(&e.t_s)).collect();
    assert!(!around.is_empty());
    for e in &around {
        assert_eq!(e.exclusions[0], Some(Exclusion::ImpossibleStep), "t {}", e.t_s);
    }
    // Recovered once 5 good samples arrived and the estimates postdate the fault by the latency.
    let late: Vec<_> = est.iter().filter(|e| e.t_s >= 75.0).collect();
    assert!(!late.is_empty() && late.iter().all(|e| e.used.contains(0)));
    assert!(est.iter().all(|e| error_deg(e) < NOISY_BOUND_DEG));
}

#[test]
fn drifting_channel_is_caught_as_outlier() {
    // A reading that drifts by 0.5 K/s (a local heat source, or a failing cold junction) passes every sample
    // screen but biases the channel's flux by ≈ C · 0.5 K/s ≈ 500 W/m²: only the residual test can see it. (A
    // bias comparable to the 5 % model allowance, ≈ 25 W/m² on this face, is not detectable this way.)
    let est = faulted(
        &|m, t, v| Some(if m == 0 && t >= 50.0 { v + 0.5 * (t - 50.0) } else { v }),
        65.0,
    );
    assert!(!est.is_empty());
    for e in &est {
        assert_eq!(e.exclusions[0], Some(Exclusion::Outlier), "t {}", e.t_s);
        assert!(error_deg(e) < NOISY_BOUND_DEG, "t {} error {}", e.t_s, error_deg(e));
    }
}

#[test]
fn stale_channel_is_excluded() {
    let est = faulted(&|m, t, v| if m == 3 && t >= 50.0 { None } else { Some(v) }, 60.0);
    for e in &est {
        assert_eq!(e.exclusions[3], Some(Exclusion::Stale), "t {}", e.t_s);
        assert!(error_deg(e) < NOISY_BOUND_DEG);
    }
}

#[test]
fn too_few_spanning_sensors_is_a_typed_error() {
    // Losing ±X leaves four normals in the Y-Z plane: they do not span 3-D.
    let rows = simulate(218.0, 90, 6, SIGMA_K, &|m, t, v| {
        Some(if (m == 0 || m == 3) && t >= 30.0 { f64::NAN } else { v })
    });
    let est = run::<f64>(&rows, 218.0, 2);
    let late: Vec<_> = est.iter().skip(8).collect();
    assert!(!late.is_empty());
    for e in late {
        match e {
            Err(EstimatorError::NotEnoughSensors {
                usable,
                smallest_eigenvalue,
                exclusions,
            }) => {
                assert_eq!(usable, &4);
                assert!(smallest_eigenvalue.abs() < 1e-9);
                assert_eq!(exclusions[0], Some(Exclusion::NonFinite));
                assert_eq!(exclusions[3], Some(Exclusion::NonFinite));
            }
            other => panic!("expected NotEnoughSensors, got {other:?}"),
        }
    }
}

#[test]
fn shadow_holds_yaw_and_estimates_pitch_and_roll() {
    let rows = simulate(147.0, 80, 8, SIGMA_K, &no_fault);
    let est = run::<f64>(&rows, 147.0, 5);
    assert!(!est.is_empty());
    let t = truth();
    for e in &est {
        let e = e.as_ref().unwrap();
        assert_finite(e);
        assert!(e.in_shadow);
        assert!(!e.observability.yaw_observable && e.determined == [true, false, true]);
        // Held at 0 (or at 180° after the pitch equivalence of the range reduction).
        assert!(e.attitude.yaw == 0.0 || e.attitude.yaw.abs() == core::f64::consts::PI);
        // Planet IR sees only the nadir direction, which depends on ϑ and γ alone (A's r column): compare the
        // body-frame nadir directions.
        let err = nadir_error_deg(e, &t);
        assert!(err < 3.0, "t {} pitch/roll (nadir) error {err}", e.t_s);
    }
}

#[test]
fn non_finite_time_and_bad_channel_are_errors() {
    let mut e = estimator::<f64>(218.0, 1);
    assert!(matches!(
        e.estimate(f64::NAN),
        Err(EstimatorError::NonFiniteTime { .. })
    ));
    assert!(matches!(e.estimate_latest(), Err(EstimatorError::NoEstimates)));
    assert!(matches!(
        e.push(9, Sample::new(0.0, 300.0)),
        Err(EstimatorError::NoSuchChannel { index: 9, count: 6 })
    ));
    assert!(matches!(
        e.push_all(0.0, &[300.0; 5]),
        Err(EstimatorError::SampleCount { .. })
    ));
    // Display names the numbers.
    let text = format!("{}", EstimatorError::NoSuchChannel { index: 9, count: 6 });
    assert!(text.contains('9') && text.contains('6'));
}

#[test]
fn footprint_is_fixed_and_bounded() {
    // No heap: the whole estimator is one value. Print the sizes for docs/PERFORMANCE.estimator.md and bound them
    // so that a capacity change that would blow an MCU stack is noticed (64 KiB in f32).
    let f32_size = core::mem::size_of::<Estimator<f32, Xoshiro256PlusPlus>>();
    let f64_size = core::mem::size_of::<Estimator<f64, Xoshiro256PlusPlus>>();
    let estimate = core::mem::size_of::<Estimate<f32>>();
    std::println!("Estimator<f32> {f32_size} B, Estimator<f64> {f64_size} B, Estimate<f32> {estimate} B");
    assert!(f32_size < 64 * 1024, "{f32_size}");
    assert!(estimate < 2048, "{estimate}");
}

#[test]
fn a_future_timestamp_on_one_channel_does_not_stale_the_others() {
    // Channel 4's (−Y, sunlit) clock jumps 1000 s ahead at t = 50 s (a corrupt timestamp that still increases).
    let rows = simulate(218.0, 100, 9, SIGMA_K, &no_fault);
    let mut e = estimator::<f64>(218.0, 1);
    let mut out = Vec::new();
    for (k, (t, row)) in rows.iter().enumerate() {
        for (m, v) in row.iter().enumerate() {
            let tm = if m == 4 && *t >= 50.0 { t + 1000.0 } else { *t };
            e.push(m, Sample::new(tm, v.unwrap())).unwrap();
        }
        if k >= 60 && k % 5 == 0 {
            out.push(e.estimate_latest().unwrap());
        }
    }
    assert!(!out.is_empty());
    for est in &out {
        assert_finite(est);
        assert!(!est.used.contains(4), "t {}", est.t_s);
        assert_eq!(est.used.count(), 5, "t {} {:?}", est.t_s, est.exclusions);
        assert!(est.data_age_s.abs() < 20.0, "{}", est.data_age_s);
        assert!(
            error_deg(est) < NOISY_BOUND_DEG,
            "t {} error {}",
            est.t_s,
            error_deg(est)
        );
    }
}

/// A six-channel f32 estimator with the compact flux context (Q = 0) and its slots in caller storage, configured as
/// `estimator` is.
fn compact_estimator(
    slots: &mut [Option<Channel<f32>>; 6],
    u0_deg: f64,
    seed: u64,
    albedo_model: crate::flux::AlbedoModel,
) -> Estimator<f32, Xoshiro256PlusPlus, 0, &mut [Option<Channel<f32>>; 6]> {
    let mut p = provider(u0_deg);
    p.albedo_model = albedo_model;
    let mut e = Estimator::with_storage(
        slots,
        p,
        EstimatorConfig::for_interval(DT_S, FUTURE_STEPS),
        Xoshiro256PlusPlus::seed_from_u64(seed),
    );
    let spec = drtp1();
    let mut beck = BeckConfig::new(&spec, DT_S, SIGMA_K, FUTURE_STEPS);
    beck.quantum_k = QUANTUM_K;
    for plate in cubesat6::<f32>() {
        e.add_channel(&spec, plate.normal_body(), beck).unwrap();
    }
    e
}

#[test]
fn compact_context_and_caller_storage_give_the_same_estimates() {
    // The dissertation albedo model never reads the quadrature table, and the slots' location does not enter the
    // arithmetic: the microcontroller form must reproduce the default estimator bit for bit.
    let rows = simulate(218.0, 90, 3, SIGMA_K, &no_fault);
    let mut full = estimator::<f32>(218.0, 7);
    let mut slots = [None; 6];
    let mut compact = compact_estimator(&mut slots, 218.0, 7, crate::flux::AlbedoModel::Dissertation);
    assert_eq!((compact.capacity(), full.capacity()), (6, MAX_CHANNELS));
    let mut compared = 0;
    for (k, (t, row)) in rows.iter().enumerate() {
        for (m, v) in row.iter().enumerate() {
            let s = Sample::new(*t, *v.as_ref().unwrap() as f32);
            assert_eq!(full.push(m, s).unwrap(), compact.push(m, s).unwrap());
        }
        if k >= 56 && k % 5 == 0 {
            let (a, b) = (full.estimate_latest(), compact.estimate_latest());
            let (a, b) = (a.unwrap(), b.unwrap());
            assert_eq!(a.attitude, b.attitude, "t {}", a.t_s);
            assert_eq!((a.cost, a.used, a.evaluations), (b.cost, b.used, b.evaluations));
            assert_eq!(a.residuals_w_m2, b.residuals_w_m2);
            compared += 1;
        }
    }
    assert!(compared >= 6, "{compared}");
}

#[test]
fn compact_context_rejects_the_quadrature_model_with_a_typed_error() {
    let rows = simulate(218.0, 70, 3, SIGMA_K, &no_fault);
    let mut slots = [None; 6];
    let mut e = compact_estimator(&mut slots, 218.0, 7, crate::flux::AlbedoModel::Quadrature);
    for (t, row) in &rows {
        for (m, v) in row.iter().enumerate() {
            e.push(m, Sample::new(*t, *v.as_ref().unwrap() as f32)).unwrap();
        }
    }
    match e.estimate_latest() {
        Err(EstimatorError::Flux(crate::flux::FluxError::QuadratureUnavailable { capacity, needed })) => {
            assert_eq!(capacity, 0);
            assert_eq!(needed, crate::flux::quadrature::NODES);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn caller_storage_bounds_the_channels_and_is_cleared() {
    let spec = drtp1();
    let beck = BeckConfig::new(&spec, DT_S, SIGMA_K, FUTURE_STEPS);
    let plates = cubesat6::<f64>();
    // Storage left over from an earlier estimator: `with_storage` clears it in place.
    let mut slots: [Option<Channel<f64>>; 3] = [Some(Channel::new(&spec, plates[0].normal_body(), beck).unwrap()); 3];
    let mut e = Estimator::<f64, Xoshiro256PlusPlus, 0, _>::with_storage(
        &mut slots,
        provider(218.0),
        EstimatorConfig::for_interval(DT_S, FUTURE_STEPS),
        Xoshiro256PlusPlus::seed_from_u64(1),
    );
    assert_eq!((e.channel_count(), e.capacity()), (0, 3));
    assert!((0..3).all(|i| e.channel(i).is_none()));
    for p in &plates[..3] {
        e.add_channel(&spec, p.normal_body(), beck).unwrap();
    }
    assert_eq!(
        e.add_channel(&spec, plates[3].normal_body(), beck),
        Err(EstimatorError::TooManyChannels { max: 3 })
    );
    assert_eq!(e.channel_count(), 3);
}
