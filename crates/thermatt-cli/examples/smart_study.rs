//! The `Smart`-policy study behind `docs/INIT.md` (issue 10): success rate of the closed-form initializer plus
//! k random restarts against the dissertation's 1000 random restarts, and a generic multi-start
//! Levenberg–Marquardt baseline, over random lit LEO geometries.
//!
//! Geometry: circular Earth orbits, altitude U(300, 1500) km, Ω U(0°, 360°), i U(0°, 180°), u U(0°, 360°), the
//! dissertation's Sun model at Δt U(0, 365) days (S = S₀/L², S₀ = 1398 W/m²), the dissertation albedo model,
//! uniformly random attitudes, the six-sensor CubeSat (ЭКОМ-2). Epochs in shadow are redrawn. Fluxes are the
//! forward model's at the truth, times (1 + δ N(0, 1)), clamped at 0.
//!
//! Success of a method on one geometry: its solution is in the basin of the best of `Faithful` 1000 restarts,
//! i.e. the rotation is within 1° of it, or its J ≤ 2 J_F + 6 W²/m⁴ (the solver's ambiguity threshold: κ = 2
//! and a floor of 1 W²/m⁴ per sensor).
//!
//! Run from the repository root:
//!
//! ```sh
//! cargo run --release -p thermatt-cli --example smart_study -- --geometries 10000 --threads 2 --seed 2026
//! ```
//!
//! Options: `--noise 0,0.03` (the levels), `--azimuth N` and `--jitter-deg D` (the Smart rows' initializer).
#![allow(missing_docs)]

use rand_xoshiro::rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::time::Instant;
use thermatt::attitude::{solve, Evaluation, FluxModel, InitConfig, PlateModel, Policy, Problem, RestartConfig};
use thermatt::flux::{absorbed, cubesat6, EpochContext, FluxEnvironment, FluxSample, Plate};
use thermatt::frames::{equatorial_to_orbital, Attitude};
use thermatt::nalgebra::{Matrix3, Vector3};
use thermatt::planet::{Planet, SOLAR_CONSTANT_DISSERTATION_W_M2};
use thermatt::sun::{FluxDistance, SunModel};

const SMART_K: [usize; 5] = [0, 1, 2, 4, 8];
const FAITHFUL_N: [usize; 2] = [10, 100];
const LM_N: [usize; 7] = [1, 2, 4, 8, 16, 32, 64];

fn uniform(rng: &mut Xoshiro256PlusPlus) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

