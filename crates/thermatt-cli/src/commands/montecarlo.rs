//! `thermatt montecarlo`: the accuracy of one snapshot over random LEO geometries at several flux-noise levels.
//!
//! Geometries come from [`crate::random_geometry::draw`] (perigee 300–1500 km, apogee up to 300 km higher and at
//! most 1500 km, every RAAN, inclination, argument of perigee and of latitude, any day, a uniformly random
//! attitude), sunlit and shadow alike; the six-face CubeSat with ЭКОМ-2. Each geometry is solved at every noise
//! level, q (1 + δ N(0, 1)), with the restart solver. Runs are independent and seeded by (seed, geometry, level),
//! so the result is the same for any thread count; they run in parallel (rayon) with a progress bar on stderr.
//!
//! Reported per noise level, sunlit and shadow separately: the rotation error p50, p90, p95 and max (in shadow the
//! body-nadir angle, since yaw is held), the ambiguous rate, the wrong-basin rate (error > 20°), and the *catch
//! rate*, the fraction of wrong-basin results that the solver flagged ambiguous. The true-basin p95 (one descent
//! from the truth) shows the accuracy when the basin is right.

use super::{print_json, CommandError};
use crate::accuracy::{cell, determine, noisy, quantile, stream, true_basin, write_text};
use crate::plot::{write_figure, Figure, Panel, Series};
use crate::random_geometry::{draw, RandomGeometry};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;
use thermatt::attitude::PlateModel;
use thermatt::flux::{absorbed, cubesat6, AlbedoModel, FluxSample};

/// Arguments of `thermatt montecarlo`.
#[derive(Debug, Clone, clap::Args)]
pub struct MonteCarloArgs {
    /// Random geometries (each solved at every noise level).
    #[arg(long, default_value_t = 1000)]
    pub geometries: usize,
    /// Seed of the geometry, noise and restart streams.
    #[arg(long, default_value_t = 2026)]
    pub seed: u64,
    /// Relative 1σ flux-noise levels (0.01 = 1 %).
    #[arg(long, value_delimiter = ',', default_values_t = [0.01, 0.03, 0.05])]
    pub noise: Vec<f64>,
    /// Random restarts per determination.
    #[arg(long, default_value_t = 1000)]
    pub restarts: usize,
    /// Worker threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Output folder for `montecarlo.{csv,md,svg,png}` and `montecarlo-runs.csv`.
    #[arg(long, default_value = "docs/figures/accuracy")]
    pub out: PathBuf,
    /// A reduced configuration for smoke tests: 8 geometries, 10 restarts.
    #[arg(long)]
    pub small: bool,
    /// Hide the progress bar.
    #[arg(long)]
    pub no_progress: bool,
    /// Write the CSV and Markdown only, no figure.
    #[arg(long)]
    pub no_plot: bool,
    /// Also print the summary as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Issue 12: run the weighted fit with its bound and verdict beside the unweighted baseline, over the nine
    /// reference cases (`--draws` each) and `--geometries` random ones; writes `<stem>.md`, `<stem>-runs.csv`,
    /// `<stem>-summary.csv` (per level, with 95 % bounds) and `<stem>-wrong.csv` (every wrong result).
    #[arg(long)]
    pub confidence: bool,
    /// `--confidence`: noise draws per level for each reference case (0: random geometries only).
    #[arg(long, default_value_t = 20)]
    pub draws: usize,
    /// `--confidence`: σ₀ of the estimator's noise model (W/m²). The simulated noise is purely relative, so the
    /// matched model has a negligible floor; a larger one overstates the noise of dim faces.
    #[arg(long, default_value_t = 0.01)]
    pub sigma_floor: f64,
    /// `--confidence`: the estimator's relative noise as a multiple of the true level (1 = matched; 0.5 = the
    /// model understates the noise by half).
    #[arg(long, default_value_t = 1.0)]
    pub sigma_scale: f64,
    /// `--confidence`: disturb the most illuminated sensor by this fraction (0.3 = +30 %) and compare least
    /// squares, Huber and Cauchy.
    #[arg(long)]
    pub disturb: Option<f64>,
    /// `--confidence`: minimum likelihood ratio of a plausible rival (default: the library's).
    #[arg(long)]
    pub min_lr: Option<f64>,
    /// `--confidence`: largest J_w per degree of freedom (default: the library's).
    #[arg(long)]
    pub max_cost_per_dof: Option<f64>,
    /// `--confidence`: largest predicted total 1σ (deg) (default: the library's).
    #[arg(long)]
    pub max_sigma_deg: Option<f64>,
    /// `--confidence`: random descents a weighted fit tops up to (default: the library's, 100).
    #[arg(long)]
    pub confidence_restarts: Option<usize>,
    /// `--confidence`: file stem of the outputs.
    #[arg(long, default_value = "confidence")]
    pub stem: String,
    /// `--confidence`: folder of the reference cases.
    #[arg(long, default_value = "fixtures/dissertation")]
    pub cases: PathBuf,
}

