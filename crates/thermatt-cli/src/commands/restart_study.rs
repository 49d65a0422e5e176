//! `thermatt restart-study [--geometries N] [--seed S] [--json]`: how often the restart solver recovers the
//! noise-free truth as a function of the number of random restarts (1, 3, 10, 30, 100, 1000), over random lit LEO
//! geometries and attitudes (see [`crate::random_geometry::draw`]).

use super::{print_json, CommandError};
use crate::random_geometry::draw;
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;
use thermatt::attitude::{solve, PlateModel, Problem, RestartConfig};
use thermatt::flux::{absorbed, cubesat6, AlbedoModel, FluxSample};

/// Arguments of `thermatt restart-study`.
#[derive(Debug, Clone, clap::Args)]
pub struct RestartStudyArgs {
    /// Number of random lit geometries.
    #[arg(long, default_value_t = 200)]
    pub geometries: usize,
    /// Seed of the geometry generator (restart seeds derive from it).
    #[arg(long, default_value_t = 2026)]
    pub seed: u64,
    /// Success threshold: rotation error from the truth (deg).
    #[arg(long, default_value_t = 0.01)]
    pub tolerance_deg: f64,
    /// Restart counts to study.
    #[arg(long, value_delimiter = ',', default_values_t = RESTART_COUNTS)]
    pub counts: Vec<usize>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// One row: a restart count and its success rate.
#[derive(Debug, Clone, Serialize)]
pub struct StudyRow {
    /// Random restarts per determination.
    pub restarts: usize,
    /// Determinations within the tolerance of the truth.
    pub successes: usize,
    /// Fraction within the tolerance.
    pub success_rate: f64,
    /// Fraction flagged ambiguous.
    pub ambiguous_rate: f64,
    /// Mean model evaluations per determination.
    pub mean_evaluations: f64,
}

/// The study report.
#[derive(Debug, Clone, Serialize)]
pub struct StudyReport {
    /// Geometries drawn.
    pub geometries: usize,
    /// Generator seed.
    pub seed: u64,
    /// Success threshold (deg).
    pub tolerance_deg: f64,
    /// One row per restart count.
    pub rows: Vec<StudyRow>,
}

/// The restart counts studied.
pub const RESTART_COUNTS: [usize; 6] = [1, 3, 10, 30, 100, 1000];

/// Runs the study.
pub fn study(args: &RestartStudyArgs) -> Result<StudyReport, CommandError> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(args.seed);
    let plates = cubesat6::<f64>();
    let mut counts = vec![(0usize, 0usize, 0usize); args.counts.len()];
    for g in 0..args.geometries {
        let geo = draw(&mut rng, true);
        let ctx = geo
            .context::<f64>(AlbedoModel::Dissertation)
            .ok_or_else(|| CommandError("flux context".into()))?;
        let mut samples = [FluxSample::default(); 6];
        absorbed(&ctx, &plates, &geo.truth, &mut samples).map_err(|e| CommandError(e.to_string()))?;
        let measured = samples.map(|s| s.absorbed_w_m2);
        let model = PlateModel::new(&ctx, &plates);
        let problem = Problem::new(&model, &measured).map_err(|e| CommandError(e.to_string()))?;
        for (slot, &k) in counts.iter_mut().zip(args.counts.iter()) {
            let cfg = RestartConfig {
                restarts: k,
                ..RestartConfig::default()
            };
            let mut r = Xoshiro256PlusPlus::seed_from_u64(args.seed.wrapping_mul(1_000_003).wrapping_add(g as u64));
            let sol = solve(&problem, &cfg, &[], &mut r).map_err(|e| CommandError(e.to_string()))?;
            if sol.attitude.rotation_angle_to(&geo.truth).to_degrees() <= args.tolerance_deg {
                slot.0 += 1;
            }
            if sol.ambiguous {
                slot.1 += 1;
            }
            slot.2 += sol.evaluations;
        }
    }
    let n = args.geometries.max(1) as f64;
    let rows = args
        .counts
        .iter()
        .zip(counts)
        .map(|(&restarts, (ok, amb, ev))| StudyRow {
            restarts,
            successes: ok,
            success_rate: ok as f64 / n,
            ambiguous_rate: amb as f64 / n,
            mean_evaluations: ev as f64 / n,
        })
        .collect();
    Ok(StudyReport {
        geometries: args.geometries,
        seed: args.seed,
        tolerance_deg: args.tolerance_deg,
        rows,
    })
}

/// Runs the command.
pub fn run(args: &RestartStudyArgs) -> Result<(), CommandError> {
    let r = study(args)?;
    if args.json {
        return print_json(&r);
    }
    println!(
        "{} random lit LEO geometries (seed {}), noise-free, success = within {}° of the truth",
        r.geometries, r.seed, r.tolerance_deg
    );
    println!("| restarts | success rate | ambiguous | evaluations / determination |");
    println!("|---:|---:|---:|---:|");
    for row in &r.rows {
        println!(
            "| {} | {:.1} % ({}/{}) | {:.1} % | {:.0} |",
            row.restarts,
            100.0 * row.success_rate,
            row.successes,
            r.geometries,
            100.0 * row.ambiguous_rate,
            row.mean_evaluations
        );
    }
    Ok(())
}
