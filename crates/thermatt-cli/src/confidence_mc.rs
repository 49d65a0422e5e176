//! The issue-12 campaign behind `thermatt montecarlo --confidence`: the weighted fit, its Cramér–Rao bound and the
//! verdict, side by side with the unweighted snapshot, over the nine reference orbits and random LEO geometries.
//!
//! **Scenes.** The nine dissertation cases (`fixtures/dissertation/case-*.toml`, truth and epoch as published), each
//! with `draws` noise draws per level, and `geometries` random LEO geometries from [`crate::random_geometry::draw`]
//! with one draw per level. Measurement noise is relative Gaussian, q (1 + δ N(0, 1)) clamped at 0, as in the
//! baseline campaign.
//!
//! **Solvers.** Per snapshot: the unweighted restart solver (the baseline, its `ambiguous` flag), and the weighted
//! one with the noise model σ_m = (s·δ) q_m + σ₀ (s = `sigma_scale`, 1 for a matched model; σ₀ = `sigma_floor`).
//! With `disturb` = d the most illuminated sensor reads (1 + d) q on top of the noise (SPEC §7(e)), and the
//! weighted fit runs with least squares, Huber (k = 1.345) and Cauchy (c = 2.385).
//!
//! **Scores.** *Confident-wrong*: the verdict is confident and the error exceeds 5× the predicted total 1σ
//! ([`thermatt::attitude::Bound::total_sigma_rad`]) or 20°. *Efficiency*: per angle, the RMS over confident results
//! of the error divided by its predicted 1σ (1 for an efficient estimator whose bound is right). Every run is seeded
//! by (seed, group, scene, level, draw), so the result does not depend on the thread count.

use crate::accuracy::{gaussian, quantile, stream, Case};
use crate::commands::CommandError;
use crate::random_geometry::draw;
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use thermatt::attitude::{solve, ConfidenceConfig, Loss, NoiseModel, PlateModel, Problem, RestartConfig, Solution};
use thermatt::flux::{absorbed, cubesat6, AlbedoModel, EpochContext, FluxSample, Plate};
use thermatt::frames::{wrap_pi, Attitude};

/// A wrong result: more than this rotation error (deg), whatever its predicted σ.
pub const WRONG_DEG: f64 = 20.0;
/// A wrong result: more than this many predicted total 1σ.
pub const WRONG_SIGMAS: f64 = 5.0;

/// Settings of the campaign.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Random geometries (one draw per level each).
    pub geometries: usize,
    /// Noise draws per level for each of the nine reference cases (0: no reference cases).
    pub draws: usize,
    /// Relative 1σ noise levels.
    pub noise: Vec<f64>,
    /// Random restarts per solve.
    pub restarts: usize,
    /// Seed.
    pub seed: u64,
    /// σ₀ of the estimator's noise model (W/m²).
    pub sigma_floor: f64,
    /// The estimator's relative noise as a multiple of the true level (1: matched).
    pub sigma_scale: f64,
    /// One sensor disturbed by this fraction (robust-loss experiment).
    pub disturb: Option<f64>,
    /// Verdict thresholds.
    pub confidence: ConfidenceConfig<f64>,
    /// Folder of the reference cases.
    pub cases_dir: std::path::PathBuf,
    /// Random descents a weighted fit tops up to; `None` for the library's default.
    pub confidence_restarts: Option<usize>,
}

/// One weighted determination.
#[derive(Debug, Clone, Serialize)]
pub struct ConfRun {
    /// `reference` or `random`.
    pub group: &'static str,
    /// Case name or geometry index.
    pub scene: String,
    /// True relative noise.
    pub noise: f64,
    /// Draw index.
    pub draw: usize,
    /// `ls`, `huber` or `cauchy`.
    pub loss: &'static str,
    /// Yaw determined (sunlit).
    pub sunlit: bool,
    /// Rotation error (deg); body-nadir angle in shadow.
    pub error_deg: f64,
    /// Signed angle errors (rad): pitch, yaw (0 when held), roll.
    pub angle_error_rad: [f64; 3],
    /// Predicted 1σ per angle (rad), NaN when absent.
    pub sigma_rad: [f64; 3],
    /// Predicted total 1σ (deg), NaN when no bound.
    pub total_sigma_deg: f64,
    /// Condition number of F (NaN when no bound).
    pub condition: f64,
    /// The verdict.
    pub confident: bool,
    /// Why not confident.
    pub doubt: &'static str,
    /// Largest likelihood ratio among the distinct rivals (0 without any).
    pub max_rival_lr: f64,
    /// J_w / dof of the best.
    pub cost_per_dof: f64,
    /// Distinct candidates in the table.
    pub candidates: usize,
    /// Confident and wrong (see the module docs).
    pub confident_wrong: bool,
    /// The unweighted baseline's error (deg) on the same data (LS rows only; NaN otherwise).
    pub baseline_error_deg: f64,
    /// The unweighted baseline's `ambiguous` flag.
    pub baseline_ambiguous: bool,
}

