//! `thermatt fault-inject`: single-bit upsets of the estimator during a pass, under each protection level (see
//! [`crate::fault_injection`] for the sites and the classification).

use super::simulate_pass::PassFile;
use super::{print_json, CommandError};
use crate::fault_injection::{checkpoints, inject, Tallies, Tally, HARMLESS_DEG};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;
use thermatt::estimator::Protection;

/// Arguments of `thermatt fault-inject`.
#[derive(Debug, Clone, clap::Args)]
pub struct FaultInjectArgs {
    /// The pass file.
    #[arg(default_value = "fixtures/passes/case2-orbit.toml")]
    pub pass: PathBuf,
    /// Injections per protection level.
    #[arg(long, default_value_t = 100_000)]
    pub injections: usize,
    /// Protection levels to run.
    #[arg(long, value_delimiter = ',', default_values_t = [Level::None, Level::Standard, Level::Full])]
    pub protection: Vec<Level>,
    /// Checkpoints (estimator snapshots) along the pass, one every `--every-s` seconds after warm-up.
    #[arg(long, default_value_t = 24)]
    pub checkpoints: usize,
    /// Seconds between checkpoints.
    #[arg(long, default_value_t = 200.0)]
    pub every_s: f64,
    /// Seed of the injection stream.
    #[arg(long, default_value_t = 11)]
    pub seed: u64,
    /// Worker threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Write `fault-injection.md` here as well.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Hide the progress bar.
    #[arg(long)]
    pub no_progress: bool,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

/// A protection level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Level {
    /// No checks.
    None,
    /// Seals and the self-check.
    Standard,
    /// Seals, self-check and dual execution.
    Full,
}

impl std::fmt::Display for Level {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Level::None => "none",
            Level::Standard => "standard",
            Level::Full => "full",
        })
    }
}

impl Level {
    fn protection(self) -> Protection {
        match self {
            Level::None => Protection::NONE,
            Level::Standard => Protection::STANDARD,
            Level::Full => Protection::FULL,
        }
    }
}

/// Counts per outcome, as printed in JSON (the core's [`Tally`]).
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
pub struct Counts {
    /// Injections.
    pub injections: usize,
    /// Harmless.
    pub harmless: usize,
    /// Detected.
    pub detected: usize,
    /// Rejected (no output).
    pub rejected: usize,
    /// Escaped.
    pub escaped: usize,
    /// Crashed.
    pub crashed: usize,
}

impl From<Tally> for Counts {
    fn from(t: Tally) -> Self {
        let Tally {
            injections,
            harmless,
            detected,
            rejected,
            escaped,
            crashed,
        } = t;
        Counts {
            injections,
            harmless,
            detected,
            rejected,
            escaped,
            crashed,
        }
    }
}

/// The result of one protection level.
#[derive(Debug, Clone, Serialize)]
pub struct LevelResult {
    /// The level.
    pub protection: Level,
    /// All injections.
    pub total: Counts,
    /// Per site (its kebab-case name).
    pub sites: Vec<(&'static str, Counts)>,
    /// The tallies behind these counts.
    #[serde(skip)]
    pub tallies: Tallies,
}

/// Runs the campaign.
pub fn campaign(args: &FaultInjectArgs) -> Result<Vec<LevelResult>, CommandError> {
    let pass = PassFile::load(&args.pass)?;
    let mut out = Vec::new();
    for &level in &args.protection {
        let protection = level.protection();
        let cps = checkpoints(&pass, protection, args.every_s, args.checkpoints)?;
        let bar = if args.no_progress {
            ProgressBar::with_draw_target(Some(args.injections as u64), ProgressDrawTarget::hidden())
        } else {
            ProgressBar::new(args.injections as u64)
        };
        if let Ok(style) = ProgressStyle::with_template("{msg} {bar:40} {pos}/{len} {eta}") {
            bar.set_style(style);
        }
        bar.set_message(format!("fault injection, protection {level}"));
        let records: Vec<_> = (0..args.injections as u64)
            .into_par_iter()
            .map(|i| {
                let r = inject(&cps, protection, args.seed, i);
                bar.inc(1);
                r
            })
            .collect();
        bar.finish_and_clear();
        let mut tallies = Tallies::default();
        for r in &records {
            tallies.add(r.site, r.outcome);
        }
        out.push(LevelResult {
            protection: level,
            total: tallies.total.into(),
            sites: tallies
                .sites(protection)
                .map(|(site, t)| (site.name(), t.into()))
                .collect(),
            tallies,
        });
    }
    Ok(out)
}

/// The Markdown table of a campaign.
pub fn markdown(args: &FaultInjectArgs, results: &[LevelResult]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Single-bit upsets, `thermatt fault-inject {} --injections {} --checkpoints {} --every-s {} --seed {}`; \
         harmless = within {HARMLESS_DEG}° of the flip-free estimate.\n",
        args.pass.display(),
        args.injections,
        args.checkpoints,
        args.every_s,
        args.seed
    );
    let _ = writeln!(
        s,
        "| protection | site | injections | harmless | detected | rejected (no output) | escaped | crashed |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|---:|");
    let pct = |t: &Tally, n: usize| format!("{:.3} %", 100.0 * t.rate(n));
    for r in results {
        let rows = r
            .tallies
            .sites(r.protection.protection())
            .map(|(site, t)| (site.name(), t))
            .chain(std::iter::once(("**all**", r.tallies.total)));
        for (name, t) in rows {
            let _ = writeln!(
                s,
                "| {} | {name} | {} | {} | {} | {} | {} ({}) | {} |",
                r.protection,
                t.injections,
                pct(&t, t.harmless),
                pct(&t, t.detected),
                pct(&t, t.rejected),
                pct(&t, t.escaped),
                t.escaped,
                t.crashed
            );
        }
    }
    s
}

/// Runs `thermatt fault-inject`.
pub fn run(args: &FaultInjectArgs) -> Result<(), CommandError> {
    if args.injections == 0 || args.checkpoints == 0 {
        return Err(CommandError("--injections and --checkpoints must be positive".into()));
    }
    if !(args.every_s.is_finite() && args.every_s > 0.0) {
        return Err(CommandError(format!(
            "--every-s must be positive (got {})",
            args.every_s
        )));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()
        .map_err(|e| CommandError(e.to_string()))?;
    // A panic is counted as a crash; keep its message off the terminal.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let results = pool.install(|| campaign(args));
    std::panic::set_hook(hook);
    let results = results?;
    let md = markdown(args, &results);
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).map_err(|e| CommandError(format!("{}: {e}", dir.display())))?;
        let p = dir.join("fault-injection.md");
        std::fs::write(&p, &md).map_err(|e| CommandError(format!("{}: {e}", p.display())))?;
    }
    if args.json {
        print_json(&results)
    } else {
        print!("{md}");
        Ok(())
    }
}