fn gaussian(rng: &mut Xoshiro256PlusPlus) -> f64 {
    let u1 = ((rng.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
    let u2 = uniform(rng);
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// A random lit epoch context.
fn random_epoch(rng: &mut Xoshiro256PlusPlus) -> EpochContext<f64> {
    let planet = Planet::Earth;
    let constants = planet.constants();
    loop {
        let h = 300e3 + 1200e3 * uniform(rng);
        let raan = 2.0 * std::f64::consts::PI * uniform(rng);
        let inc = std::f64::consts::PI * uniform(rng);
        let u = 2.0 * std::f64::consts::PI * uniform(rng);
        let days = 365.0 * uniform(rng);
        let Ok(sun) = (SunModel::Equinox {
            days_since_vernal_equinox: days,
        })
        .geometry(planet) else {
            continue;
        };
        let Ok(s_flux) = sun.solar_flux_w_m2(SOLAR_CONSTANT_DISSERTATION_W_M2, FluxDistance::Mean) else {
            continue;
        };
        let env = FluxEnvironment::for_planet(&constants, s_flux);
        let b = equatorial_to_orbital(raan, inc, u);
        let Ok(ctx) = EpochContext::new(&env, &b, &sun.direction_eq, constants.mean_radius_m + h) else {
            continue;
        };
        if !ctx.in_shadow() {
            return ctx;
        }
    }
}

fn random_attitude(rng: &mut Xoshiro256PlusPlus) -> Attitude<f64> {
    loop {
        let q = [0; 4].map(|_| gaussian(rng));
        if let Ok(a) = Attitude::from_quaternion(q) {
            return a;
        }
    }
}

/// A generic Levenberg–Marquardt on the same residuals and Jacobian (Marquardt's diagonal scaling, λ ×10 on a
/// rejected step and ÷10 on an accepted one), from one start. Returns (attitude, J, evaluations).
fn levenberg_marquardt<M: FluxModel<f64>>(
    problem: &Problem<'_, f64, M>,
    start: Attitude<f64>,
) -> (Attitude<f64>, f64, usize) {
    let normal = |e: &Evaluation<f64>| {
        let mut jtj = Matrix3::zeros();
        let mut jtr = Vector3::zeros();
        for (row, &r) in e.jacobian.iter().zip(e.residual.iter()).take(e.count) {
            let g = Vector3::new(row[0], row[1], row[2]);
            jtj += g * g.transpose();
            jtr += g * r;
        }
        (jtj, jtr)
    };
    let mut x = start.reduced();
    let Ok(mut ev) = problem.evaluate(&x) else {
        return (x, f64::INFINITY, 1);
    };
    let mut evals = 1;
    let mut lambda = 1e-3;
    for _ in 0..100 {
        let (jtj, jtr) = normal(&ev);
        if jtr.norm() * 2.0 <= 1e-8 {
            break;
        }
        let mut accepted = false;
        let mut small = false;
        for _ in 0..12 {
            let d = jtj + Matrix3::from_diagonal(&(jtj.diagonal().add_scalar(1e-12) * lambda));
            let Some(ch) = d.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let step = -ch.solve(&jtr);
            let Ok(trial) = Attitude::new(x.pitch + step.x, x.yaw + step.y, x.roll + step.z) else {
                break;
            };
            let trial = trial.reduced();
            evals += 1;
            match problem.evaluate(&trial) {
                Ok(te) if te.cost < ev.cost => {
                    small = step.abs().max() <= 1.5e-9;
                    x = trial;
                    ev = te;
                    lambda = (lambda * 0.1).max(1e-12);
                    accepted = true;
                    break;
                }
                _ => lambda *= 10.0,
            }
        }
        if !accepted || small {
            break;
        }
    }
    (x, ev.cost, evals)
}

#[derive(Default, Clone)]
struct Tally {
    n: usize,
    faithful_found_truth: usize,
    faithful_evals: usize,
    faithful_n_ok: [usize; FAITHFUL_N.len()],
    faithful_n_evals: [usize; FAITHFUL_N.len()],
    smart_ok: [usize; SMART_K.len()],
    smart_fell_back: [usize; SMART_K.len()],
    smart_evals: [usize; SMART_K.len()],
    smart_ok_no_fallback: [usize; SMART_K.len()],
    lm_ok: [usize; LM_N.len()],
    lm_evals: [usize; LM_N.len()],
    faithful_seconds: f64,
    smart0_seconds: f64,
}

impl Tally {
    fn add(&mut self, o: &Tally) {
        self.n += o.n;
        self.faithful_found_truth += o.faithful_found_truth;
        self.faithful_evals += o.faithful_evals;
        for i in 0..FAITHFUL_N.len() {
            self.faithful_n_ok[i] += o.faithful_n_ok[i];
            self.faithful_n_evals[i] += o.faithful_n_evals[i];
        }
        for i in 0..SMART_K.len() {
            self.smart_ok[i] += o.smart_ok[i];
            self.smart_fell_back[i] += o.smart_fell_back[i];
            self.smart_evals[i] += o.smart_evals[i];
            self.smart_ok_no_fallback[i] += o.smart_ok_no_fallback[i];
        }
        for i in 0..LM_N.len() {
            self.lm_ok[i] += o.lm_ok[i];
            self.lm_evals[i] += o.lm_evals[i];
        }
        self.faithful_seconds += o.faithful_seconds;
        self.smart0_seconds += o.smart0_seconds;
    }
}

fn one_geometry(index: u64, seed: u64, noise: f64, init: InitConfig<f64>, plates: &[Plate<f64>; 6], t: &mut Tally) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let ctx = random_epoch(&mut rng);
    let truth = random_attitude(&mut rng);
    let mut samples = [FluxSample::<f64>::default(); 6];
    if absorbed(&ctx, plates, &truth, &mut samples).is_err() {
        return;
    }
    let q = samples.map(|s| (s.absorbed_w_m2 * (1.0 + noise * gaussian(&mut rng))).max(0.0));
    let model = PlateModel::new(&ctx, plates);
    let Ok(problem) = Problem::new(&model, &q) else {
        return;
    };
    let faithful_cfg = RestartConfig::<f64>::default();
    let clock = Instant::now();
    let Ok(reference) = solve(&problem, &faithful_cfg, &[], &mut rng) else {
        return;
    };
    t.faithful_seconds += clock.elapsed().as_secs_f64();
    t.n += 1;
    t.faithful_evals += reference.evaluations;
    if reference.attitude.rotation_angle_to(&truth).to_degrees() <= 1.0 {
        t.faithful_found_truth += 1;
    }
    let tolerance = faithful_cfg.ambiguity_ratio * reference.cost + faithful_cfg.ambiguity_floor_w2_m4 * 6.0;
    let same_basin = |att: &Attitude<f64>, cost: f64| {
        att.rotation_angle_to(&reference.attitude).to_degrees() <= 1.0 || cost <= tolerance
    };
    for (i, &n) in FAITHFUL_N.iter().enumerate() {
        let cfg = RestartConfig {
            restarts: n,
            ..faithful_cfg
        };
        if let Ok(s) = solve(&problem, &cfg, &[], &mut rng) {
            t.faithful_n_ok[i] += usize::from(same_basin(&s.attitude, s.cost));
            t.faithful_n_evals[i] += s.evaluations;
        }
    }
    for (i, &k) in SMART_K.iter().enumerate() {
        let cfg = RestartConfig {
            policy: Policy::Smart { restarts: k },
            init,
            ..faithful_cfg
        };
        let clock = Instant::now();
        if let Ok(s) = solve(&problem, &cfg, &[], &mut rng) {
            if k == 0 {
                t.smart0_seconds += clock.elapsed().as_secs_f64();
            }
            t.smart_ok[i] += usize::from(same_basin(&s.attitude, s.cost));
            t.smart_fell_back[i] += usize::from(s.fell_back);
            t.smart_evals[i] += s.evaluations;
        }
        // The same without the fall-back restarts: what the initializer and k restarts achieve alone.
        let bare = RestartConfig { restarts: 0, ..cfg };
        if let Ok(s) = solve(&problem, &bare, &[], &mut rng) {
            t.smart_ok_no_fallback[i] += usize::from(same_basin(&s.attitude, s.cost));
        }
    }
    // Multi-start LM: the prefix best over the same sequence of uniform starts.
    let mut best: Option<(Attitude<f64>, f64)> = None;
    let mut evals = 0;
    let mut next = 0;
    for start_index in 0..*LM_N.last().unwrap_or(&1) {
        let start = thermatt::attitude::restarts::random_start::<f64, _>(&mut rng, true);
        let (att, cost, e) = levenberg_marquardt(&problem, start);
        evals += e;
        if best.is_none_or(|(_, c)| cost < c) {
            best = Some((att, cost));
        }
        if LM_N.get(next) == Some(&(start_index + 1)) {
            if let Some((a, c)) = best {
                t.lm_ok[next] += usize::from(same_basin(&a, c));
            }
            t.lm_evals[next] += evals;
            next += 1;
        }
    }
}

fn run(geometries: u64, threads: u64, seed: u64, noise: f64, init: InitConfig<f64>) -> Tally {
    let plates = cubesat6::<f64>();
    let mut total = Tally::default();
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|th| {
                let plates = &plates;
                scope.spawn(move || {
                    let mut t = Tally::default();
                    let mut i = th;
                    while i < geometries {
                        one_geometry(i, seed, noise, init, plates, &mut t);
                        i += threads;
                    }
                    t
                })
            })
            .collect();
        for h in handles {
            if let Ok(t) = h.join() {
                total.add(&t);
            }
        }
    });
    total
}

