//! The end-to-end estimator, six ДРТП-1 channels on the case-2 orbit (u₀ = 218°, sunlit), σ_T = 0.05 K at 1 Hz,
//! r = 10:
//!
//! * one warm-started estimate (previous solution 10 s old + 4 random restarts), f64 and f32;
//! * one cold estimate with 1000 random restarts (default pruning), f64;
//! * the warm/cold ratio, timed in the same run and printed.
//!
//! The estimate includes the epoch (orbit, Sun, flux context), the alignment of the six channels and the solve.
//! Run: `cargo bench -p thermatt --bench estimator`.

use core::hint::black_box;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use rand_xoshiro::rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::time::Instant;
use thermatt::estimator::{EpochProvider, Estimator, EstimatorConfig, OrbitSource, SunSource};
use thermatt::flux::{absorbed, cubesat6, AlbedoModel, FluxSample};
use thermatt::frames::Attitude;
use thermatt::ihcp::{BeckConfig, Sample};
use thermatt::nalgebra::{convert, RealField};
use thermatt::orbit::{KeplerOrbit, OrbitElements};
use thermatt::planet::Planet;
use thermatt::sensor::{drtp1, LumpedPlate};
use thermatt::sun::FluxDistance;

const R: usize = 10;

fn provider() -> EpochProvider {
    let orbit = KeplerOrbit::new(
        OrbitElements::from_km_deg(400.0, 600.0, 40.0, 50.0, 60.0),
        &Planet::Earth.constants(),
    )
    .unwrap();
    let t0 = orbit.time_since_node_at_arg_latitude(218f64.to_radians()).unwrap();
    EpochProvider {
        planet: Planet::Earth,
        orbit: OrbitSource::Kepler {
            orbit,
            time_since_node_at_zero_s: t0,
        },
        sun: SunSource::Equinox {
            days_since_vernal_equinox_at_zero: 0.0,
        },
        solar_constant_w_m2: 1398.0,
        flux_distance: FluxDistance::Mean,
        albedo_model: AlbedoModel::Dissertation,
    }
}

/// 1 Hz readings (K) of the six plates for 80 s (RK4 at 0.1 s flux steps, σ 0.05 K, 0.01 K quantum).
fn readings() -> Vec<[f64; 6]> {
    let p = provider();
    let truth = Attitude::from_degrees(50.0, 50.0, 50.0).unwrap();
    let plates = cubesat6::<f64>();
    let flux = |t: f64| {
        let g = p.geometry(t).unwrap();
        let ctx = p.context::<f64>(&g).unwrap();
        let mut out = [FluxSample::<f64>::default(); 6];
        absorbed(&ctx, &plates, &truth, &mut out).unwrap();
        out.map(|s| s.absorbed_w_m2)
    };
    let mut model = [LumpedPlate::<f64>::new(&drtp1(), 293.15).unwrap(); 6];
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut gauss = || {
        let u = |r: &mut Xoshiro256PlusPlus| ((r.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        let (a, b) = (u(&mut rng), u(&mut rng));
        (-2.0 * a.ln()).sqrt() * (core::f64::consts::TAU * b).cos()
    };
    let mut q0 = flux(0.0);
    let mut out = Vec::new();
    for k in 0..=80 {
        if k > 0 {
            for j in 1..=10 {
                let q = flux(k as f64 - 1.0 + j as f64 * 0.1);
                for m in 0..6 {
                    model[m].advance(0.1, q0[m], q[m]).unwrap();
                }
                q0 = q;
            }
        }
        out.push(model.map(|p| ((p.temp_k() + 0.05 * gauss()) / 0.01).round() * 0.01));
    }
    out
}

/// An estimator fed 80 s of readings that has made one estimate at t = 60.5 s; returns it and the next time.
fn primed<T: RealField + Copy>(cold_restarts: usize) -> (Estimator<T, Xoshiro256PlusPlus>, f64) {
    let mut cfg = EstimatorConfig::<T>::for_interval(1.0, R);
    cfg.cold_restarts = cold_restarts;
    let mut e = Estimator::new(provider(), cfg, Xoshiro256PlusPlus::seed_from_u64(3));
    let spec = drtp1();
    let mut beck = BeckConfig::new(&spec, 1.0, 0.05, R);
    beck.quantum_k = 0.01;
    for p in cubesat6::<T>() {
        e.add_channel(&spec, p.normal_body(), beck).unwrap();
    }
    for (k, row) in readings().iter().enumerate() {
        let t = k as f64;
        for (m, &y) in row.iter().enumerate() {
            e.push(m, Sample::new(t, convert(y))).unwrap();
        }
        if k == 70 {
            e.estimate(60.5).unwrap();
        }
    }
    (e, 70.5)
}

fn bench_warm<T: RealField + Copy>(c: &mut Criterion, name: &str) {
    let (e, t) = primed::<T>(200);
    c.bench_function(name, |b| {
        b.iter_batched(
            || e.clone(),
            |mut e| black_box(e.estimate(black_box(t)).unwrap()),
            BatchSize::SmallInput,
        )
    });
}

fn bench_cold(c: &mut Criterion) {
    let (mut e, t) = primed::<f64>(1000);
    e.forget_solution();
    let mut group = c.benchmark_group("estimator cold");
    group.sample_size(20);
    group.bench_function("cold estimate, 1000 restarts, f64", |b| {
        b.iter_batched(
            || e.clone(),
            |mut e| black_box(e.estimate(black_box(t)).unwrap()),
            BatchSize::SmallInput,
        )
    });
    group.finish();
}

/// Times warm and cold estimates back to back and prints the ratio (one run, same machine state).
fn ratio() {
    let (warm, t) = primed::<f64>(200);
    let (mut cold, _) = primed::<f64>(1000);
    cold.forget_solution();
    let time = |e: &Estimator<f64, Xoshiro256PlusPlus>, n: usize| {
        let start = Instant::now();
        for _ in 0..n {
            let mut x = e.clone();
            black_box(x.estimate(t).unwrap());
        }
        start.elapsed().as_secs_f64() / n as f64
    };
    let w = time(&warm, 2000);
    let c = time(&cold, 20);
    println!(
        "estimator ratio: warm {:.1} µs, cold (1000 restarts) {:.2} ms, cold/warm = {:.0}",
        w * 1e6,
        c * 1e3,
        c / w
    );
}

fn benches(c: &mut Criterion) {
    bench_warm::<f64>(c, "warm estimate, 6 channels, f64");
    bench_warm::<f32>(c, "warm estimate, 6 channels, f32");
    bench_cold(c);
    ratio();
}

criterion_group!(estimator, benches);
criterion_main!(estimator);
