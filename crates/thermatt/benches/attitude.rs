//! The attitude solver on the six-sensor CubeSat, case 2.1 (SPEC §7), noise-free fluxes from the true attitude:
//!
//! * a cold determination with 1000 random restarts, f64 and f32, with the default restart pruning and, side by
//!   side, without it (the ratio of the two is the pruning speed-up);
//! * one descent from one random start (the median over a fixed set of starts);
//! * cold `Faithful` (1000 random restarts) against cold `Smart` (closed-form initializer, refinement, k = 0 and
//!   k = 8 random restarts) side by side in one group, f64 and f32; the ratio of the medians is the speed-up
//!   (issue 10). The evaluations per solve are printed before the group runs.
//! * issue 12: the unweighted solve against the weighted one (noise model 3 % + 0.5 W/m², least squares and
//!   Huber), 1000 restarts each, side by side in one group, f64 and f32, on case 2.1's fluxes with a fixed ±3 %
//!   perturbation; the ratio of the medians is the cost of weighting, the bound and the verdict (both paths
//!   compute the bound and verdict; the weighted one adds one evaluation per candidate, and Huber its IRLS passes).
//!
//! Run: `cargo bench -p thermatt --bench attitude`.

use core::hint::black_box;
use criterion::{criterion_group, criterion_main, Criterion};
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use thermatt::attitude::restarts::random_start;
use thermatt::attitude::{descend, solve, DescentConfig, Loss, NoiseModel, PlateModel, Policy, Problem, RestartConfig};
use thermatt::flux::{absorbed, cubesat6, EpochContext, FluxEnvironment, FluxSample, Plate};
use thermatt::frames::{equatorial_to_orbital, Attitude};
use thermatt::nalgebra::{convert, RealField, Vector3};
use thermatt::planet::{Planet, SOLAR_CONSTANT_DISSERTATION_W_M2};

struct Setup<T> {
    ctx: EpochContext<T>,
    plates: [Plate<T>; 6],
    measured: [T; 6],
}

fn setup<T: RealField + Copy>() -> Setup<T> {
    let deg = core::f64::consts::PI / 180.0;
    let env = FluxEnvironment::for_planet(&Planet::Earth.constants(), SOLAR_CONSTANT_DISSERTATION_W_M2);
    let b = equatorial_to_orbital(40.0 * deg, 50.0 * deg, 81.0 * deg);
    let ctx = EpochContext::new(&env, &b, &Vector3::new(1.0, 0.0, 0.0), 6_371e3 + 406.458e3).unwrap();
    let plates = cubesat6::<T>();
    let truth = Attitude::from_degrees(convert(50.0), convert(50.0), convert(50.0)).unwrap();
    let mut out = [FluxSample::<T>::default(); 6];
    absorbed(&ctx, &plates, &truth, &mut out).unwrap();
    Setup {
        ctx,
        plates,
        measured: out.map(|s| s.absorbed_w_m2),
    }
}

fn bench_solve<T: RealField + Copy>(c: &mut Criterion, name: &str, prune: bool) {
    let s = setup::<T>();
    let model = PlateModel::new(&s.ctx, &s.plates);
    let problem = Problem::new(&model, &s.measured).unwrap();
    let cfg = RestartConfig::<T> {
        prune_ratio: if prune {
            RestartConfig::<T>::default().prune_ratio
        } else {
            None
        },
        ..RestartConfig::default()
    };
    let mut group = c.benchmark_group("cold determination");
    group.sample_size(20);
    group.bench_function(name, |b| {
        b.iter(|| {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
            black_box(solve(black_box(&problem), &cfg, &[], &mut rng).unwrap())
        })
    });
    group.finish();
}

fn bench_descent(c: &mut Criterion) {
    let s = setup::<f64>();
    let model = PlateModel::new(&s.ctx, &s.plates);
    let problem = Problem::new(&model, &s.measured).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
    let mut starts: Vec<Attitude<f64>> = (0..101).map(|_| random_start(&mut rng, true)).collect();
    // The start whose descent takes the median number of iterations.
    let cfg = DescentConfig::default();
    starts.sort_by_key(|st| descend(&problem, st, &cfg).unwrap().iterations);
    let median = starts[50];
    let iterations = descend(&problem, &median, &cfg).unwrap().iterations;
    c.bench_function(
        &format!("one descent, median start ({iterations} iterations), f64"),
        |b| b.iter(|| black_box(descend(black_box(&problem), &median, &cfg).unwrap())),
    );
}