/// Summary of one (noise, loss, regime).
#[derive(Debug, Clone, Serialize)]
pub struct ConfSummary {
    /// True relative noise.
    pub noise: f64,
    /// Loss.
    pub loss: &'static str,
    /// `sunlit` or `shadow`.
    pub regime: &'static str,
    /// Runs.
    pub runs: usize,
    /// Confident fraction.
    pub confident_rate: f64,
    /// Not-confident fraction (ambiguous, poor fit, imprecise or no bound).
    pub ambiguous_rate: f64,
    /// Not confident because of a plausible rival.
    pub rival_rate: f64,
    /// Not confident because of a poor fit.
    pub poor_fit_rate: f64,
    /// Not confident because the predicted σ is too large (or no bound).
    pub imprecise_rate: f64,
    /// Confident-wrong count.
    pub confident_wrong: usize,
    /// Confident-wrong fraction of all runs.
    pub confident_wrong_rate: f64,
    /// p50 error of confident results (deg).
    pub p50_confident_deg: f64,
    /// p95 error of confident results (deg).
    pub p95_confident_deg: f64,
    /// p50 error of all results (deg).
    pub p50_all_deg: f64,
    /// p95 error of all results (deg).
    pub p95_all_deg: f64,
    /// RMS of error/σ per angle over confident results.
    pub efficiency: [f64; 3],
    /// Baseline: results > 20° off and not flagged ambiguous, fraction.
    pub baseline_wrong_unflagged_rate: f64,
    /// Baseline: ambiguous fraction.
    pub baseline_ambiguous_rate: f64,
    /// Baseline p50 (deg).
    pub baseline_p50_deg: f64,
    /// Baseline p95 (deg).
    pub baseline_p95_deg: f64,
}

struct Scene {
    group: &'static str,
    group_id: u64,
    index: usize,
    name: String,
    ctx: EpochContext<f64>,
    truth: Attitude<f64>,
    draws: usize,
}

fn loss_name(l: &Loss<f64>) -> &'static str {
    match l {
        Loss::LeastSquares => "ls",
        Loss::Huber { .. } => "huber",
        Loss::Cauchy { .. } => "cauchy",
    }
}

/// Signed per-angle errors (rad) and the rotation error (deg, body-nadir angle when yaw is held).
/// More than [`WRONG_DEG`] off, or more than [`WRONG_SIGMAS`] predicted total 1σ (`total_deg`; a run without a
/// bound counts as wrong).
fn is_wrong(error_deg: f64, total_deg: f64) -> bool {
    error_deg > WRONG_DEG || !total_deg.is_finite() || error_deg > WRONG_SIGMAS * total_deg
}

impl ConfRun {
    /// Wrong (confident or not): see [`WRONG_DEG`] and [`WRONG_SIGMAS`].
    pub fn is_wrong(&self) -> bool {
        is_wrong(self.error_deg, self.total_sigma_deg)
    }
}

fn angle_errors(est: &Attitude<f64>, truth: &Attitude<f64>, yaw: bool) -> ([f64; 3], f64) {
    let e = crate::accuracy::errors(est, truth, yaw);
    let d = [
        est.pitch - truth.pitch,
        if yaw { wrap_pi(est.yaw - truth.yaw) } else { 0.0 },
        wrap_pi(est.roll - truth.roll),
    ];
    (d, e.rotation_deg)
}

