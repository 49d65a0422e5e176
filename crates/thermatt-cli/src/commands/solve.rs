//! `thermatt solve FILE [--json] [--restarts N] [--seed S] [--noise-rel X] [--policy faithful|smart]
//! [--smart-restarts K]`: attitude from measured fluxes.
//!
//! `--policy faithful` (the default) is the dissertation's random restarts; `--policy smart` starts from the
//! closed-form initializer (`thermatt::attitude::init`), adds K random restarts, and falls back to `--restarts N`
//! random restarts when the initializer's residual is poor.
//!
//! The measured absorbed fluxes come from `[measurement] absorbed_flux_w_m2 = [...]`, one per sensor in order.
//! Without a `[measurement]` they are simulated from `[attitude]` with the forward model, optionally with relative
//! Gaussian noise q (1 + δ·N(0, 1)), clamped at 0.

use super::flux::parse_albedo;
use super::{print_json, CommandError};
use crate::scenario::Scenario;
use rand_xoshiro::rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;
use std::path::PathBuf;
use thermatt::attitude::{solve, DescentConfig, PlateModel, Policy, Problem, RestartConfig};
use thermatt::flux::{self, AlbedoModel, FluxSample};
use thermatt::frames::Attitude;
use thermatt::nalgebra::{convert, RealField};

/// Arguments of `thermatt solve`.
#[derive(Debug, Clone, clap::Args)]
pub struct SolveArgs {
    /// Scenario TOML file with sensors and either `[measurement]` or `[attitude]`.
    pub file: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Number of random restarts (the dissertation uses 1000).
    #[arg(long, default_value_t = 1000)]
    pub restarts: usize,
    /// Seed of the restart (and noise) generator; the same seed gives bit-identical results.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Relative 1σ Gaussian noise added to simulated fluxes (e.g. 0.03 for 3 %). Ignored with `[measurement]`.
    #[arg(long, default_value_t = 0.0)]
    pub noise_rel: f64,
    /// Albedo model of the solver (and of the simulation): `dissertation` or `quadrature`.
    #[arg(long, default_value = "dissertation", value_parser = parse_albedo)]
    pub albedo: AlbedoModel,
    /// Arithmetic precision of the solve: `f64` (default) or `f32` (as on the flight MCU).
    #[arg(long, default_value = "f64", value_parser = ["f32", "f64"])]
    pub precision: String,
    /// Take every vector step as the dissertation does, instead of only steps that lower J.
    #[arg(long)]
    pub faithful_steps: bool,
    /// Start policy: `faithful` (random restarts only, as the dissertation) or `smart` (closed-form initializer,
    /// refinement, `--smart-restarts` random restarts, and `--restarts` only as the fall-back).
    #[arg(long, default_value = "faithful", value_parser = ["faithful", "smart"])]
    pub policy: String,
    /// Random restarts after the initializer with `--policy smart` (k).
    #[arg(long, default_value_t = 0)]
    pub smart_restarts: usize,
}

/// One distinct local minimum.
#[derive(Debug, Clone, Serialize)]
pub struct CandidateReport {
    /// Pitch ϑ (deg).
    pub pitch_deg: f64,
    /// Yaw ψ (deg).
    pub yaw_deg: f64,
    /// Roll γ (deg).
    pub roll_deg: f64,
    /// J (W²/m⁴).
    pub cost: f64,
    /// Descents that ended here.
    pub hits: usize,
    /// Rotation angle from the best solution (deg).
    pub from_best_deg: f64,
}