fn pct(a: usize, n: usize) -> String {
    format!("{:.2} %", 100.0 * a as f64 / n.max(1) as f64)
}

fn report(noise: f64, t: &Tally) {
    let n = t.n;
    println!("\n### δ = {:.0} % flux noise, {n} lit geometries\n", noise * 100.0);
    println!(
        "Faithful 1000 within 1° of the truth in {}; mean {:.0} evaluations, {:.2} ms per solve.\n",
        pct(t.faithful_found_truth, n),
        t.faithful_evals as f64 / n.max(1) as f64,
        1e3 * t.faithful_seconds / n.max(1) as f64
    );
    println!("| method | success (same basin as Faithful 1000) | without fall-back | fell back | mean evaluations |");
    println!("|---|---:|---:|---:|---:|");
    for (i, &k) in SMART_K.iter().enumerate() {
        println!(
            "| Smart k = {k} | {} | {} | {} | {:.0} |",
            pct(t.smart_ok[i], n),
            pct(t.smart_ok_no_fallback[i], n),
            pct(t.smart_fell_back[i], n),
            t.smart_evals[i] as f64 / n.max(1) as f64
        );
    }
    for (i, &m) in FAITHFUL_N.iter().enumerate() {
        println!(
            "| Faithful {m} | {} | — | — | {:.0} |",
            pct(t.faithful_n_ok[i], n),
            t.faithful_n_evals[i] as f64 / n.max(1) as f64
        );
    }
    for (i, &m) in LM_N.iter().enumerate() {
        println!(
            "| multi-start LM, {m} starts | {} | — | — | {:.0} |",
            pct(t.lm_ok[i], n),
            t.lm_evals[i] as f64 / n.max(1) as f64
        );
    }
    println!(
        "\nSmart k = 0 mean wall time {:.3} ms per solve (inside the study, {} threads sharing the machine).",
        1e3 * t.smart0_seconds / n.max(1) as f64,
        THREADS_NOTE.with(|c| *c.borrow())
    );
}