fn score(
    scene: &Scene,
    noise: f64,
    d: usize,
    sol: &Solution<f64>,
    baseline: Option<&Solution<f64>>,
    loss: &'static str,
) -> ConfRun {
    let yaw = sol.determined[1];
    let (err, rot) = angle_errors(&sol.attitude, &scene.truth, yaw);
    let (sigma, total, cond) = match sol.bound.as_ref() {
        Some(b) => (
            b.sigma_rad.map(|s| s.unwrap_or(f64::NAN)),
            b.total_sigma_rad.to_degrees(),
            b.condition,
        ),
        None => ([f64::NAN; 3], f64::NAN, f64::NAN),
    };
    let max_rival_lr = sol
        .candidates()
        .filter(|c| c.attitude.rotation_angle_to(&sol.attitude) > 1f64.to_radians())
        .map(|c| c.likelihood_ratio)
        .fold(0.0, f64::max);
    let wrong = is_wrong(rot, total);
    let (be, ba) = match baseline {
        Some(b) => (angle_errors(&b.attitude, &scene.truth, b.determined[1]).1, b.ambiguous),
        None => (f64::NAN, false),
    };
    ConfRun {
        group: scene.group,
        scene: scene.name.clone(),
        noise,
        draw: d,
        loss,
        sunlit: yaw,
        error_deg: rot,
        angle_error_rad: err,
        sigma_rad: sigma,
        total_sigma_deg: total,
        condition: cond,
        confident: sol.verdict.confident,
        doubt: sol.verdict.doubt.name(),
        max_rival_lr,
        cost_per_dof: sol.verdict.cost_per_dof,
        candidates: sol.candidate_count,
        confident_wrong: sol.verdict.confident && wrong,
        baseline_error_deg: be,
        baseline_ambiguous: ba,
    }
}

/// The most illuminated sensor.
fn brightest(q: &[f64]) -> usize {
    q.iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map_or(0, |(i, _)| i)
}

fn one(scene: &Scene, level: usize, d: usize, s: &Settings) -> Result<Vec<ConfRun>, CommandError> {
    let noise = s.noise.get(level).copied().unwrap_or(0.0);
    let plates: [Plate<f64>; 6] = cubesat6();
    let mut samples = [FluxSample::default(); 6];
    absorbed(&scene.ctx, &plates, &scene.truth, &mut samples).map_err(|e| CommandError(e.to_string()))?;
    let q = samples.map(|x| x.absorbed_w_m2);
    let path = [scene.group_id, scene.index as u64, level as u64, d as u64];
    let mut nrng = stream(s.seed, &[path[0], path[1], path[2], path[3], 0]);
    let mut measured: Vec<f64> = q
        .iter()
        .map(|&x| (x * (1.0 + noise * gaussian(&mut nrng))).max(0.0))
        .collect();
    if let Some(dist) = s.disturb {
        if let Some(m) = measured.get_mut(brightest(&q)) {
            *m *= 1.0 + dist;
        }
    }
    let model = PlateModel::new(&scene.ctx, &plates);
    let problem = Problem::new(&model, &measured).map_err(|e| CommandError(e.to_string()))?;
    let defaults = RestartConfig::<f64>::default();
    let base = RestartConfig {
        restarts: s.restarts,
        confidence: s.confidence,
        confidence_restarts: s.confidence_restarts.unwrap_or(defaults.confidence_restarts),
        ..defaults
    };
    let err = |e: thermatt::attitude::AttitudeError| CommandError(format!("{}: {e}", scene.name));
    let baseline = solve(
        &problem,
        &base,
        &[],
        &mut stream(s.seed, &[path[0], path[1], path[2], path[3], 1]),
    )
    .map_err(err)?;
    let nm = NoiseModel::new((noise * s.sigma_scale).max(0.0), s.sigma_floor).map_err(err)?;
    let losses: Vec<Loss<f64>> = if s.disturb.is_some() {
        vec![Loss::LeastSquares, Loss::huber(), Loss::cauchy()]
    } else {
        vec![Loss::LeastSquares]
    };
    let mut out = Vec::new();
    for loss in losses {
        let cfg = RestartConfig {
            noise: Some(nm),
            loss,
            ..base
        };
        // The same restart stream as the baseline: the two differ only by the weighting.
        let sol = solve(
            &problem,
            &cfg,
            &[],
            &mut stream(s.seed, &[path[0], path[1], path[2], path[3], 1]),
        )
        .map_err(err)?;
        out.push(score(scene, noise, d, &sol, Some(&baseline), loss_name(&loss)));
    }
    Ok(out)
}