/// The solve report (also the JSON schema).
#[derive(Debug, Clone, Serialize)]
pub struct SolveReport {
    /// Pitch ϑ (deg).
    pub pitch_deg: f64,
    /// Yaw ψ (deg); 0 and not determined when `yaw_observable` is false.
    pub yaw_deg: f64,
    /// Roll γ (deg).
    pub roll_deg: f64,
    /// J at the solution (W²/m⁴).
    pub cost: f64,
    /// RMS residual √(J/M) (W/m²).
    pub rms_residual_w_m2: f64,
    /// Hamilton quaternion [w, x, y, z], body → orbital (see README).
    pub quaternion: [f64; 4],
    /// Total descent iterations over all starts.
    pub iterations: usize,
    /// The start policy used: `faithful` or `smart`.
    pub policy: String,
    /// `smart`: the initializer was unavailable or its residual poor, so `--restarts` random restarts ran.
    pub fell_back: bool,
    /// Descents run.
    pub restarts: usize,
    /// Model evaluations (fluxes + Jacobian) over all descents.
    pub evaluations: usize,
    /// Why the best descent stopped.
    pub stop_reason: String,
    /// A distinct minimum fits nearly as well as the best.
    pub ambiguous: bool,
    /// `false` in shadow: yaw was held at 0.
    pub yaw_observable: bool,
    /// Far from the planet: rotation about the Sun line is unobservable.
    pub planet_negligible: bool,
    /// Residual q_model − q_measured per sensor (W/m²).
    pub residuals_w_m2: Vec<f64>,
    /// The measured fluxes used (W/m²).
    pub measured_w_m2: Vec<f64>,
    /// The distinct minima found, best first.
    pub candidates: Vec<CandidateReport>,
    /// Rotation error from `[attitude]` (deg), when the truth is known; pitch/roll error when yaw is held.
    pub error_deg: Option<f64>,
    /// The precision used.
    pub precision: String,
}

fn f<T: RealField + Copy>(x: T) -> f64 {
    x.to_subset().unwrap_or(f64::NAN)
}

