//! One evaluation of the absorbed flux and its gradient for the six-sensor CubeSat, with a precomputed epoch
//! context (dissertation albedo model, f64 and f32; the quadrature albedo model, f64 and f32), and the cost of
//! building the epoch context itself.
//!
//! Run: `cargo bench -p thermatt --bench flux`.

use core::hint::black_box;
use criterion::{criterion_group, criterion_main, Criterion};
use thermatt::flux::{absorbed, cubesat6, AlbedoModel, EpochContext, FluxEnvironment, FluxSample};
use thermatt::frames::{equatorial_to_orbital, Attitude};
use thermatt::nalgebra::{RealField, Vector3};
use thermatt::planet::{Planet, SOLAR_CONSTANT_DISSERTATION_W_M2};

fn env(model: AlbedoModel) -> FluxEnvironment {
    FluxEnvironment::for_planet(&Planet::Earth.constants(), SOLAR_CONSTANT_DISSERTATION_W_M2).with_albedo_model(model)
}

/// Case 2.1 geometry (SPEC §7): Ω = 40°, i = 50°, u = 81°, Sun at the vernal equinox; r ≈ R + 455 km. Specular
/// epoch, so the dissertation path exercises φ₁, the glint and (for some faces) the diffuse fall-back.
fn context<T: RealField + Copy>(model: AlbedoModel) -> EpochContext<T> {
    let deg = core::f64::consts::PI / 180.0;
    let b = equatorial_to_orbital(40.0 * deg, 50.0 * deg, 81.0 * deg);
    EpochContext::new(&env(model), &b, &Vector3::new(1.0, 0.0, 0.0), 6_371e3 + 455e3).unwrap()
}

fn bench_eval<T: RealField + Copy>(c: &mut Criterion, name: &str, model: AlbedoModel) {
    let ctx = context::<T>(model);
    let sensors = cubesat6::<T>();
    let att = Attitude::from_degrees(
        thermatt::nalgebra::convert(50.0),
        thermatt::nalgebra::convert(50.0),
        thermatt::nalgebra::convert(50.0),
    )
    .unwrap();
    let mut out = [FluxSample::<T>::default(); 6];
    c.bench_function(name, |bch| {
        bch.iter(|| {
            absorbed(black_box(&ctx), black_box(&sensors), black_box(&att), &mut out).unwrap();
            black_box(&out);
        })
    });
}

fn benches(c: &mut Criterion) {
    bench_eval::<f64>(
        c,
        "absorbed+gradient, 6 sensors, dissertation, f64",
        AlbedoModel::Dissertation,
    );
    bench_eval::<f32>(
        c,
        "absorbed+gradient, 6 sensors, dissertation, f32",
        AlbedoModel::Dissertation,
    );
    bench_eval::<f64>(
        c,
        "absorbed+gradient, 6 sensors, quadrature, f64",
        AlbedoModel::Quadrature,
    );
    bench_eval::<f32>(
        c,
        "absorbed+gradient, 6 sensors, quadrature, f32",
        AlbedoModel::Quadrature,
    );
    c.bench_function("epoch context, dissertation, f64", |bch| {
        bch.iter(|| black_box(context::<f64>(black_box(AlbedoModel::Dissertation))))
    });
    c.bench_function("epoch context, quadrature, f64", |bch| {
        bch.iter(|| black_box(context::<f64>(black_box(AlbedoModel::Quadrature))))
    });
}

criterion_group! {
    name = flux;
    config = Criterion::default().sample_size(50).warm_up_time(core::time::Duration::from_millis(500))
        .measurement_time(core::time::Duration::from_secs(2));
    targets = benches
}
criterion_main!(flux);
