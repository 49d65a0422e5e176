//! The inverse solvers with arbitrary temperature streams: the online IHCP (`ihcp::PlateEstimator`, lumped
//! ДРТП-1 and 11-node ДРТП-2) alone, and the whole `estimator::Estimator` (channels → IHCP → fluxes → attitude)
//! on the six-face CubeSat, in f64 and f32. Readings include NaN, ±inf, huge steps, stuck values; timestamps
//! repeat, go backwards or jump; estimates are asked for at arbitrary times.
//!
//! Invariants: no panic; every flux estimate the IHCP returns is finite (flux, σ_q ≥ 0, times with
//! start ≤ end, model temperature); every field of an `Ok` attitude estimate is finite (angles, DCM,
//! quaternion, cost, residuals, measured fluxes, σ_q, data age, candidates), its counts are bounded (used ≤
//! channels, candidates ≤ 8, descents ≤ the first solve's restarts plus, for the outlier test, one re-solve
//! per channel from two starts and the warm restarts), and an excluded channel is never used.
//!
//! Harness bounds (time per input): ≤ 400 samples, ≤ 6 estimates, cold restarts ≤ 4, warm ≤ 2.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use thermatt::estimator::{EpochProvider, Estimate, Estimator, EstimatorConfig, OrbitSource, SunSource};
use thermatt::flux::plate::cubesat6;
use thermatt::flux::AlbedoModel;
use thermatt::ihcp::{BeckConfig, PlateEstimator, Sample, PLATE_R_MAX};
use thermatt::nalgebra::RealField;
use thermatt::orbit::{KeplerOrbit, OrbitElements};
use thermatt::planet::{Planet, SOLAR_CONSTANT_DISSERTATION_W_M2};
use thermatt::sensor::{drtp1, drtp2, SensorSpec};
use thermatt::sun::FluxDistance;
use thermatt_fuzz::{f64_of, finite, Num};

const MAX_SAMPLES: usize = 400;
const MAX_ESTIMATES: usize = 6;

#[derive(Debug, Arbitrary)]
enum Reading {
    /// The smooth base trace.
    Nominal,
    /// An arbitrary value (°C).
    Value(Num),
    /// The base trace plus an arbitrary step (K).
    Step(Num),
    /// The previous reading again (stuck).
    Stuck,
}

#[derive(Debug, Arbitrary)]
enum Event {
    /// `n` nominal samples at the nominal interval (to get past warm-up).
    Run(u8),
    /// One sample: time advance (s; may be 0, negative, NaN, huge) and a reading per channel.
    Sample { advance: Num, readings: Vec<Reading> },
    /// Estimate at the aligned time, or at an arbitrary one.
    Estimate(Option<Num>),
    /// Forget the previous solution (the next estimate starts cold).
    Forget,
}

#[derive(Debug, Arbitrary)]
struct Input {
    single: bool,
    drtp2: bool,
    sigma: Num,
    future_steps: u8,
    dt: Num,
    base_c: Num,
    swing_k: Num,
    cold: u8,
    warm: u8,
    seed: u64,
    orbit: [Num; 4],
    estimator: bool,
    events: Vec<Event>,
}

fn spec(input: &Input) -> SensorSpec {
    if input.drtp2 {
        drtp2()
    } else {
        drtp1()
    }
}

