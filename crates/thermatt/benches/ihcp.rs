//! One online update of the sequential IHCP estimator, per sensor, f64 and f32.
//!
//! Run: `cargo bench -p thermatt --bench ihcp`. Each iteration pushes the next sample of a slowly varying,
//! slightly noisy trace; after warm-up every push runs one full update (r-step prediction + sensitivities,
//! least squares, nonlinear state advance).
#![allow(missing_docs)]

use core::hint::black_box;
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::RealField;
use thermatt::ihcp::{BeckConfig, Sample, SequentialBeck};
use thermatt::sensor::{drtp1, drtp2, SensorSpec};

fn trace(k: u64, dt: f64) -> (f64, f64) {
    let t = k as f64 * dt;
    // 300 K ± 5 K over 1000 s plus a ±0.03 K deterministic "noise".
    let jitter = ((k.wrapping_mul(2_654_435_761) % 1000) as f64 / 1000.0 - 0.5) * 0.06;
    (t, 300.0 + 5.0 * (t / 1000.0 * core::f64::consts::TAU).sin() + jitter)
}

fn bench_one<T: RealField + Copy, const N: usize, const R: usize>(
    c: &mut Criterion,
    name: &str,
    spec: &SensorSpec,
    dt: f64,
    r: usize,
    front: bool,
) {
    let cfg = BeckConfig::new(spec, dt, 0.05, r);
    let mut est = SequentialBeck::<T, N, R>::new(spec, cfg).unwrap();
    let mut k = 0u64;
    for _ in 0..(4 * r) {
        let (t, y) = trace(k, dt);
        est.push(Sample::new(t, nalgebra::convert::<f64, T>(y)));
        k += 1;
    }
    c.bench_function(name, |b| {
        b.iter(|| {
            let (t, y) = trace(k, dt);
            let y: T = nalgebra::convert(y);
            let s = Sample {
                t_s: t,
                temp_k: y,
                front_k: if front { Some(y) } else { None },
            };
            k += 1;
            black_box(est.push(black_box(s)))
        })
    });
}

fn benches(c: &mut Criterion) {
    bench_one::<f64, 1, 16>(c, "drtp1 lumped N=1 r=10 f64", &drtp1(), 1.0, 10, false);
    bench_one::<f64, 11, 16>(c, "drtp2 1-D N=11 r=10 front+back f64", &drtp2(), 2.0, 10, true);
    bench_one::<f64, 11, 16>(c, "drtp2 1-D N=11 r=10 back only f64", &drtp2(), 2.0, 10, false);
    bench_one::<f32, 11, 16>(c, "drtp2 1-D N=11 r=10 front+back f32", &drtp2(), 2.0, 10, true);
}

criterion_group!(ihcp, benches);
criterion_main!(ihcp);
