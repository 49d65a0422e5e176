//! `thermatt plot-cost FILE`: sections of the functional J (3.5) through the true attitude, as in Figs 2.2–2.7 and
//! A.1–A.12.
//!
//! * Three heat maps of log₁₀(J + 1 W²/m⁴) over (ϑ, ψ) at the true γ, (ϑ, γ) at the true ψ and (ψ, γ) at the true
//!   ϑ, on the full definition ranges. Grid points lower than all eight neighbours (ψ and γ wrap around) are
//!   marked as local minima *of the section*; the truth is a red cross.
//! * Three 1-D cuts: J against each angle with the other two at the truth.
//! * The distinct minima of J in three dimensions found by the restart solver, as a Markdown table.
//!
//! The fluxes are the noise-free ones of the scenario's `[attitude]`, or `[measurement]` if given.
//! Output: `OUT/<case>-cost-sections.{svg,png}`, `OUT/<case>-cost-cuts.{svg,png,csv}`,
//! `OUT/<case>-cost-minima.md`.

use super::CommandError;
use crate::accuracy::{cmd, stream, write_text, Case};
use crate::plot::{write_figure, write_heatmaps, Figure, Heatmap, Panel, Series};
use std::fmt::Write as _;
use std::path::PathBuf;
use thermatt::attitude::{solve, PlateModel, Problem, RestartConfig};
use thermatt::frames::Attitude;

/// Arguments of `thermatt plot-cost`.
#[derive(Debug, Clone, clap::Args)]
pub struct PlotCostArgs {
    /// Scenario TOML with `[attitude]`, e.g. fixtures/dissertation/case-1-1.toml.
    pub file: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "docs/figures/accuracy")]
    pub out: PathBuf,
    /// Grid points per axis of the heat maps (and 4× that along the cuts).
    #[arg(long, default_value_t = 121)]
    pub grid: usize,
    /// Random restarts for the table of distinct minima.
    #[arg(long, default_value_t = 1000)]
    pub restarts: usize,
    /// Seed of the restarts.
    #[arg(long, default_value_t = 2026)]
    pub seed: u64,
    /// A reduced configuration for smoke tests: grid 21, 10 restarts.
    #[arg(long)]
    pub small: bool,
}

/// The range of an angle (deg): pitch [−90, 90], yaw and roll [−180, 180].
fn range(axis: usize) -> (f64, f64) {
    if axis == 0 {
        (-90.0, 90.0)
    } else {
        (-180.0, 180.0)
    }
}

const NAMES: [&str; 3] = ["pitch ϑ (deg)", "yaw ψ (deg)", "roll γ (deg)"];

/// J at angles in degrees; NaN if the model fails there.
fn cost_at<M: thermatt::attitude::FluxModel<f64>>(problem: &Problem<'_, f64, M>, deg: [f64; 3]) -> f64 {
    Attitude::from_degrees(deg[0], deg[1], deg[2])
        .ok()
        .and_then(|a| problem.evaluate(&a).ok())
        .map_or(f64::NAN, |e| e.cost)
}

/// One section: J over axes (a, b) with the third angle at the truth; returns log₁₀(J + 1) and the section's
/// grid-local minima (deg).
pub fn section<M: thermatt::attitude::FluxModel<f64>>(
    problem: &Problem<'_, f64, M>,
    truth_deg: [f64; 3],
    a: usize,
    b: usize,
    n: usize,
) -> (Vec<f64>, Vec<(f64, f64)>) {
    let n = n.max(3);
    let (ra, rb) = (range(a), range(b));
    let at = |i: usize, r: (f64, f64)| r.0 + (r.1 - r.0) * i as f64 / (n - 1) as f64;
    let mut j = vec![f64::NAN; n * n];
    for iy in 0..n {
        for ix in 0..n {
            let mut deg = truth_deg;
            deg[a] = at(ix, ra);
            deg[b] = at(iy, rb);
            j[iy * n + ix] = cost_at(problem, deg);
        }
    }
    // Grid-local minima: strictly below every neighbour. Yaw and roll wrap (the end points coincide, so the
    // neighbour across the seam skips the duplicate); pitch does not.
    let wraps = |axis: usize| axis != 0;
    let neighbour = |i: usize, d: isize, axis: usize| -> Option<usize> {
        let k = i as isize + d;
        if (0..n as isize).contains(&k) {
            Some(k as usize)
        } else if wraps(axis) {
            Some(if k < 0 { n - 2 } else { 1 })
        } else {
            None
        }
    };
    let mut minima = Vec::new();
    for iy in 0..n {
        for ix in 0..n {
            if (wraps(a) && ix == n - 1) || (wraps(b) && iy == n - 1) {
                continue; // duplicate of the first column/row
            }
            let v = j[iy * n + ix];
            if !v.is_finite() {
                continue;
            }
            let mut lowest = true;
            'n: for dy in -1..=1isize {
                for dx in -1..=1isize {
                    if dx == 0 && dy == 0 {
                        continue;
                    }
                    if let (Some(x), Some(y)) = (neighbour(ix, dx, a), neighbour(iy, dy, b)) {
                        if j.get(y * n + x)
                            .is_some_and(|&w| v.partial_cmp(&w) != Some(std::cmp::Ordering::Less))
                        {
                            lowest = false;
                            break 'n;
                        }
                    }
                }
            }
            if lowest {
                minima.push((at(ix, ra), at(iy, rb)));
            }
        }
    }
    (j.iter().map(|&c| (c + 1.0).log10()).collect(), minima)
}

