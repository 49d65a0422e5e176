//! `thermatt plot-convergence FILE`: the angles and J against the iteration number of single descents, as in
//! Figs 3.1–3.18.
//!
//! The starts are the case's published ones (`[expected] starts_deg`) by default, or `--random N` uniform random
//! starts. The iterate history is recorded on the CLI side without touching the core: the descent is
//! deterministic, so iterate k is the end point of the same descent run with `max_iterations = k`; the command
//! re-runs it for k = 0, 1, … until the descent stops on its own. In shadow yaw is held at 0, as the solver does.
//!
//! Output: `OUT/<case>-convergence.{svg,png,csv}`.

use super::CommandError;
use crate::accuracy::{cmd, errors, noisy, stream, write_text, Case};
use crate::plot::{write_figure, Figure, Panel, Series};
use std::fmt::Write as _;
use std::path::PathBuf;
use thermatt::attitude::restarts::random_start;
use thermatt::attitude::{descend, DescentConfig, FluxModel, PlateModel, Problem};
use thermatt::frames::Attitude;

/// Arguments of `thermatt plot-convergence`.
#[derive(Debug, Clone, clap::Args)]
pub struct PlotConvergenceArgs {
    /// Scenario TOML with `[attitude]`, e.g. fixtures/dissertation/case-1-1.toml.
    pub file: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "docs/figures/accuracy")]
    pub out: PathBuf,
    /// Use this many uniform random starts instead of the published ones.
    #[arg(long)]
    pub random: Option<usize>,
    /// Seed of the random starts and of the noise.
    #[arg(long, default_value_t = 2026)]
    pub seed: u64,
    /// Iteration bound of each descent.
    #[arg(long, default_value_t = 100)]
    pub max_iterations: usize,
    /// Relative 1σ flux noise on the simulated measurement (0 = noise-free).
    #[arg(long, default_value_t = 0.0)]
    pub noise_rel: f64,
    /// A reduced configuration for smoke tests: at most 15 iterations.
    #[arg(long)]
    pub small: bool,
}

/// The iterates of one descent.
#[derive(Debug, Clone)]
pub struct History {
    /// The start (deg).
    pub start_deg: [f64; 3],
    /// (iteration, attitude, J) for k = 0 … the last iteration.
    pub iterates: Vec<(usize, Attitude<f64>, f64)>,
    /// Rotation error of the end point from the truth (deg; body-nadir angle in shadow).
    pub final_error_deg: f64,
}

/// Records the iterate history of a descent from `start` (see the module docs).
pub fn history<M: FluxModel<f64>>(
    problem: &Problem<'_, f64, M>,
    start: &Attitude<f64>,
    config: &DescentConfig<f64>,
    truth: &Attitude<f64>,
) -> Result<History, CommandError> {
    let mut iterates = Vec::new();
    let yaw = config.free[1];
    for k in 0..=config.max_iterations {
        let cfg = DescentConfig {
            max_iterations: k,
            ..*config
        };
        let d = descend(problem, start, &cfg).map_err(cmd)?;
        if d.iterations < k {
            break; // stopped on its own before iteration k: the previous entry was the end point
        }
        iterates.push((k, d.attitude, d.cost));
    }
    let last = iterates.last().map_or(start.reduced(), |x| x.1);
    Ok(History {
        start_deg: start.to_degrees(),
        iterates,
        final_error_deg: errors(&last, truth, yaw).rotation_deg,
    })
}

