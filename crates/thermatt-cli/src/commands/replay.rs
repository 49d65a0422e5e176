//! `thermatt replay [DIR] [--faithful-steps] [--json]`: where each published starting point of the dissertation's
//! reference cases (SPEC §7) converges with one descent, on fluxes simulated at the true attitude.

use super::{print_json, CommandError};
use crate::scenario::Scenario;
use serde::Serialize;
use std::path::PathBuf;
use thermatt::attitude::{descend, DescentConfig, PlateModel, Problem};
use thermatt::flux::{absorbed, AlbedoModel, FluxSample};
use thermatt::frames::{wrap_pi, Attitude};

/// Arguments of `thermatt replay`.
#[derive(Debug, Clone, clap::Args)]
pub struct ReplayArgs {
    /// Folder of case scenarios (`case-*.toml` with `[attitude]` and `[expected] starts_deg`).
    #[arg(default_value = "fixtures/dissertation")]
    pub dir: PathBuf,
    /// Take every vector step, as the dissertation does, instead of only steps that lower J.
    #[arg(long)]
    pub faithful_steps: bool,
    /// Print one JSON array instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// One descent from one published start.
#[derive(Debug, Clone, Serialize)]
pub struct ReplayRow {
    /// The case, e.g. "2.1".
    pub case: String,
    /// The published start (deg).
    pub start_deg: [f64; 3],
    /// Where the descent ended (deg).
    pub end_deg: [f64; 3],
    /// Rotation error from the truth (deg); pitch/roll error when yaw is held (shadow).
    pub error_deg: f64,
    /// J at the end (W²/m⁴).
    pub cost: f64,
    /// Iterations.
    pub iterations: usize,
    /// Why it stopped.
    pub stop: String,
}

/// Runs every published start of every case.
pub fn replay(args: &ReplayArgs) -> Result<Vec<ReplayRow>, CommandError> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&args.dir)
        .map_err(|e| CommandError(format!("{}: {e}", args.dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("case-") && n.ends_with(".toml"))
        })
        .collect();
    paths.sort();
    let mut rows = Vec::new();
    for path in paths {
        let s = Scenario::load(&path)?;
        let epoch = s.resolve_epoch()?;
        let ctx = epoch.flux_context::<f64>(AlbedoModel::Dissertation)?;
        let plates: Vec<_> = s.plates::<f64>()?.into_iter().map(|p| p.plate).collect();
        let truth = s
            .attitude::<f64>()?
            .ok_or_else(|| CommandError(format!("{}: no [attitude]", path.display())))?;
        let mut samples = vec![FluxSample::default(); plates.len()];
        absorbed(&ctx, &plates, &truth, &mut samples).map_err(|e| CommandError(e.to_string()))?;
        let measured: Vec<f64> = samples.iter().map(|x| x.absorbed_w_m2).collect();
        let model = PlateModel::new(&ctx, &plates);
        let problem = Problem::new(&model, &measured).map_err(|e| CommandError(e.to_string()))?;
        let shadow = epoch.geometry.in_shadow;
        let mut cfg = DescentConfig {
            faithful_steps: args.faithful_steps,
            max_iterations: 400,
            ..DescentConfig::default()
        };
        if shadow {
            cfg.free[1] = false;
        }
        let expected = s.expected.as_ref();
        let case = expected
            .and_then(|t| t.get("case"))
            .and_then(|v| v.as_str())
            .unwrap_or("?")
            .to_string();
        let starts = expected
            .and_then(|t| t.get("starts_deg"))
            .and_then(|v| v.as_array())
            .ok_or_else(|| CommandError(format!("{}: no [expected] starts_deg", path.display())))?;
        for st in starts {
            let v: Vec<f64> = st
                .as_array()
                .map(|a| {
                    a.iter()
                        .filter_map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
                        .collect()
                })
                .unwrap_or_default();
            let [p, y, r] = v[..] else {
                return Err(CommandError(format!(
                    "{}: a start is not three numbers",
                    path.display()
                )));
            };
            let mut start = Attitude::from_degrees(p, y, r).map_err(|e| CommandError(e.to_string()))?;
            if shadow {
                start.yaw = 0.0;
            }
            let d = descend(&problem, &start, &cfg).map_err(|e| CommandError(e.to_string()))?;
            let error_deg = if shadow {
                (d.attitude.pitch - truth.pitch)
                    .abs()
                    .max(wrap_pi(d.attitude.roll - truth.roll).abs())
                    .to_degrees()
            } else {
                d.attitude.rotation_angle_to(&truth).to_degrees()
            };
            let stop = d.stop.name();
            rows.push(ReplayRow {
                case: case.clone(),
                start_deg: [p, y, r],
                end_deg: d.attitude.to_degrees(),
                error_deg,
                cost: d.cost,
                iterations: d.iterations,
                stop: stop.to_string(),
            });
        }
    }
    Ok(rows)
}

/// Runs the command.
pub fn run(args: &ReplayArgs) -> Result<(), CommandError> {
    let rows = replay(args)?;
    if args.json {
        return print_json(&rows);
    }
    println!("| case | start (ϑ, ψ, γ)° | end (ϑ, ψ, γ)° | error ° | J W²/m⁴ | iterations | stop |");
    println!("|---|---|---|---:|---:|---:|---|");
    for r in &rows {
        let [a, b, c] = r.start_deg;
        let [x, y, z] = r.end_deg;
        println!(
            "| {} | ({a}, {b}, {c}) | ({x:.2}, {y:.2}, {z:.2}) | {:.4} | {:.3e} | {} | {} |",
            r.case, r.error_deg, r.cost, r.iterations, r.stop
        );
    }
    let reached = rows.iter().filter(|r| r.error_deg <= 0.01).count();
    println!(
        "\n{reached} of {} published starts reach the truth within 0.01°",
        rows.len()
    );
    Ok(())
}