fn scenes(s: &Settings) -> Result<Vec<Scene>, CommandError> {
    let mut v = Vec::new();
    if s.draws > 0 {
        let mut files: Vec<_> = std::fs::read_dir(&s.cases_dir)
            .map_err(|e| CommandError(format!("{}: {e}", s.cases_dir.display())))?
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| {
                p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("case-") && n.ends_with(".toml"))
            })
            .collect();
        files.sort();
        for (i, f) in files.iter().enumerate() {
            let c = Case::load(f)?;
            v.push(Scene {
                group: "reference",
                group_id: 0,
                index: i,
                name: c.name.clone(),
                ctx: c.ctx,
                truth: c.truth,
                draws: s.draws,
            });
        }
    }
    let mut rng = stream(s.seed, &[u64::MAX]);
    for g in 0..s.geometries {
        let geo = draw(&mut rng, false);
        let ctx = geo
            .context::<f64>(AlbedoModel::Dissertation)
            .ok_or_else(|| CommandError(format!("geometry {g}: flux context failed")))?;
        v.push(Scene {
            group: "random",
            group_id: 1,
            index: g,
            name: g.to_string(),
            ctx,
            truth: geo.truth,
            draws: 1,
        });
    }
    Ok(v)
}

/// Runs the campaign (parallel over snapshots).
pub fn campaign(s: &Settings, progress: Option<&indicatif::ProgressBar>) -> Result<Vec<ConfRun>, CommandError> {
    if s.restarts == 0 {
        return Err(CommandError("--restarts must be at least 1".into()));
    }
    if let Some(bad) = s.noise.iter().find(|d| !(d.is_finite() && **d >= 0.0)) {
        return Err(CommandError(format!("--noise {bad} must be finite and ≥ 0")));
    }
    s.confidence.validate().map_err(|e| CommandError(e.to_string()))?;
    let sc = scenes(s)?;
    let jobs: Vec<(usize, usize, usize)> = sc
        .iter()
        .enumerate()
        .flat_map(|(i, x)| (0..s.noise.len()).flat_map(move |l| (0..x.draws).map(move |d| (i, l, d))))
        .collect();
    if let Some(p) = progress {
        p.set_length(jobs.len() as u64);
    }
    let runs: Result<Vec<Vec<ConfRun>>, CommandError> = jobs
        .par_iter()
        .map(|&(i, l, d)| {
            let scene = sc.get(i).ok_or_else(|| CommandError(format!("scene {i} missing")))?;
            let r = one(scene, l, d, s);
            if let Some(p) = progress {
                p.inc(1);
            }
            r
        })
        .collect();
    Ok(runs?.into_iter().flatten().collect())
}

fn rate(k: usize, n: usize) -> f64 {
    if n == 0 {
        f64::NAN
    } else {
        k as f64 / n as f64
    }
}

/// Per angle (pitch, yaw, roll), the RMS of (angle error / predicted 1σ) over `runs` with a finite positive σ
/// (NaN when none has one).
fn efficiency<'a>(runs: impl Iterator<Item = &'a ConfRun> + Clone) -> [f64; 3] {
    let mut eff = [f64::NAN; 3];
    for (i, slot) in eff.iter_mut().enumerate() {
        let z: Vec<f64> = runs
            .clone()
            .filter_map(|r| {
                let s = r.sigma_rad.get(i).copied()?;
                let e = r.angle_error_rad.get(i).copied()?;
                (s.is_finite() && s > 0.0).then(|| (e / s).powi(2))
            })
            .collect();
        if !z.is_empty() {
            *slot = (z.iter().sum::<f64>() / z.len() as f64).sqrt();
        }
    }
    eff
}