/// Runs the command; returns the paths written.
pub fn plot_cost(args: &PlotCostArgs) -> Result<Vec<PathBuf>, CommandError> {
    let case = Case::load(&args.file)?;
    let (n, restarts) = if args.small {
        (21, 10)
    } else {
        (args.grid.max(3), args.restarts.max(1))
    };
    let measured = match &case.scenario.measurement {
        Some(m) => m.absorbed_flux_w_m2.clone(),
        None => case.fluxes(),
    };
    let model = PlateModel::new(&case.ctx, &case.plates);
    let problem = Problem::new(&model, &measured).map_err(cmd)?;
    let truth_deg = case.truth.to_degrees();
    let stem = args.out.join(case.stem());
    let mut written = Vec::new();

    let mut maps = Vec::new();
    for (a, b) in [(0usize, 1usize), (0, 2), (1, 2)] {
        let (values, minima) = section(&problem, truth_deg, a, b, n);
        let mut markers: Vec<(f64, f64, bool)> = minima.into_iter().map(|(x, y)| (x, y, false)).collect();
        markers.push((truth_deg[a], truth_deg[b], true));
        let third = 3 - a - b;
        maps.push(Heatmap {
            title: format!("{} at {:.1}°", ["ϑ", "ψ", "γ"][third], truth_deg[third]),
            x_label: NAMES[a].into(),
            y_label: NAMES[b].into(),
            x_range: range(a),
            y_range: range(b),
            nx: n,
            ny: n,
            values,
            value_label: "log₁₀(J + 1 W²/m⁴)".into(),
            markers,
        });
    }
    let sections = PathBuf::from(format!("{}-cost-sections", stem.display()));
    written.extend(
        write_heatmaps(
            &sections,
            &format!(
                "Case {}: sections of J through the truth ({:.1}°, {:.1}°, {:.1}°)",
                case.name, truth_deg[0], truth_deg[1], truth_deg[2]
            ),
            &maps,
            (1500, 520),
        )
        .map_err(CommandError)?,
    );

    // 1-D cuts.
    let m = 4 * n;
    let mut csv =
        String::from("# J (W²/m⁴) along each angle with the other two at the truth\naxis,angle_deg,cost_w2_m4\n");
    let mut panels = Vec::new();
    for axis in 0..3 {
        let r = range(axis);
        // The grid plus the truth itself, so that the cut reaches the minimum.
        let mut xs: Vec<f64> = (0..m).map(|i| r.0 + (r.1 - r.0) * i as f64 / (m - 1) as f64).collect();
        xs.push(truth_deg[axis]);
        xs.sort_by(f64::total_cmp);
        let pts: Vec<(f64, f64)> = xs
            .into_iter()
            .map(|x| {
                let mut deg = truth_deg;
                deg[axis] = x;
                (x, cost_at(&problem, deg))
            })
            .collect();
        for &(x, c) in &pts {
            let _ = writeln!(csv, "{},{x},{c}", ["pitch", "yaw", "roll"][axis]);
        }
        let shifted: Vec<(f64, f64)> = pts.iter().map(|&(x, c)| (x, c + 1.0)).collect();
        panels.push(Panel {
            title: format!("cut along {}", ["ϑ", "ψ", "γ"][axis]),
            x_label: NAMES[axis].into(),
            y_label: "J + 1 (W²/m⁴)".into(),
            series: vec![
                Series::line("J + 1", shifted, axis),
                Series {
                    markers: true,
                    line: false,
                    ..Series::new("truth", vec![(truth_deg[axis], 1.0)], 7)
                },
            ],
            log_y: true,
            log_x: false,
        });
    }
    let cuts = PathBuf::from(format!("{}-cost-cuts", stem.display()));
    write_text(&cuts.with_extension("csv"), &csv)?;
    written.push(cuts.with_extension("csv"));
    written.extend(
        write_figure(
            &cuts,
            &Figure {
                title: format!("Case {}: J along each angle through the truth", case.name),
                panels,
                columns: 3,
                size: (1500, 460),
            },
        )
        .map_err(CommandError)?,
    );

    // Distinct minima in 3-D.
    let cfg = RestartConfig {
        restarts,
        prune_ratio: None,
        ..RestartConfig::default()
    };
    let sol = solve(&problem, &cfg, &[], &mut stream(args.seed, &[0])).map_err(cmd)?;
    let mut md = format!(
        "Case {}: distinct local minima of J found by {restarts} random descents (seed {}, no pruning), best first.\n\n| ϑ ° | ψ ° | γ ° | J W²/m⁴ | descents | from truth ° |\n|---:|---:|---:|---:|---:|---:|\n",
        case.name, args.seed
    );
    for c in sol.candidates() {
        let [p, y, r] = c.attitude.to_degrees();
        let e = crate::accuracy::errors(&c.attitude, &case.truth, sol.determined[1]).rotation_deg;
        let _ = writeln!(
            md,
            "| {p:.2} | {y:.2} | {r:.2} | {:.3e} | {} | {e:.2} |",
            c.cost, c.hits
        );
    }
    let md_path = PathBuf::from(format!("{}-cost-minima.md", stem.display()));
    write_text(&md_path, &md)?;
    written.push(md_path);
    print!("{md}");
    Ok(written)
}

/// Runs the command.
pub fn run(args: &PlotCostArgs) -> Result<(), CommandError> {
    for p in plot_cost(args)? {
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}