/// One determination.
#[derive(Debug, Clone, Serialize)]
pub struct Run {
    /// Geometry index.
    pub geometry: usize,
    /// Noise level (relative 1σ).
    pub noise: f64,
    /// Sunlit (yaw determined) or shadow.
    pub sunlit: bool,
    /// Altitude at the epoch (km).
    pub altitude_km: f64,
    /// Angle between the radius vector and the Sun, γ_S (deg).
    pub gamma_s_deg: f64,
    /// Rotation error (deg); body-nadir angle error in shadow.
    pub error_deg: f64,
    /// Rotation error of the descent from the truth (deg).
    pub true_basin_deg: f64,
    /// Flagged ambiguous.
    pub ambiguous: bool,
    /// J at the solution (W²/m⁴).
    pub cost: f64,
}

/// A summary over the runs of one noise level and illumination.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Noise level (relative 1σ).
    pub noise: f64,
    /// `sunlit` or `shadow`.
    pub regime: &'static str,
    /// Determinations.
    pub runs: usize,
    /// Rotation error quantiles (deg).
    pub p50_deg: f64,
    /// 90 %.
    pub p90_deg: f64,
    /// 95 %.
    pub p95_deg: f64,
    /// Largest.
    pub max_deg: f64,
    /// Fraction flagged ambiguous.
    pub ambiguous_rate: f64,
    /// Fraction more than 20° off.
    pub wrong_basin_rate: f64,
    /// Wrong-basin results.
    pub wrong_basin: usize,
    /// Wrong-basin results flagged ambiguous.
    pub wrong_basin_flagged: usize,
    /// Fraction of wrong-basin results flagged ambiguous (`None` without any).
    pub catch_rate: Option<f64>,
    /// 95 % quantile of the true-basin error (deg).
    pub true_basin_p95_deg: f64,
}

/// The campaign's result.
#[derive(Debug, Clone, Serialize)]
pub struct MonteCarloReport {
    /// Geometries.
    pub geometries: usize,
    /// Restarts per determination.
    pub restarts: usize,
    /// Seed.
    pub seed: u64,
    /// Summaries: per noise level, sunlit then shadow.
    pub summaries: Vec<Summary>,
    /// Every determination.
    #[serde(skip)]
    pub runs: Vec<Run>,
}

/// A wrong basin: more than this error (deg).
pub const WRONG_BASIN_DEG: f64 = 20.0;

fn one(
    geo: &RandomGeometry,
    g: usize,
    level: usize,
    noise: f64,
    restarts: usize,
    seed: u64,
) -> Result<Run, CommandError> {
    let ctx = geo
        .context::<f64>(AlbedoModel::Dissertation)
        .ok_or_else(|| CommandError(format!("geometry {g}: flux context failed")))?;
    let plates = cubesat6::<f64>();
    let mut samples = [FluxSample::default(); 6];
    absorbed(&ctx, &plates, &geo.truth, &mut samples).map_err(|e| CommandError(e.to_string()))?;
    let q = samples.map(|s| s.absorbed_w_m2);
    let measured = noisy(&q, noise, &mut stream(seed, &[g as u64, level as u64, 0]));
    let model = PlateModel::new(&ctx, &plates);
    let mut rng = stream(seed, &[g as u64, level as u64, 1]);
    let (out, _) = determine(&model, &measured, &geo.truth, restarts, &mut rng)?;
    let tb = true_basin(&model, &measured, &geo.truth)?;
    Ok(Run {
        geometry: g,
        noise,
        sunlit: out.yaw_determined,
        altitude_km: geo.geometry.altitude_m / 1000.0,
        gamma_s_deg: geo.geometry.gamma_s_rad.to_degrees(),
        error_deg: out.errors.rotation_deg,
        true_basin_deg: tb.errors.rotation_deg,
        ambiguous: out.ambiguous,
        cost: out.cost,
    })
}