/// The one-sided 95 % Clopper–Pearson upper bound of a rate with `k` events in `n` trials: the p at which
/// P(X ≤ k | n, p) = 0.05 (bisection on the binomial CDF, summed in logs). NaN for `n = 0`.
pub fn upper95(k: usize, n: usize) -> f64 {
    if n == 0 {
        return f64::NAN;
    }
    if k >= n {
        return 1.0;
    }
    if k == 0 {
        return 1.0 - 0.05_f64.powf(1.0 / n as f64);
    }
    let cdf = |p: f64| {
        let (lp, lq) = (p.ln(), (-p).ln_1p());
        let mut log_c = 0.0;
        let mut sum = 0.0;
        for i in 0..=k {
            if i > 0 {
                log_c += ((n - i + 1) as f64).ln() - (i as f64).ln();
            }
            sum += (log_c + i as f64 * lp + (n - i) as f64 * lq).exp();
        }
        sum
    };
    let (mut lo, mut hi) = (k as f64 / n as f64, 1.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if cdf(mid) > 0.05 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Rival thresholds below the campaign's at which `summary_csv` re-counts the confident-wrong results from the
/// per-run fields (a lower threshold can only take the confident mark away, so it needs no re-solve).
const LOWER_THRESHOLDS: [(f64, &str); 3] = [(3e-3, "3e-3"), (1e-3, "1e-3"), (1e-4, "1e-4")];

/// The per-level summary of the least-squares runs for `<stem>-summary.csv`: runs, confident, confident-wrong
/// with its rate and 95 % upper bounds (over all runs and over the confident ones), the not-confident rate, the
/// efficiency per angle (with and without the confident-wrong results), the wrong results (confident or not),
/// and the confident-wrong count at each rival threshold below `min_lr` (with the not-confident rate at the first
/// of them).
pub fn summary_csv(runs: &[ConfRun], noise: &[f64], min_lr: f64) -> String {
    let lower: Vec<(f64, &str)> = LOWER_THRESHOLDS.into_iter().filter(|(t, _)| *t < min_lr).collect();
    let mut o = String::from("noise,regime,runs,confident,confident_wrong,confident_wrong_rate,upper95_over_runs,upper95_over_confident,not_confident_rate,eff_pitch,eff_yaw,eff_roll,eff_pitch_excl_wrong,eff_yaw_excl_wrong,eff_roll_excl_wrong,wrong_results");
    for (_, name) in &lower {
        let _ = write!(o, ",cw_lr_{name}");
    }
    // The not-confident rate is re-counted at the first lower threshold at or below 10⁻³.
    let not_confident_at = lower.iter().copied().find(|(t, _)| *t <= 1e-3);
    if let Some((_, name)) = not_confident_at {
        let _ = write!(o, ",not_confident_lr_{name}");
    }
    o.push('\n');
    let f = |x: f64, dec: usize| {
        if x.is_nan() {
            "nan".to_string()
        } else {
            format!("{x:.dec$}")
        }
    };
    for &d in noise {
        for (regime, lit) in [("sunlit", true), ("shadow", false)] {
            let sel: Vec<&ConfRun> = runs
                .iter()
                .filter(|r| r.noise == d && r.loss == "ls" && r.sunlit == lit)
                .collect();
            if sel.is_empty() {
                continue;
            }
            let n = sel.len();
            let conf: Vec<&ConfRun> = sel.iter().copied().filter(|r| r.confident).collect();
            let cw = conf.iter().filter(|r| r.confident_wrong).count();
            let eff = efficiency(conf.iter().copied());
            let eff_ok = efficiency(conf.iter().copied().filter(|r| !r.confident_wrong));
            let _ = write!(
                o,
                "{d},{regime},{n},{},{cw},{},{},{},{},{},{},{},{},{},{},{}",
                conf.len(),
                f(rate(cw, n), 6),
                f(upper95(cw, n), 6),
                f(upper95(cw, conf.len()), 6),
                f(rate(n - conf.len(), n), 6),
                f(eff[0], 4),
                f(eff[1], 4),
                f(eff[2], 4),
                f(eff_ok[0], 4),
                f(eff_ok[1], 4),
                f(eff_ok[2], 4),
                sel.iter().filter(|r| r.is_wrong()).count()
            );
            for (t, _) in &lower {
                let k = conf.iter().filter(|r| r.confident_wrong && r.max_rival_lr < *t).count();
                let _ = write!(o, ",{k}");
            }
            if let Some((t, _)) = not_confident_at {
                let still = conf.iter().filter(|r| r.max_rival_lr < t).count();
                let _ = write!(o, ",{}", f(rate(n - still, n), 6));
            }
            o.push('\n');
        }
    }
    o
}

/// Summaries per noise level, loss and regime.
pub fn summarise(runs: &[ConfRun], noise: &[f64]) -> Vec<ConfSummary> {
    let mut out = Vec::new();
    for &d in noise {
        for loss in ["ls", "huber", "cauchy"] {
            for (regime, lit) in [("sunlit", true), ("shadow", false)] {
                let sel: Vec<&ConfRun> = runs
                    .iter()
                    .filter(|r| r.noise == d && r.loss == loss && r.sunlit == lit)
                    .collect();
                if sel.is_empty() {
                    continue;
                }
                let n = sel.len();
                let conf: Vec<&&ConfRun> = sel.iter().filter(|r| r.confident).collect();
                let ce: Vec<f64> = conf.iter().map(|r| r.error_deg).collect();
                let all: Vec<f64> = sel.iter().map(|r| r.error_deg).collect();
                let be: Vec<f64> = sel.iter().map(|r| r.baseline_error_deg).collect();
                let eff = efficiency(conf.iter().map(|r| **r));
                let count = |f: &dyn Fn(&ConfRun) -> bool| sel.iter().filter(|r| f(r)).count();
                out.push(ConfSummary {
                    noise: d,
                    loss,
                    regime,
                    runs: n,
                    confident_rate: rate(conf.len(), n),
                    ambiguous_rate: rate(n - conf.len(), n),
                    rival_rate: rate(count(&|r| r.doubt == "rival"), n),
                    poor_fit_rate: rate(count(&|r| r.doubt == "poor-fit"), n),
                    imprecise_rate: rate(count(&|r| r.doubt == "imprecise" || r.doubt == "no-bound"), n),
                    confident_wrong: count(&|r| r.confident_wrong),
                    confident_wrong_rate: rate(count(&|r| r.confident_wrong), n),
                    p50_confident_deg: quantile(&ce, 0.5),
                    p95_confident_deg: quantile(&ce, 0.95),
                    p50_all_deg: quantile(&all, 0.5),
                    p95_all_deg: quantile(&all, 0.95),
                    efficiency: eff,
                    baseline_wrong_unflagged_rate: rate(
                        count(&|r| r.baseline_error_deg > WRONG_DEG && !r.baseline_ambiguous),
                        n,
                    ),
                    baseline_ambiguous_rate: rate(count(&|r| r.baseline_ambiguous), n),
                    baseline_p50_deg: quantile(&be, 0.5),
                    baseline_p95_deg: quantile(&be, 0.95),
                });
            }
        }
    }
    out
}

fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{:.1} %", 100.0 * x)
    } else {
        "—".into()
    }
}