fn gaussian(rng: &mut Xoshiro256PlusPlus) -> f64 {
    // Box–Muller from two uniforms in (0, 1].
    let u = |r: &mut Xoshiro256PlusPlus| ((r.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
    let (u1, u2) = (u(rng), u(rng));
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

fn solve_in<T: RealField + Copy>(scenario: &Scenario, args: &SolveArgs) -> Result<SolveReport, CommandError> {
    let epoch = scenario.resolve_epoch()?;
    let ctx = epoch.flux_context::<T>(args.albedo)?;
    let plates: Vec<_> = scenario.plates::<T>()?.into_iter().map(|p| p.plate).collect();
    let truth = scenario.attitude::<T>()?;
    let measured: Vec<T> = match (&scenario.measurement, truth) {
        (Some(m), _) => m.absorbed_flux_w_m2.iter().map(|&q| convert(q)).collect(),
        (None, Some(att)) => {
            let mut samples = vec![FluxSample::default(); plates.len()];
            flux::absorbed(&ctx, &plates, &att, &mut samples).map_err(|e| CommandError(e.to_string()))?;
            let mut noise = Xoshiro256PlusPlus::seed_from_u64(args.seed ^ 0x006e_6f69_7365);
            samples
                .iter()
                .map(|s| {
                    let q = f(s.absorbed_w_m2) * (1.0 + args.noise_rel * gaussian(&mut noise));
                    convert(q.max(0.0))
                })
                .collect()
        }
        (None, None) => return Err(CommandError("the scenario needs [measurement] or [attitude]".into())),
    };
    if !(args.noise_rel.is_finite() && args.noise_rel >= 0.0) {
        return Err(CommandError(format!(
            "--noise-rel {} must be finite and ≥ 0",
            args.noise_rel
        )));
    }
    let model = PlateModel::new(&ctx, &plates);
    let problem = Problem::new(&model, &measured).map_err(|e| CommandError(e.to_string()))?;
    let cfg = RestartConfig {
        restarts: args.restarts,
        descent: DescentConfig {
            faithful_steps: args.faithful_steps,
            ..DescentConfig::default()
        },
        policy: if args.policy == "smart" {
            Policy::Smart {
                restarts: args.smart_restarts,
            }
        } else {
            Policy::Faithful
        },
        ..RestartConfig::default()
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(args.seed);
    let sol = solve(&problem, &cfg, &[], &mut rng).map_err(|e| CommandError(e.to_string()))?;
    let ev = problem
        .evaluate(&sol.attitude)
        .map_err(|e| CommandError(e.to_string()))?;
    let [p, y, r] = sol.attitude.to_degrees().map(f);
    let q = sol.quaternion;
    let error_deg = truth.map(|t: Attitude<T>| {
        if sol.determined[1] {
            f(sol.attitude.rotation_angle_to(&t)).to_degrees()
        } else {
            let dp = f(sol.attitude.pitch - t.pitch).abs();
            let dr = f(thermatt::frames::wrap_pi(sol.attitude.roll - t.roll)).abs();
            dp.max(dr).to_degrees()
        }
    });
    let stop = sol.best_descent.stop.name();
    Ok(SolveReport {
        pitch_deg: p,
        yaw_deg: y,
        roll_deg: r,
        cost: f(sol.cost),
        rms_residual_w_m2: (f(sol.cost) / measured.len() as f64).sqrt(),
        quaternion: [f(q.w), f(q.i), f(q.j), f(q.k)],
        iterations: sol.iterations,
        policy: args.policy.clone(),
        fell_back: sol.fell_back,
        restarts: sol.restarts,
        evaluations: sol.evaluations,
        stop_reason: stop.to_string(),
        ambiguous: sol.ambiguous,
        yaw_observable: sol.determined[1],
        planet_negligible: sol.observability.planet_negligible,
        residuals_w_m2: ev.residual.iter().take(ev.count).map(|&x| f(x)).collect(),
        measured_w_m2: measured.iter().map(|&x| f(x)).collect(),
        candidates: sol
            .candidates()
            .map(|c| {
                let [cp, cy, cr] = c.attitude.to_degrees().map(f);
                CandidateReport {
                    pitch_deg: cp,
                    yaw_deg: cy,
                    roll_deg: cr,
                    cost: f(c.cost),
                    hits: c.hits,
                    from_best_deg: f(c.attitude.rotation_angle_to(&sol.attitude)).to_degrees(),
                }
            })
            .collect(),
        error_deg,
        precision: args.precision.clone(),
    })
}

/// Solves a scenario.
pub fn report(scenario: &Scenario, args: &SolveArgs) -> Result<SolveReport, CommandError> {
    if args.precision == "f32" {
        solve_in::<f32>(scenario, args)
    } else {
        solve_in::<f64>(scenario, args)
    }
}

/// Runs the command.
pub fn run(args: &SolveArgs) -> Result<(), CommandError> {
    let scenario = Scenario::load(&args.file)?;
    let r = report(&scenario, args)?;
    if args.json {
        return print_json(&r);
    }
    println!(
        "attitude   pitch {:+9.4}°  yaw {:+9.4}°{}  roll {:+9.4}°",
        r.pitch_deg,
        r.yaw_deg,
        if r.yaw_observable {
            ""
        } else {
            " (held: unobservable in shadow)"
        },
        r.roll_deg
    );
    println!(
        "quaternion [{:+.6}, {:+.6}, {:+.6}, {:+.6}] (w, x, y, z; body → orbital)",
        r.quaternion[0], r.quaternion[1], r.quaternion[2], r.quaternion[3]
    );
    println!(
        "J          {:.6e} W²/m⁴ (RMS residual {:.4} W/m²), stop: {}",
        r.cost, r.rms_residual_w_m2, r.stop_reason
    );
    println!(
        "restarts   {} descents, {} iterations, {} evaluations, policy {}{}, precision {}",
        r.restarts,
        r.iterations,
        r.evaluations,
        r.policy,
        if r.fell_back {
            " (fell back to random restarts)"
        } else {
            ""
        },
        r.precision
    );
    if let Some(e) = r.error_deg {
        println!("error      {e:.6}° from [attitude]");
    }
    if r.ambiguous {
        println!("AMBIGUOUS: another distinct minimum fits nearly as well; see the candidates");
    }
    if r.planet_negligible {
        println!("WARNING: planet terms negligible; rotation about the Sun line is unobservable");
    }
    println!("candidates (distinct minima, best first):");
    for c in &r.candidates {
        println!(
            "  ({:+9.4}, {:+9.4}, {:+9.4})°  J {:.4e}  {} hits  {:.2}° from best",
            c.pitch_deg, c.yaw_deg, c.roll_deg, c.cost, c.hits, c.from_best_deg
        );
    }
    Ok(())
}