fn summarise(noise: f64, regime: &'static str, runs: &[&Run]) -> Summary {
    let e: Vec<f64> = runs.iter().map(|r| r.error_deg).collect();
    let tb: Vec<f64> = runs.iter().map(|r| r.true_basin_deg).collect();
    let n = runs.len();
    let wrong: Vec<&&Run> = runs.iter().filter(|r| r.error_deg > WRONG_BASIN_DEG).collect();
    let flagged = wrong.iter().filter(|r| r.ambiguous).count();
    let rate = |k: usize| if n == 0 { f64::NAN } else { k as f64 / n as f64 };
    Summary {
        noise,
        regime,
        runs: n,
        p50_deg: quantile(&e, 0.5),
        p90_deg: quantile(&e, 0.9),
        p95_deg: quantile(&e, 0.95),
        max_deg: quantile(&e, 1.0),
        ambiguous_rate: rate(runs.iter().filter(|r| r.ambiguous).count()),
        wrong_basin_rate: rate(wrong.len()),
        wrong_basin: wrong.len(),
        wrong_basin_flagged: flagged,
        catch_rate: (!wrong.is_empty()).then(|| flagged as f64 / wrong.len() as f64),
        true_basin_p95_deg: quantile(&tb, 0.95),
    }
}

/// Runs the campaign.
pub fn campaign(
    geometries: usize,
    noise: &[f64],
    restarts: usize,
    seed: u64,
    progress: bool,
) -> Result<MonteCarloReport, CommandError> {
    if let Some(bad) = noise.iter().find(|d| !(d.is_finite() && **d >= 0.0)) {
        return Err(CommandError(format!("--noise {bad} must be finite and ≥ 0")));
    }
    if restarts == 0 {
        return Err(CommandError("--restarts must be at least 1".into()));
    }
    let mut rng = stream(seed, &[u64::MAX]);
    let geos: Vec<RandomGeometry> = (0..geometries).map(|_| draw(&mut rng, false)).collect();
    let jobs: Vec<(usize, usize)> = (0..geometries)
        .flat_map(|g| (0..noise.len()).map(move |l| (g, l)))
        .collect();
    let bar = if progress {
        ProgressBar::with_draw_target(Some(jobs.len() as u64), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} determinations, {elapsed} elapsed, eta {eta}")
    {
        bar.set_style(style);
    }
    let runs: Result<Vec<Run>, CommandError> = jobs
        .par_iter()
        .map(|&(g, l)| {
            let geo = geos
                .get(g)
                .ok_or_else(|| CommandError(format!("geometry {g} missing")))?;
            let d = noise.get(l).copied().unwrap_or(0.0);
            let r = one(geo, g, l, d, restarts, seed);
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    let runs = runs?;
    let mut summaries = Vec::new();
    for &d in noise {
        for (regime, lit) in [("sunlit", true), ("shadow", false)] {
            let sel: Vec<&Run> = runs.iter().filter(|r| r.noise == d && r.sunlit == lit).collect();
            summaries.push(summarise(d, regime, &sel));
        }
    }
    Ok(MonteCarloReport {
        geometries,
        restarts,
        seed,
        summaries,
        runs,
    })
}

/// The Markdown summary table.
pub fn markdown(r: &MonteCarloReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} random LEO geometries (seed {}), {} restarts per determination; error = rotation angle from the truth (sunlit), body-nadir angle (shadow, yaw held); wrong basin = error > {WRONG_BASIN_DEG}°; catch rate = wrong-basin results flagged ambiguous.",
        r.geometries, r.seed, r.restarts
    );
    let _ = writeln!(s);
    let _ = writeln!(s, "| noise 1σ | regime | runs | p50 ° | p90 ° | p95 ° | max ° | ambiguous | wrong basin | catch rate | true-basin p95 ° |");
    let _ = writeln!(s, "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for m in &r.summaries {
        let pct = |x: f64| {
            if x.is_finite() {
                format!("{:.1} %", 100.0 * x)
            } else {
                "—".into()
            }
        };
        let _ = writeln!(
            s,
            "| {} % | {} | {} | {} | {} | {} | {} | {} | {} ({}) | {} | {} |",
            100.0 * m.noise,
            m.regime,
            m.runs,
            cell(Some(m.p50_deg), 2),
            cell(Some(m.p90_deg), 2),
            cell(Some(m.p95_deg), 2),
            cell(Some(m.max_deg), 1),
            pct(m.ambiguous_rate),
            pct(m.wrong_basin_rate),
            m.wrong_basin,
            m.catch_rate.map_or_else(
                || "—".to_string(),
                |c| format!("{:.0} % ({}/{})", 100.0 * c, m.wrong_basin_flagged, m.wrong_basin)
            ),
            cell(Some(m.true_basin_p95_deg), 2),
        );
    }
    s
}

/// The per-run CSV.
pub fn runs_csv(r: &MonteCarloReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# thermatt montecarlo: {} geometries, {} restarts, seed {}",
        r.geometries, r.restarts, r.seed
    );
    let _ = writeln!(
        s,
        "geometry,noise,sunlit,altitude_km,gamma_s_deg,error_deg,true_basin_deg,ambiguous,cost"
    );
    for x in &r.runs {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{}",
            x.geometry,
            x.noise,
            u8::from(x.sunlit),
            x.altitude_km,
            x.gamma_s_deg,
            x.error_deg,
            x.true_basin_deg,
            u8::from(x.ambiguous),
            x.cost
        );
    }
    s
}