fn num(x: f64, dec: usize) -> String {
    if x.is_finite() {
        format!("{x:.dec$}")
    } else {
        "—".into()
    }
}

/// The Markdown tables: the weighted verdict beside the unweighted baseline, and the efficiency.
pub fn markdown(s: &Settings, sums: &[ConfSummary]) -> String {
    let mut o = String::new();
    let c = &s.confidence;
    let _ = writeln!(
        o,
        "{} random LEO geometries + nine reference cases × {} draws per level (seed {}), {} restarts; estimator noise model σ = {}·δ·q + {} W/m²{}; verdict Λ_min = {:e}, J_w/dof ≤ {}, total 1σ ≤ {:.2}°. Confident-wrong = confident and error > {WRONG_SIGMAS}× predicted total 1σ or > {WRONG_DEG}°.",
        s.geometries,
        s.draws,
        s.seed,
        s.restarts,
        s.sigma_scale,
        s.sigma_floor,
        s.disturb.map_or_else(String::new, |d| format!("; brightest sensor disturbed by {:+.0} %", 100.0 * d)),
        c.min_likelihood_ratio,
        c.max_cost_per_dof,
        c.max_sigma_rad.to_degrees()
    );
    let _ = writeln!(o);
    let _ = writeln!(o, "| noise 1σ | loss | regime | runs | confident-wrong | not confident (rival / poor fit / imprecise) | p50 ° confident | p95 ° confident | p50 ° all | p95 ° all | unweighted: wrong & unflagged | unweighted: ambiguous | unweighted p50 / p95 ° |");
    let _ = writeln!(o, "|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for m in sums {
        let _ = writeln!(
            o,
            "| {} % | {} | {} | {} | {} ({}) | {} ({} / {} / {}) | {} | {} | {} | {} | {} | {} | {} / {} |",
            100.0 * m.noise,
            m.loss,
            m.regime,
            m.runs,
            pct(m.confident_wrong_rate),
            m.confident_wrong,
            pct(m.ambiguous_rate),
            pct(m.rival_rate),
            pct(m.poor_fit_rate),
            pct(m.imprecise_rate),
            num(m.p50_confident_deg, 2),
            num(m.p95_confident_deg, 2),
            num(m.p50_all_deg, 2),
            num(m.p95_all_deg, 2),
            pct(m.baseline_wrong_unflagged_rate),
            pct(m.baseline_ambiguous_rate),
            num(m.baseline_p50_deg, 2),
            num(m.baseline_p95_deg, 2),
        );
    }
    let _ = writeln!(o);
    let _ = writeln!(
        o,
        "Efficiency: RMS over confident results of (angle error / predicted 1σ), per angle (1 = the bound is right)."
    );
    let _ = writeln!(o);
    let _ = writeln!(o, "| noise 1σ | loss | regime | pitch | yaw | roll |");
    let _ = writeln!(o, "|---:|---|---|---:|---:|---:|");
    for m in sums {
        let _ = writeln!(
            o,
            "| {} % | {} | {} | {} | {} | {} |",
            100.0 * m.noise,
            m.loss,
            m.regime,
            num(m.efficiency[0], 2),
            num(m.efficiency[1], 2),
            num(m.efficiency[2], 2)
        );
    }
    o
}

