//! `thermatt solve FILE [--json] [--restarts N] [--seed S] [--noise-rel X] [--policy faithful|smart]
//! [--smart-restarts K] [--sigma-rel D --sigma-floor S0] [--loss ls|huber|cauchy]`: attitude from measured fluxes.
//!
//! `--sigma-rel`/`--sigma-floor` give the estimator's noise model σ_m = D·q_m + S0 (W/m²) for the weighted fit
//! (issue 12); `--noise-rel` stays the simulated measurement noise. Without them the fit is unweighted and the
//! bound and verdict use σ̂ from the residual. The report adds the per-angle 1σ, the condition number, the weakly
//! observed body axis, the verdict and each candidate's J_w and likelihood ratio Λ.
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
use thermatt::attitude::{solve, DescentConfig, Loss, NoiseModel, PlateModel, Policy, Problem, RestartConfig};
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
    /// The estimator's relative flux noise δ for the weighted fit (0.03 = 3 %); needs `--sigma-floor` > 0 when 0.
    #[arg(long)]
    pub sigma_rel: Option<f64>,
    /// The estimator's flux-noise floor σ₀ (W/m²) for the weighted fit (default 0.5 when only `--sigma-rel` is
    /// given).
    #[arg(long)]
    pub sigma_floor: Option<f64>,
    /// The loss of the weighted fit: `ls`, `huber` (k = 1.345) or `cauchy` (c = 2.385); robust ones need
    /// `--sigma-rel`/`--sigma-floor`.
    #[arg(long, default_value = "ls", value_parser = ["ls", "huber", "cauchy"])]
    pub loss: String,
}

/// The information bound at the solution.
#[derive(Debug, Clone, Serialize)]
pub struct BoundReport {
    /// Predicted 1σ of pitch, yaw, roll (deg); `None` for yaw held in shadow.
    pub sigma_deg: [Option<f64>; 3],
    /// Predicted RMS total rotation error (deg).
    pub total_sigma_deg: f64,
    /// Condition number of the Fisher information.
    pub condition: f64,
    /// The weakly observed body axis (unit, sign arbitrary).
    pub weak_axis_body: [f64; 3],
    /// 1σ about the weak axis (deg).
    pub weak_sigma_deg: f64,
}

/// The verdict.
#[derive(Debug, Clone, Serialize)]
pub struct VerdictReport {
    /// Confident.
    pub confident: bool,
    /// Why not: `none`, `no-bound`, `poor-fit`, `rival`, `imprecise`.
    pub doubt: String,
    /// Plausible rivals.
    pub plausible_rivals: usize,
    /// J_w per degree of freedom of the best.
    pub cost_per_dof: f64,
    /// The fit was weighted by a noise model.
    pub weighted: bool,
    /// σ̂ (W/m²) of an unweighted fit.
    pub sigma_hat_w_m2: Option<f64>,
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
    /// J_w (dimensionless).
    pub weighted_cost: f64,
    /// Likelihood ratio Λ against the best.
    pub likelihood_ratio: f64,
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
    /// The Cramér–Rao bound (`None` when the information is singular or σ is unknown).
    pub bound: Option<BoundReport>,
    /// The verdict.
    pub verdict: VerdictReport,
}

/// The noise model and loss from the flags.
fn noise_and_loss<T: RealField + Copy>(args: &SolveArgs) -> Result<(Option<NoiseModel<T>>, Loss<T>), CommandError> {
    let noise = match (args.sigma_rel, args.sigma_floor) {
        (None, None) => None,
        (rel, floor) => Some(
            NoiseModel::new(convert(rel.unwrap_or(0.0)), convert(floor.unwrap_or(0.5)))
                .map_err(|e| CommandError(format!("--sigma-rel/--sigma-floor: {e}")))?,
        ),
    };
    let loss = match args.loss.as_str() {
        "huber" => Loss::huber(),
        "cauchy" => Loss::cauchy(),
        _ => Loss::LeastSquares,
    };
    if noise.is_none() && loss != Loss::LeastSquares {
        return Err(CommandError(format!(
            "--loss {} needs a noise model (--sigma-rel and/or --sigma-floor)",
            args.loss
        )));
    }
    Ok((noise, loss))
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
    let (noise, loss) = noise_and_loss::<T>(args)?;
    let cfg = RestartConfig {
        restarts: args.restarts,
        noise,
        loss,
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
                    weighted_cost: f(c.weighted_cost),
                    likelihood_ratio: f(c.likelihood_ratio),
                }
            })
            .collect(),
        error_deg,
        precision: args.precision.clone(),
        bound: sol.bound.as_ref().map(|b| BoundReport {
            sigma_deg: b.sigma_rad.map(|s| s.map(|x| f(x).to_degrees())),
            total_sigma_deg: f(b.total_sigma_rad).to_degrees(),
            condition: f(b.condition),
            weak_axis_body: [f(b.weak_axis_body.x), f(b.weak_axis_body.y), f(b.weak_axis_body.z)],
            weak_sigma_deg: f(b.weak_sigma_rad).to_degrees(),
        }),
        verdict: VerdictReport {
            confident: sol.verdict.confident,
            doubt: sol.verdict.doubt.name().to_string(),
            plausible_rivals: sol.verdict.plausible_rivals,
            cost_per_dof: f(sol.verdict.cost_per_dof),
            weighted: sol.weighted,
            sigma_hat_w_m2: sol.sigma_hat_w_m2.map(f),
        },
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
    if let Some(b) = &r.bound {
        let s = |x: Option<f64>| x.map_or_else(|| "—".to_string(), |v| format!("{v:.4}°"));
        println!(
            "1σ (CRB)   pitch {}  yaw {}  roll {}  total {:.4}°, condition {:.1}",
            s(b.sigma_deg[0]),
            s(b.sigma_deg[1]),
            s(b.sigma_deg[2]),
            b.total_sigma_deg,
            b.condition
        );
        println!(
            "weak axis  body ({:+.3}, {:+.3}, {:+.3}), 1σ {:.4}° about it",
            b.weak_axis_body[0], b.weak_axis_body[1], b.weak_axis_body[2], b.weak_sigma_deg
        );
    } else {
        println!("1σ (CRB)   not available (singular information or unknown noise)");
    }
    let v = &r.verdict;
    println!(
        "verdict    {}{}, J_w/dof {:.3}, {} fit{}",
        if v.confident { "CONFIDENT" } else { "NOT CONFIDENT: " },
        if v.confident { "" } else { v.doubt.as_str() },
        v.cost_per_dof,
        if v.weighted { "weighted" } else { "unweighted" },
        v.sigma_hat_w_m2
            .map_or_else(String::new, |s| format!(" (σ̂ = {s:.4} W/m² from the residual)"))
    );
    if r.ambiguous {
        println!("AMBIGUOUS: another distinct minimum fits nearly as well; see the candidates");
    }
    if r.planet_negligible {
        println!("WARNING: planet terms negligible; rotation about the Sun line is unobservable");
    }
    println!("candidates (distinct minima, best first):");
    for c in &r.candidates {
        println!(
            "  ({:+9.4}, {:+9.4}, {:+9.4})°  J {:.4e}  J_w {:.4e}  Λ {:.3e}  {} hits  {:.2}° from best",
            c.pitch_deg, c.yaw_deg, c.roll_deg, c.cost, c.weighted_cost, c.likelihood_ratio, c.hits, c.from_best_deg
        );
    }
    Ok(())
}