/// The summary CSV.
pub fn summary_csv(r: &MonteCarloReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# thermatt montecarlo: {} geometries, {} restarts, seed {}",
        r.geometries, r.restarts, r.seed
    );
    let _ = writeln!(s, "noise,regime,runs,p50_deg,p90_deg,p95_deg,max_deg,ambiguous_rate,wrong_basin_rate,wrong_basin,wrong_basin_flagged,catch_rate,true_basin_p95_deg");
    for m in &r.summaries {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{}",
            m.noise,
            m.regime,
            m.runs,
            m.p50_deg,
            m.p90_deg,
            m.p95_deg,
            m.max_deg,
            m.ambiguous_rate,
            m.wrong_basin_rate,
            m.wrong_basin,
            m.wrong_basin_flagged,
            m.catch_rate.map_or(String::new(), |c| c.to_string()),
            m.true_basin_p95_deg
        );
    }
    s
}

/// The figure: the cumulative distribution of the error per noise level, sunlit and shadow.
pub fn figure(r: &MonteCarloReport, noise: &[f64]) -> Figure {
    let panel = |lit: bool| {
        let series = noise
            .iter()
            .enumerate()
            .map(|(i, &d)| {
                let mut e: Vec<f64> = r
                    .runs
                    .iter()
                    .filter(|x| x.noise == d && x.sunlit == lit)
                    .map(|x| x.error_deg.max(1e-3))
                    .collect();
                e.sort_by(f64::total_cmp);
                let n = e.len().max(1) as f64;
                let pts = e.iter().enumerate().map(|(k, &v)| (v, (k + 1) as f64 / n)).collect();
                Series::line(format!("{} % noise", 100.0 * d), pts, i)
            })
            .collect();
        Panel {
            title: if lit {
                "sunlit: rotation error".into()
            } else {
                "shadow: body-nadir error (yaw held)".into()
            },
            x_label: "error (deg, log scale)".into(),
            y_label: "fraction of determinations ≤ error".into(),
            series,
            log_y: false,
            log_x: true,
        }
    };
    Figure {
        title: format!(
            "Monte Carlo: {} random LEO geometries, {} restarts",
            r.geometries, r.restarts
        ),
        panels: vec![panel(true), panel(false)],
        columns: 2,
        size: (1100, 480),
    }
}

/// Runs the command.
pub fn run(args: &MonteCarloArgs) -> Result<(), CommandError> {
    let (geometries, restarts) = if args.small {
        (8, 10)
    } else {
        (args.geometries, args.restarts)
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()
        .map_err(|e| CommandError(format!("thread pool: {e}")))?;
    if args.confidence {
        let mut confidence = thermatt::attitude::ConfidenceConfig::<f64>::default();
        if let Some(v) = args.min_lr {
            confidence.min_likelihood_ratio = v;
        }
        if let Some(v) = args.max_cost_per_dof {
            confidence.max_cost_per_dof = v;
        }
        if let Some(v) = args.max_sigma_deg {
            confidence.max_sigma_rad = v.to_radians();
        }
        let settings = crate::confidence_mc::Settings {
            geometries,
            draws: if args.small { 1 } else { args.draws },
            noise: args.noise.clone(),
            restarts,
            seed: args.seed,
            sigma_floor: args.sigma_floor,
            sigma_scale: args.sigma_scale,
            disturb: args.disturb,
            confidence,
            cases_dir: args.cases.clone(),
            confidence_restarts: args.confidence_restarts,
        };
        let md = pool.install(|| crate::confidence_mc::run(&settings, &args.out, &args.stem, !args.no_progress))?;
        print!("{md}");
        eprintln!(
            "wrote {}.md and {}-runs.csv",
            args.out.join(&args.stem).display(),
            args.out.join(&args.stem).display()
        );
        return Ok(());
    }
    let report = pool.install(|| campaign(geometries, &args.noise, restarts, args.seed, !args.no_progress))?;
    let base = args.out.join("montecarlo");
    write_text(&base.with_extension("md"), &markdown(&report))?;
    write_text(&base.with_extension("csv"), &summary_csv(&report))?;
    write_text(&args.out.join("montecarlo-runs.csv"), &runs_csv(&report))?;
    if !args.no_plot {
        write_figure(&base, &figure(&report, &args.noise)).map_err(CommandError)?;
    }
    if args.json {
        return print_json(&report);
    }
    print!("{}", markdown(&report));
    eprintln!("wrote {}.{{md,csv,svg,png}} and montecarlo-runs.csv", base.display());
    Ok(())
}