fn bench_policies<T: RealField + Copy>(c: &mut Criterion, precision: &str) {
    let s = setup::<T>();
    let model = PlateModel::new(&s.ctx, &s.plates);
    let problem = Problem::new(&model, &s.measured).unwrap();
    let faithful = RestartConfig::<T>::default();
    let smart = |k| RestartConfig::<T> {
        policy: Policy::Smart { restarts: k },
        ..RestartConfig::default()
    };
    let configs = [
        ("Faithful 1000", faithful),
        ("Smart k=0", smart(0)),
        ("Smart k=8", smart(8)),
    ];
    for (name, cfg) in &configs {
        let sol = solve(&problem, cfg, &[], &mut Xoshiro256PlusPlus::seed_from_u64(1)).unwrap();
        eprintln!(
            "{name}, {precision}: {} evaluations, {} descents, J {:e}, fell back {}",
            sol.evaluations,
            sol.restarts,
            sol.cost.to_subset().unwrap_or(f64::NAN),
            sol.fell_back
        );
    }
    let mut group = c.benchmark_group(format!("cold policy, {precision}"));
    group.sample_size(20);
    for (name, cfg) in &configs {
        group.bench_function(*name, |b| {
            b.iter(|| {
                let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
                black_box(solve(black_box(&problem), cfg, &[], &mut rng).unwrap())
            })
        });
    }
    group.finish();
}

fn bench_weighted<T: RealField + Copy>(c: &mut Criterion, precision: &str) {
    let s = setup::<T>();
    let perturb = [0.03, -0.03, 0.015, -0.015, 0.03, -0.03];
    let measured: [T; 6] = core::array::from_fn(|m| s.measured[m] * convert(1.0 + perturb[m]));
    let model = PlateModel::new(&s.ctx, &s.plates);
    let problem = Problem::new(&model, &measured).unwrap();
    let noise = NoiseModel::new(convert(0.03), convert(0.5)).unwrap();
    let configs = [
        ("unweighted", RestartConfig::<T>::default()),
        (
            "weighted LS",
            RestartConfig::<T> {
                noise: Some(noise),
                ..RestartConfig::default()
            },
        ),
        (
            "weighted Huber",
            RestartConfig::<T> {
                noise: Some(noise),
                loss: Loss::huber(),
                ..RestartConfig::default()
            },
        ),
    ];
    for (name, cfg) in &configs {
        let sol = solve(&problem, cfg, &[], &mut Xoshiro256PlusPlus::seed_from_u64(1)).unwrap();
        eprintln!(
            "{name}, {precision}: {} evaluations, {} descents, {} IRLS passes, confident {}",
            sol.evaluations, sol.restarts, sol.irls_passes, sol.verdict.confident
        );
    }
    let mut group = c.benchmark_group(format!("weighted vs unweighted, 1000 restarts, {precision}"));
    group.sample_size(20);
    for (name, cfg) in &configs {
        group.bench_function(*name, |b| {
            b.iter(|| {
                let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
                black_box(solve(black_box(&problem), cfg, &[], &mut rng).unwrap())
            })
        });
    }
    group.finish();
}

fn benches(c: &mut Criterion) {
    bench_weighted::<f64>(c, "f64");
    bench_weighted::<f32>(c, "f32");
    bench_policies::<f64>(c, "f64");
    bench_policies::<f32>(c, "f32");
    bench_solve::<f64>(c, "1000 restarts, f64, pruned", true);
    bench_solve::<f64>(c, "1000 restarts, f64, unpruned", false);
    bench_solve::<f32>(c, "1000 restarts, f32, pruned", true);
    bench_descent(c);
}

criterion_group!(attitude, benches);
criterion_main!(attitude);
