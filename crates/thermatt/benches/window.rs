//! The joint window fit against one snapshot, side by side (issue 12): case 1.3's orbit (500 km circular,
//! Ω = 30°, i = 20°, equinox), the six-plate CubeSat, inertially fixed truth (−40°, 0°, 110°) at the first epoch,
//! noise-free fluxes, epochs every 60 s.
//!
//! * group `window fit`: one snapshot determination (`solve`, `Smart` policy, 8 restarts), the weighted snapshot
//!   (a 1-epoch window fit) and full window fits over 5 and 20 epochs (3 snapshot seeds + 8 random starts,
//!   Gauss–Newton/LM), so the ratio of the medians is the cost of a window relative to a snapshot;
//! * group `one evaluation`: one snapshot J evaluation (`Problem::evaluate`) against one window evaluation
//!   (J_w, gradient and normal equations) over 5 and 20 epochs.
//!
//! Run: `cargo bench -p thermatt --bench window`.

use core::hint::black_box;
use criterion::{criterion_group, criterion_main, Criterion};
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use thermatt::attitude::{
    solve, FluxModel, Loss, Motion, NoiseModel, PlateModel, Policy, Problem, RestartConfig, Window, WindowConfig,
    WindowEpoch,
};
use thermatt::epoch::EpochGeometry;
use thermatt::flux::{cubesat6, EpochContext, FluxEnvironment, Plate};
use thermatt::frames::Attitude;
use thermatt::nalgebra::Matrix3;
use thermatt::orbit::{KeplerOrbit, OrbitElements};
use thermatt::planet::{Planet, SOLAR_CONSTANT_DISSERTATION_W_M2};
use thermatt::sun::{FluxDistance, SunModel};

struct Pass {
    contexts: Vec<EpochContext<f64>>,
    b: Vec<Matrix3<f64>>,
    times: Vec<f64>,
    measured: Vec<Vec<f64>>,
    sigma: Vec<Vec<f64>>,
    plates: [Plate<f64>; 6],
}

fn pass(epochs: usize) -> Pass {
    let orbit = KeplerOrbit::new(
        OrbitElements::from_km_deg(500.0, 500.0, 30.0, 20.0, 0.0),
        &Planet::Earth.constants(),
    )
    .unwrap();
    let truth = Attitude::from_degrees(-40.0, 0.0, 110.0).unwrap();
    let noise = NoiseModel::new(0.03, 0.5).unwrap();
    let mut p = Pass {
        contexts: Vec::new(),
        b: Vec::new(),
        times: Vec::new(),
        measured: Vec::new(),
        sigma: Vec::new(),
        plates: cubesat6(),
    };
    for i in 0..epochs {
        let t = 60.0 * i as f64;
        let state = orbit.state_at_time_since_node(t).unwrap();
        let sun = SunModel::Equinox {
            days_since_vernal_equinox: t / 86400.0,
        }
        .geometry(Planet::Earth)
        .unwrap();
        let g = EpochGeometry::new(
            Planet::Earth,
            &state,
            &sun,
            SOLAR_CONSTANT_DISSERTATION_W_M2,
            FluxDistance::Mean,
        )
        .unwrap();
        let env = FluxEnvironment::for_planet(&g.planet_constants, g.solar_flux_w_m2);
        let ctx = EpochContext::new(&env, &g.b_matrix, &g.sun_eq, g.radius_m).unwrap();
        let b0 = p.b.first().copied().unwrap_or(g.b_matrix);
        let a = Attitude::from_matrix_a(&(truth.matrix_a() * b0 * g.b_matrix.transpose())).unwrap();
        let mut q = [0.0; 6];
        let mut j = [[0.0; 3]; 6];
        PlateModel::new(&ctx, &p.plates).evaluate(&a, &mut q, &mut j).unwrap();
        p.sigma.push(q.iter().map(|&v| noise.sigma(v)).collect());
        p.measured.push(q.to_vec());
        p.contexts.push(ctx);
        p.b.push(g.b_matrix);
        p.times.push(t);
    }
    p
}

fn bench(c: &mut Criterion) {
    let p = pass(20);
    let models: Vec<PlateModel<'_, f64>> = p.contexts.iter().map(|ctx| PlateModel::new(ctx, &p.plates)).collect();
    let epochs: Vec<WindowEpoch<'_, f64, PlateModel<'_, f64>>> = (0..models.len())
        .map(|k| WindowEpoch {
            model: &models[k],
            measured_w_m2: &p.measured[k],
            sigma_w_m2: &p.sigma[k],
            time_s: p.times[k],
            equatorial_to_orbital: p.b[k],
        })
        .collect();
    let w1 = Window::new(&epochs[..1], Motion::inertial(), 0).unwrap();
    let w5 = Window::new(&epochs[..5], Motion::inertial(), 0).unwrap();
    let w20 = Window::new(&epochs[..20], Motion::inertial(), 0).unwrap();
    let problem = Problem::new(&models[0], &p.measured[0]).unwrap();
    let snap_cfg = RestartConfig {
        restarts: 30,
        policy: Policy::Smart { restarts: 8 },
        ..RestartConfig::default()
    };
    let cfg = WindowConfig::default();
    let mut group = c.benchmark_group("window fit");
    group.sample_size(20);
    group.bench_function("snapshot solve (Smart, 8 restarts)", |b| {
        b.iter(|| {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
            black_box(solve(black_box(&problem), &snap_cfg, &[], &mut rng).unwrap())
        })
    });
    for (name, w) in [
        ("1 epoch (weighted snapshot)", &w1),
        ("5 epochs", &w5),
        ("20 epochs", &w20),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
                black_box(w.fit(&cfg, &[], &mut rng).unwrap())
            })
        });
    }
    group.finish();
    let at = Attitude::from_degrees(-35.0, 5.0, 100.0).unwrap();
    let mut group = c.benchmark_group("one evaluation");
    group.bench_function("snapshot J", |b| {
        b.iter(|| black_box(problem.evaluate(black_box(&at)).unwrap()))
    });
    for (name, w) in [("window 5 epochs", &w5), ("window 20 epochs", &w20)] {
        group.bench_function(name, |b| {
            b.iter(|| black_box(w.evaluate(black_box(&at), &Loss::LeastSquares).unwrap()))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
