//! The host driver of the fault-injection harness (issue 11): single bit flips in the estimator's configuration,
//! state and intermediate buffers, at random moments of an estimate, classified against the same estimate without
//! the flip.
//!
//! A pass is simulated and fed to an [`Estimator`] (f64); at regular *checkpoints* after warm-up the estimator is
//! cloned just before an estimate. The sites, the draw of an injection, the hooks, the classification and the
//! tally are the core's [`thermatt::integrity::injection`] (shared with the QEMU harness `thermatt-qemu-faults`);
//! this module runs the pass, keeps the checkpoints and catches panics (counted as crashes).

use crate::commands::simulate_pass::{simulate, PassFile};
use crate::commands::CommandError;
use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use thermatt::estimator::{Estimator, EstimatorConfig, Protection};
use thermatt::ihcp::{BeckConfig, Sample};
use thermatt::integrity::injection::{self, Draw, Reference, FOLLOW_UP_SAMPLES};
pub use thermatt::integrity::injection::{Outcome, Site, Tallies, Tally, HARMLESS_DEG};

type Est = Estimator<f64, Xoshiro256PlusPlus>;

/// A cloned estimator just before an estimate, with what follows it.
#[derive(Clone)]
pub struct Checkpoint {
    est: Est,
    t_s: f64,
    /// The follow-up samples (channel, sample), row by row.
    follow: Vec<(usize, Sample<f64>)>,
    reference: Reference<f64>,
}

/// Builds the estimator of `pass` with `protection`, runs the pass and keeps a checkpoint every `every_s` seconds
/// after the first successful warm estimate (at most `max` of them).
pub fn checkpoints(
    pass: &PassFile,
    protection: Protection,
    every_s: f64,
    max: usize,
) -> Result<Vec<Checkpoint>, CommandError> {
    let rows = simulate(pass, &mut |_, _| {})?;
    let spec = pass.spec()?;
    let es = &pass.estimator;
    let dt = pass.sample_interval_s;
    let mut cfg = EstimatorConfig::<f64>::for_interval(dt, es.future_steps);
    cfg.warm_restarts = es.warm_restarts;
    cfg.cold_restarts = es.cold_restarts;
    cfg.protection = protection;
    let mut est = Estimator::new(pass.provider()?, cfg, Xoshiro256PlusPlus::seed_from_u64(es.seed));
    let mut beck = BeckConfig::new(&spec, dt, pass.noise.sigma_c, es.future_steps);
    beck.quantum_k = pass.noise.quantum_c;
    for (_, n) in pass.layout()? {
        est.add_channel(&spec, n, beck)
            .map_err(|e| CommandError(e.to_string()))?;
    }
    let every = ((es.estimate_every_s / dt).round() as usize).max(1);
    let between = ((every_s / dt).round() as usize).max(1);
    let mut out = Vec::new();
    let mut warm = false;
    let mut last_checkpoint: Option<usize> = None;
    for (k, row) in rows.iter().enumerate() {
        for (m, &y) in row.temps_k.iter().enumerate() {
            est.push(m, Sample::new(row.t_s, y))
                .map_err(|e| CommandError(e.to_string()))?;
        }
        if k % every != 0 || k == 0 {
            continue;
        }
        let Some(ta) = est.aligned_time() else { continue };
        let due = warm && last_checkpoint.is_none_or(|c| k >= c + between);
        if due && out.len() < max {
            let follow: Vec<(usize, Sample<f64>)> = rows
                .iter()
                .skip(k + 1)
                .take(FOLLOW_UP_SAMPLES)
                .flat_map(|r| r.temps_k.iter().enumerate().map(|(m, &y)| (m, Sample::new(r.t_s, y))))
                .collect();
            let reference = Reference::measure(&mut est.clone(), ta, &follow);
            out.push(Checkpoint {
                est: est.clone(),
                t_s: ta,
                follow,
                reference,
            });
            last_checkpoint = Some(k);
        }
        if est.estimate(ta).is_ok() {
            warm = true;
        }
    }
    if out.is_empty() {
        return Err(CommandError("the pass gave no checkpoint (too short?)".into()));
    }
    Ok(out)
}

/// One injection's record.
#[derive(Debug, Clone, Copy)]
pub struct Injection {
    /// Checkpoint index.
    pub checkpoint: usize,
    /// Site.
    pub site: Site,
    /// Outcome.
    pub outcome: Outcome,
}

/// Runs injection `index` (deterministic in `seed` and `index`; see [`injection::injection_seed`]).
pub fn inject(checkpoints: &[Checkpoint], protection: Protection, seed: u64, index: u64) -> Injection {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(injection::injection_seed(seed, index));
    let draw = Draw::new(&mut rng, protection, checkpoints.len(), |c| {
        checkpoints.get(c).map_or(1, |cp| cp.reference.evaluations)
    });
    let Some(cp) = checkpoints.get(draw.checkpoint) else {
        // No checkpoint: `checkpoints` refuses to return none, so this is a caller's error; count it as the worst.
        return Injection {
            checkpoint: draw.checkpoint,
            site: draw.site,
            outcome: Outcome::Crash,
        };
    };
    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        injection::run(&mut cp.est.clone(), cp.t_s, &cp.follow, &cp.reference, &draw)
    }));
    Injection {
        checkpoint: draw.checkpoint,
        site: draw.site,
        outcome: run.unwrap_or(Outcome::Crash),
    }
}