/// The per-run CSV (the raw quantities behind the verdict, for recalibration).
pub fn runs_csv(runs: &[ConfRun]) -> String {
    let mut o = String::from("group,scene,noise,draw,loss,sunlit,error_deg,err_pitch_rad,err_yaw_rad,err_roll_rad,sigma_pitch_rad,sigma_yaw_rad,sigma_roll_rad,total_sigma_deg,condition,confident,doubt,max_rival_lr,cost_per_dof,candidates,confident_wrong,baseline_error_deg,baseline_ambiguous\n");
    for r in runs {
        let _ = writeln!(
            o,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:e},{},{},{},{},{}",
            r.group,
            r.scene,
            r.noise,
            r.draw,
            r.loss,
            u8::from(r.sunlit),
            r.error_deg,
            r.angle_error_rad[0],
            r.angle_error_rad[1],
            r.angle_error_rad[2],
            r.sigma_rad[0],
            r.sigma_rad[1],
            r.sigma_rad[2],
            r.total_sigma_deg,
            r.condition,
            u8::from(r.confident),
            r.doubt,
            r.max_rival_lr,
            r.cost_per_dof,
            r.candidates,
            u8::from(r.confident_wrong),
            r.baseline_error_deg,
            u8::from(r.baseline_ambiguous)
        );
    }
    o
}