/// Runs the command; returns the paths written and the histories.
pub fn plot_convergence(args: &PlotConvergenceArgs) -> Result<(Vec<PathBuf>, Vec<History>), CommandError> {
    let case = Case::load(&args.file)?;
    if !(args.noise_rel.is_finite() && args.noise_rel >= 0.0) {
        return Err(CommandError(format!(
            "--noise-rel {} must be finite and ≥ 0",
            args.noise_rel
        )));
    }
    let measured = noisy(&case.fluxes(), args.noise_rel, &mut stream(args.seed, &[1]));
    let model = PlateModel::new(&case.ctx, &case.plates);
    let problem = Problem::new(&model, &measured).map_err(cmd)?;
    let yaw_free = !case.in_shadow();
    let mut cfg = DescentConfig {
        max_iterations: if args.small {
            args.max_iterations.min(15)
        } else {
            args.max_iterations
        },
        ..DescentConfig::default()
    };
    cfg.free[1] = yaw_free;
    let mut starts: Vec<Attitude<f64>> = Vec::new();
    match args.random {
        Some(k) => {
            let mut rng = stream(args.seed, &[2]);
            starts.extend((0..k).map(|_| random_start::<f64, _>(&mut rng, yaw_free)));
        }
        None => {
            let list = case
                .scenario
                .expected
                .as_ref()
                .and_then(|t| t.get("starts_deg"))
                .and_then(|v| v.as_array())
                .ok_or_else(|| CommandError("no [expected] starts_deg in the scenario; use --random N".into()))?;
            for st in list {
                let v: Vec<f64> = st
                    .as_array()
                    .map(|a| {
                        a.iter()
                            .filter_map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64)))
                            .collect()
                    })
                    .unwrap_or_default();
                let [p, y, r] = v[..] else {
                    return Err(CommandError("a start in starts_deg is not three numbers".into()));
                };
                let mut a = Attitude::from_degrees(p, y, r).map_err(cmd)?;
                if !yaw_free {
                    a.yaw = 0.0;
                }
                starts.push(a);
            }
        }
    }
    if starts.is_empty() {
        return Err(CommandError("no starting points".into()));
    }
    let histories: Vec<History> = starts
        .iter()
        .map(|s| history(&problem, s, &cfg, &case.truth))
        .collect::<Result<_, _>>()?;

    let truth_deg = case.truth.to_degrees();
    let label = |h: &History| {
        format!(
            "({:.0}, {:.0}, {:.0})° → {:.1}°",
            h.start_deg[0], h.start_deg[1], h.start_deg[2], h.final_error_deg
        )
    };
    let mut panels = Vec::new();
    let axes = [("pitch ϑ", 0usize), ("yaw ψ", 1), ("roll γ", 2)];
    for &(name, axis) in axes.iter().filter(|(_, a)| *a != 1 || yaw_free) {
        let mut series: Vec<Series> = histories
            .iter()
            .enumerate()
            .map(|(i, h)| {
                let pts = h
                    .iterates
                    .iter()
                    .map(|(k, a, _)| (*k as f64, a.to_degrees()[axis]))
                    .collect();
                Series::new(label(h), pts, i)
            })
            .collect();
        let kmax = histories.iter().map(|h| h.iterates.len()).max().unwrap_or(1).max(1) as f64;
        series.push(Series::line(
            "truth",
            vec![(0.0, truth_deg[axis]), (kmax - 1.0, truth_deg[axis])],
            7,
        ));
        panels.push(Panel {
            title: name.to_string(),
            x_label: "iteration".into(),
            y_label: format!("{name} (deg)"),
            series,
            log_y: false,
            log_x: false,
        });
    }
    let floor = 1e-30;
    panels.push(Panel {
        title: "functional J".into(),
        x_label: "iteration".into(),
        y_label: "J (W²/m⁴)".into(),
        series: histories
            .iter()
            .enumerate()
            .map(|(i, h)| {
                let pts = h.iterates.iter().map(|(k, _, c)| (*k as f64, c.max(floor))).collect();
                Series::new(label(h), pts, i)
            })
            .collect(),
        log_y: true,
        log_x: false,
    });
    let stem = args.out.join(format!("{}-convergence", case.stem()));
    let mut csv = String::from("# iterate history of single descents; angles in deg, J in W²/m⁴\nstart,iteration,pitch_deg,yaw_deg,roll_deg,cost_w2_m4\n");
    for (i, h) in histories.iter().enumerate() {
        for (k, a, c) in &h.iterates {
            let [p, y, r] = a.to_degrees();
            let _ = writeln!(csv, "{i},{k},{p},{y},{r},{c}");
        }
    }
    let mut written = vec![stem.with_extension("csv")];
    write_text(&stem.with_extension("csv"), &csv)?;
    let columns = 2;
    written.extend(
        write_figure(
            &stem,
            &Figure {
                title: format!(
                    "Case {}: convergence from {} start(s){}",
                    case.name,
                    histories.len(),
                    if args.noise_rel > 0.0 {
                        format!(", {} % flux noise", 100.0 * args.noise_rel)
                    } else {
                        String::new()
                    }
                ),
                size: (1200, 60 + 400 * panels.len().div_ceil(columns) as u32),
                panels,
                columns,
            },
        )
        .map_err(CommandError)?,
    );
    Ok((written, histories))
}

/// Runs the command.
pub fn run(args: &PlotConvergenceArgs) -> Result<(), CommandError> {
    let (written, histories) = plot_convergence(args)?;
    println!("| start (ϑ, ψ, γ)° | iterations | J end W²/m⁴ | error from truth ° |");
    println!("|---|---:|---:|---:|");
    for h in &histories {
        let (k, c) = h.iterates.last().map_or((0, f64::NAN), |x| (x.0, x.2));
        println!(
            "| ({}, {}, {}) | {k} | {c:.3e} | {:.3} |",
            h.start_deg[0].round(),
            h.start_deg[1].round(),
            h.start_deg[2].round(),
            h.final_error_deg
        );
    }
    for p in written {
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}