fn check_estimate<T: RealField + Copy>(e: &Estimate<T>, max_descents: usize) {
    let a = e.attitude;
    for (v, what) in [(a.pitch, "pitch"), (a.yaw, "yaw"), (a.roll, "roll"), (e.cost, "cost")] {
        finite(f64_of(v), what);
    }
    finite(e.t_s, "t_s");
    finite(e.data_age_s, "data_age_s");
    for v in e.dcm_orbital_to_body.iter() {
        finite(f64_of(*v), "dcm");
    }
    let q = e.quaternion;
    for v in [q.w, q.i, q.j, q.k] {
        finite(f64_of(v), "quaternion");
    }
    for m in 0..e.channels {
        finite(f64_of(e.residuals_w_m2[m]), "residual");
        finite(f64_of(e.measured_w_m2[m]), "measured");
        finite(f64_of(e.sigma_w_m2[m]), "sigma_q");
        assert!(f64_of(e.measured_w_m2[m]) >= 0.0);
        if e.used.contains(m) {
            assert!(e.exclusions[m].is_none(), "channel {m} used and excluded");
        }
    }
    assert!(e.used.count() <= e.channels);
    assert!(e.used.count() >= 3, "an estimate from {} channels", e.used.count());
    assert!(e.candidate_count <= e.candidates.len());
    for c in e.candidates.iter().take(e.candidate_count).flatten() {
        for v in [c.attitude.pitch, c.attitude.yaw, c.attitude.roll, c.cost] {
            finite(f64_of(v), "candidate");
        }
    }
    assert!(e.descents <= max_descents, "{} descents > {max_descents}", e.descents);
}

fn ihcp_only<T: RealField + Copy>(input: &Input, beck: BeckConfig, dt: f64) {
    let Ok(mut est) = PlateEstimator::<T>::new(&spec(input), beck) else {
        return;
    };
    let (base, swing) = (input.base_c.get(-100.0, 120.0), input.swing_k.get(-30.0, 30.0));
    let (mut t, mut last, mut n) = (0.0f64, base + 273.15, 0usize);
    let push = |t: f64, y: f64, est: &mut PlateEstimator<T>| {
        let out = est.push(Sample::new(t, nalgebra_convert::<T>(y)));
        if let Some(q) = out.estimate {
            finite(f64_of(q.absorbed_flux_w_m2), "IHCP flux");
            finite(f64_of(q.sigma_w_m2), "IHCP sigma_q");
            assert!(f64_of(q.sigma_w_m2) >= 0.0);
            finite(f64_of(q.front_k), "IHCP front temperature");
            finite(q.t_start_s, "t_start");
            finite(q.t_end_s, "t_end");
            assert!(q.t_start_s <= q.t_end_s, "interval {}..{}", q.t_start_s, q.t_end_s);
        }
    };
    for ev in &input.events {
        match ev {
            Event::Run(k) => {
                for _ in 0..usize::from(*k) {
                    if n >= MAX_SAMPLES {
                        return;
                    }
                    t += dt;
                    last = base + 273.15 + swing * (t / 600.0).sin();
                    push(t, last, &mut est);
                    n += 1;
                }
            }
            Event::Sample { advance, readings } => {
                if n >= MAX_SAMPLES {
                    return;
                }
                t += advance.get(-2.0 * dt, 5.0 * dt);
                let nominal = base + 273.15 + swing * (t / 600.0).sin();
                let y = match readings.first() {
                    None | Some(Reading::Nominal) => nominal,
                    Some(Reading::Value(v)) => v.get(-300.0, 1500.0) + 273.15,
                    Some(Reading::Step(s)) => nominal + s.get(-100.0, 100.0),
                    Some(Reading::Stuck) => last,
                };
                last = y;
                push(t, y, &mut est);
                n += 1;
            }
            Event::Estimate(_) | Event::Forget => {}
        }
    }
}

fn nalgebra_convert<T: RealField + Copy>(x: f64) -> T {
    thermatt::nalgebra::convert(x)
}