/// Runs the campaign and writes `<stem>.md`, `<stem>-runs.csv`, `<stem>-summary.csv` and `<stem>-wrong.csv` into
/// `out`; returns the Markdown.
pub fn run(s: &Settings, out: &Path, stem: &str, progress: bool) -> Result<String, CommandError> {
    let bar = if progress {
        indicatif::ProgressBar::with_draw_target(Some(0), indicatif::ProgressDrawTarget::stderr())
    } else {
        indicatif::ProgressBar::hidden()
    };
    let runs = campaign(s, Some(&bar))?;
    bar.finish_and_clear();
    let sums = summarise(&runs, &s.noise);
    let md = markdown(s, &sums);
    crate::accuracy::write_text(&out.join(format!("{stem}.md")), &md)?;
    crate::accuracy::write_text(&out.join(format!("{stem}-runs.csv")), &runs_csv(&runs))?;
    let min_lr = s.confidence.min_likelihood_ratio;
    crate::accuracy::write_text(
        &out.join(format!("{stem}-summary.csv")),
        &summary_csv(&runs, &s.noise, min_lr),
    )?;
    let wrong: Vec<ConfRun> = runs.iter().filter(|r| r.is_wrong()).cloned().collect();
    crate::accuracy::write_text(&out.join(format!("{stem}-wrong.csv")), &runs_csv(&wrong))?;
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::{summary_csv, upper95, ConfRun};

    /// A least-squares run at 1 % noise: `error_deg` off at a predicted total 1σ of 1°, pitch carrying all of it.
    fn run(sunlit: bool, error_deg: f64, confident: bool, max_rival_lr: f64) -> ConfRun {
        let sigma = 1f64.to_radians();
        ConfRun {
            group: "random",
            scene: "0".into(),
            noise: 0.01,
            draw: 0,
            loss: "ls",
            sunlit,
            error_deg,
            angle_error_rad: [error_deg.to_radians(), 0.0, 0.0],
            sigma_rad: [sigma; 3],
            total_sigma_deg: 1.0,
            condition: 1.0,
            confident,
            doubt: if confident { "none" } else { "rival" },
            max_rival_lr,
            cost_per_dof: 1.0,
            candidates: 2,
            confident_wrong: confident && error_deg > 5.0,
            baseline_error_deg: error_deg,
            baseline_ambiguous: false,
        }
    }

    #[test]
    fn the_summary_counts_each_level_and_re_counts_at_lower_thresholds() {
        // Sunlit: two confident and right (one of them with a rival at Λ = 5e-4), one confident and wrong (rival at
        // 2e-3), one not confident and wrong. Shadow: one confident and right.
        let runs = [
            run(true, 0.5, true, 0.0),
            run(true, 1.0, true, 5e-4),
            run(true, 30.0, true, 2e-3),
            run(true, 40.0, false, 0.5),
            run(false, 0.2, true, 0.0),
        ];
        let csv = summary_csv(&runs, &[0.01], 1e-2);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 3, "{csv}");
        let header: Vec<&str> = lines[0].split(',').collect();
        let field = |row: usize, name: &str| -> String {
            let i = header
                .iter()
                .position(|h| *h == name)
                .unwrap_or_else(|| panic!("no column {name}"));
            lines[row].split(',').nth(i).unwrap_or_default().to_string()
        };
        assert_eq!(field(1, "regime"), "sunlit");
        assert_eq!(field(1, "runs"), "4");
        assert_eq!(field(1, "confident"), "3");
        assert_eq!(field(1, "confident_wrong"), "1");
        assert_eq!(field(1, "confident_wrong_rate"), "0.250000");
        assert_eq!(field(1, "upper95_over_runs"), format!("{:.6}", upper95(1, 4)));
        assert_eq!(field(1, "upper95_over_confident"), format!("{:.6}", upper95(1, 3)));
        assert_eq!(field(1, "not_confident_rate"), "0.250000");
        assert_eq!(field(1, "wrong_results"), "2");
        // Pitch errors 0.5, 1 and 30 σ over the confident runs; 0.5 and 1 σ without the confident-wrong one.
        assert_eq!(
            field(1, "eff_pitch"),
            format!("{:.4}", ((0.25 + 1.0 + 900.0) / 3.0_f64).sqrt())
        );
        assert_eq!(
            field(1, "eff_pitch_excl_wrong"),
            format!("{:.4}", ((0.25 + 1.0) / 2.0_f64).sqrt())
        );
        assert_eq!(field(1, "eff_yaw"), "0.0000");
        // At Λ_min = 3e-3 the wrong run's rival (2e-3) stays implausible; at 1e-3 it is plausible.
        assert_eq!(field(1, "cw_lr_3e-3"), "1");
        assert_eq!(field(1, "cw_lr_1e-3"), "0");
        assert_eq!(field(1, "cw_lr_1e-4"), "0");
        // At 1e-3 the confident run with a rival at 2e-3 loses its mark (5e-4 stays below): 2 of 4 not confident.
        assert_eq!(field(1, "not_confident_lr_1e-3"), "0.500000");
        assert_eq!(field(2, "regime"), "shadow");
        assert_eq!(field(2, "confident_wrong"), "0");
        // Columns for thresholds at or above the campaign's are not written.
        let at_1e3 = summary_csv(&runs, &[0.01], 1e-3);
        assert!(at_1e3
            .lines()
            .next()
            .is_some_and(|h| h.ends_with("wrong_results,cw_lr_1e-4,not_confident_lr_1e-4")));
    }

    #[test]
    fn the_binomial_upper_bound_matches_an_independent_implementation() {
        // scipy.stats.beta.ppf(0.95, k + 1, n − k) (scipy 1.17.1), the exact one-sided Clopper–Pearson bound. The
        // bisection runs to f64 resolution; 1e-9 relative allows for the CDF's summed rounding.
        for (k, n, want) in [
            (0, 3196, 0.000_936_898_843_950_767_5),
            (1, 3196, 0.001_483_443_958_380_751),
            (2, 3196, 0.001_968_574_411_964_906),
            (1, 3155, 0.001_502_710_239_923_695_7),
            (3, 12784, 0.000_606_399_801_134_593_8),
            (5, 100, 0.102_253_377_643_274_5),
            (0, 1, 0.95),
        ] {
            let got = upper95(k, n);
            assert!((got - want).abs() <= 1e-9 * want, "{k} of {n}: {got} against {want}");
        }
        assert!(upper95(0, 0).is_nan());
        assert_eq!(upper95(4, 4), 1.0);
    }
}