thread_local! {
    static THREADS_NOTE: std::cell::RefCell<u64> = const { std::cell::RefCell::new(1) };
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let value = |name: &str, default: u64| -> u64 {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    };
    let geometries = value("--geometries", 10_000);
    let threads = value("--threads", 2).max(1);
    let seed = value("--seed", 2026);
    THREADS_NOTE.with(|c| *c.borrow_mut() = threads);
    // Initializer settings for the Smart rows (defaults: InitConfig::default()).
    let defaults = InitConfig::<f64>::default();
    let init = InitConfig {
        azimuth_samples: value("--azimuth", defaults.azimuth_samples as u64) as usize,
        jitter_rad: (value("--jitter-deg", 10) as f64).to_radians(),
        ..defaults
    };
    println!(
        "initializer: {} azimuth samples, jitter {:.0}°",
        init.azimuth_samples,
        init.jitter_rad.to_degrees()
    );
    println!(
        "smart_study: {geometries} geometries per noise level, seed {seed}, {threads} threads (success: rotation \
         within 1° of the best of Faithful 1000, or J ≤ 2 J_F + 6 W²/m⁴)"
    );
    let levels: Vec<f64> = match args.iter().position(|a| a == "--noise").and_then(|i| args.get(i + 1)) {
        Some(v) => v.split(',').filter_map(|x| x.parse().ok()).collect(),
        None => vec![0.0, 0.03],
    };
    for noise in levels {
        let clock = Instant::now();
        let t = run(geometries, threads, seed, noise, init);
        report(noise, &t);
        println!("(wall time {:.0} s)", clock.elapsed().as_secs_f64());
    }
}