fn whole<T: RealField + Copy>(input: &Input, beck: BeckConfig, dt: f64) {
    let o = &input.orbit;
    let el = OrbitElements::from_km_deg(
        o[0].get(200.0, 2000.0),
        o[0].get(200.0, 2000.0) + o[1].get(0.0, 1000.0),
        o[2].get(0.0, 360.0),
        o[3].get(0.0, 180.0),
        60.0,
    );
    let Ok(orbit) = KeplerOrbit::new(el, &Planet::Earth.constants()) else {
        return;
    };
    let provider = EpochProvider {
        planet: Planet::Earth,
        orbit: OrbitSource::Kepler {
            orbit,
            time_since_node_at_zero_s: 0.0,
        },
        sun: SunSource::Equinox {
            days_since_vernal_equinox_at_zero: 0.0,
        },
        solar_constant_w_m2: SOLAR_CONSTANT_DISSERTATION_W_M2,
        flux_distance: FluxDistance::Mean,
        albedo_model: AlbedoModel::Dissertation,
    };
    let mut cfg = EstimatorConfig::<T>::for_interval(dt, beck.future_steps);
    cfg.cold_restarts = usize::from(input.cold % 5);
    cfg.warm_restarts = usize::from(input.warm % 3);
    let channels = 6usize;
    // The first solve: the cold restarts (≥ 1), or the warm start and the warm restarts; the outlier test then
    // re-solves once per channel left out, from two starts plus the warm restarts.
    let max_descents = cfg.cold_restarts.max(1).max(cfg.warm_restarts + 1) + channels * (2 + cfg.warm_restarts);
    let mut est = Estimator::new(provider, cfg, Xoshiro256PlusPlus::seed_from_u64(input.seed));
    let s = spec(input);
    for p in cubesat6::<T>() {
        if est.add_channel(&s, p.normal_body(), beck).is_err() {
            return;
        }
    }
    let (base, swing) = (input.base_c.get(-100.0, 120.0), input.swing_k.get(-30.0, 30.0));
    let nominal = |t: f64, m: usize| base + 273.15 + swing * (t / 600.0 + m as f64).sin();
    let (mut t, mut n, mut estimates) = (0.0f64, 0usize, 0usize);
    let mut last = [base + 273.15; 6];
    for ev in &input.events {
        match ev {
            Event::Run(k) => {
                for _ in 0..usize::from(*k) {
                    if n >= MAX_SAMPLES {
                        return;
                    }
                    t += dt;
                    for (m, slot) in last.iter_mut().enumerate() {
                        *slot = nominal(t, m);
                    }
                    let temps: Vec<T> = last.iter().map(|&y| nalgebra_convert(y)).collect();
                    let _ = est.push_all(t, &temps);
                    n += 1;
                }
            }
            Event::Sample { advance, readings } => {
                if n >= MAX_SAMPLES {
                    return;
                }
                t += advance.get(-2.0 * dt, 5.0 * dt);
                for (m, slot) in last.iter_mut().enumerate() {
                    *slot = match readings.get(m) {
                        None | Some(Reading::Nominal) => nominal(t, m),
                        Some(Reading::Value(v)) => v.get(-300.0, 1500.0) + 273.15,
                        Some(Reading::Step(s)) => nominal(t, m) + s.get(-100.0, 100.0),
                        Some(Reading::Stuck) => *slot,
                    };
                }
                let temps: Vec<T> = last.iter().map(|&y| nalgebra_convert(y)).collect();
                let _ = est.push_all(t, &temps);
                n += 1;
            }
            Event::Estimate(at) => {
                if estimates >= MAX_ESTIMATES {
                    continue;
                }
                estimates += 1;
                let r = match at {
                    None => est.estimate_latest(),
                    Some(x) => est.estimate(x.get(t - 100.0, t + 10.0)),
                };
                if let Ok(e) = r {
                    check_estimate(&e, max_descents);
                }
            }
            Event::Forget => est.forget_solution(),
        }
    }
    if let Some(ta) = est.aligned_time() {
        finite(ta, "aligned time");
    }
}

fn run<T: RealField + Copy>(input: &Input) {
    let dt = input.dt.get(0.1, 10.0);
    let r = usize::from(input.future_steps) % (PLATE_R_MAX + 2);
    let mut beck = BeckConfig::new(&spec(input), dt, input.sigma.get(0.001, 0.5), r);
    beck.quantum_k = 0.01;
    ihcp_only::<T>(input, beck, dt);
    if input.estimator && dt.is_finite() && dt > 0.0 && (1..=PLATE_R_MAX).contains(&r) {
        whole::<T>(input, beck, dt);
    }
}

fuzz_target!(|input: Input| {
    if input.single {
        run::<f32>(&input);
    } else {
        run::<f64>(&input);
    }
});
