//! `thermatt run PASS.toml [--data DIR] [--output DIR] [--json]`: the estimator over a pass.
//!
//! Input: the pass file (orbit, sensors, noise, estimator settings and the true attitude profile) and either the
//! temperatures of `--data DIR/temperatures.csv` (from `simulate-pass` or recorded, °C, `time_s` + one column
//! per sensor) or, without `--data`, a fresh in-memory simulation of the pass. Output: a per-epoch CSV of
//! estimates, flags and errors against the truth, and a summary (text, or one JSON object with `--json`).

use super::simulate_pass::{simulate, PassFile, Truth};
use super::{print_json, CommandError};
use crate::csv::Table;
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;
use thermatt::estimator::{Estimate, Estimator, EstimatorConfig, EstimatorError, StartKind};
use thermatt::ihcp::{BeckConfig, Sample};
use thermatt::nalgebra::Vector3;
use thermatt::sensor::material::ZERO_CELSIUS_K;

/// Arguments of `thermatt run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// Pass TOML file.
    pub pass: PathBuf,
    /// Directory with `temperatures.csv` (°C); without it the pass is simulated in memory.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Output directory (created) for `estimates.csv` and `summary.json`.
    #[arg(long)]
    pub output: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// The run summary (also the JSON schema).
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// Pass name.
    pub pass: String,
    /// Estimates attempted after the inverse solvers' warm-up.
    pub epochs: usize,
    /// Estimates that returned an error after warm-up (e.g. not enough sensors).
    pub failed_epochs: usize,
    /// Estimates attempted while every channel was still warming up (not counted in `epochs`).
    pub warmup_epochs: usize,
    /// Sunlit estimates.
    pub sunlit_epochs: usize,
    /// Shadow estimates.
    pub shadow_epochs: usize,
    /// Median rotation error over sunlit estimates (deg).
    pub sunlit_p50_deg: f64,
    /// 95th percentile (deg).
    pub sunlit_p95_deg: f64,
    /// Maximum (deg).
    pub sunlit_max_deg: f64,
    /// 95th percentile of the sunlit error, leaving out estimates within `transition_window_s` of a shadow
    /// boundary (the flux step is smeared over the inverse solver's window there).
    pub sunlit_p95_away_from_transitions_deg: f64,
    /// The window used above (s).
    pub transition_window_s: f64,
    /// 95th percentile of the pitch/roll error in shadow, as the angle between estimated and true body-frame
    /// nadir (deg); yaw is not determined there.
    pub shadow_pitch_roll_p95_deg: f64,
    /// Sum over estimates of the channels excluded for a fault.
    pub excluded_sensor_epochs: usize,
    /// Sum over estimates of all excluded channels (faults, warm-up, alignment).
    pub excluded_any_sensor_epochs: usize,
    /// Estimates flagged ambiguous.
    pub ambiguous_epochs: usize,
    /// Warm-started estimates.
    pub warm_epochs: usize,
    /// Cold estimates.
    pub cold_epochs: usize,
    /// Mean model evaluations per warm estimate.
    pub mean_warm_evaluations: f64,
    /// Mean model evaluations per cold estimate.
    pub mean_cold_evaluations: f64,
    /// Noise σ of the readings (°C).
    pub noise_sigma_c: f64,
}

fn err(m: impl Into<String>) -> CommandError {
    CommandError(m.into())
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let i = ((p / 100.0) * (v.len() - 1) as f64).round() as usize;
    v[i.min(v.len() - 1)]
}

fn nadir_error_deg(e: &Estimate<f64>, t: &thermatt::frames::Attitude<f64>) -> f64 {
    let r = Vector3::new(0.0, 1.0, 0.0);
    let a = e.dcm_orbital_to_body * r;
    let b = t.matrix_a() * r;
    a.dot(&b).clamp(-1.0, 1.0).acos().to_degrees()
}

/// One estimate, for the plot.
#[derive(Debug, Clone, Copy)]
pub struct EpochRecord {
    /// Estimate time (s).
    pub t_s: f64,
    /// Rotation error (deg), when the estimate succeeded.
    pub error_deg: Option<f64>,
    /// Pitch/roll (nadir) error (deg).
    pub pitch_roll_error_deg: Option<f64>,
    /// In shadow.
    pub in_shadow: bool,
    /// Ambiguous.
    pub ambiguous: bool,
    /// Channels excluded for a fault.
    pub faulted: usize,
    /// The estimate failed (after warm-up).
    pub failed: bool,
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The per-epoch CSV.
    pub csv: String,
    /// The summary.
    pub summary: RunSummary,
    /// Per-epoch records for the plot.
    pub records: Vec<EpochRecord>,
}

/// Runs the estimator; returns the per-epoch CSV text and the summary.
pub fn run_pass(pass: &PassFile, data: Option<&std::path::Path>) -> Result<(String, RunSummary), CommandError> {
    let out = run_pass_with_progress(pass, data, &mut |_, _, _| {})?;
    Ok((out.csv, out.summary))
}

/// As [`run_pass`], with the per-epoch records and a progress callback `(stage, done, total)`.
pub fn run_pass_with_progress(
    pass: &PassFile,
    data: Option<&std::path::Path>,
    progress: &mut dyn FnMut(&'static str, usize, usize),
) -> Result<RunOutput, CommandError> {
    let names: Vec<String> = pass.layout()?.into_iter().map(|(n, _)| n).collect();
    let (times, temps): (Vec<f64>, Vec<Vec<f64>>) = match data {
        Some(dir) => {
            let p = dir.join("temperatures.csv");
            let text = std::fs::read_to_string(&p).map_err(|e| err(format!("{}: {e}", p.display())))?;
            let t = Table::parse(&text).map_err(err)?;
            let times = t.values("time_s").map_err(err)?;
            let cols: Vec<Vec<f64>> = names
                .iter()
                .map(|n| t.values(n))
                .collect::<Result<_, _>>()
                .map_err(err)?;
            let temps = (0..times.len())
                .map(|i| cols.iter().map(|c| c[i] + ZERO_CELSIUS_K).collect())
                .collect();
            (times, temps)
        }
        None => {
            let rows = simulate(pass, &mut |k, n| progress("simulating", k, n))?;
            (
                rows.iter().map(|r| r.t_s).collect(),
                rows.into_iter().map(|r| r.temps_k).collect(),
            )
        }
    };
    run_pass_on_temperatures(pass, &times, &temps, progress)
}

/// As [`run_pass_with_progress`], on temperatures already in memory: `times[k]` (s) and `temps_k[k]` (K, one
/// reading per sensor in layout order). Tests inject sensor faults into simulated traces this way.
pub fn run_pass_on_temperatures(
    pass: &PassFile,
    times: &[f64],
    temps: &[Vec<f64>],
    progress: &mut dyn FnMut(&'static str, usize, usize),
) -> Result<RunOutput, CommandError> {
    let names: Vec<String> = pass.layout()?.into_iter().map(|(n, _)| n).collect();
    let truth = Truth::new(pass)?;
    let spec = pass.spec()?;
    let es = &pass.estimator;
    let dt = pass.sample_interval_s;
    let mut cfg = EstimatorConfig::<f64>::for_interval(dt, es.future_steps);
    cfg.warm_restarts = es.warm_restarts;
    cfg.cold_restarts = es.cold_restarts;
    let mut est = Estimator::new(pass.provider()?, cfg, Xoshiro256PlusPlus::seed_from_u64(es.seed));
    let mut beck = BeckConfig::new(&spec, dt, pass.noise.sigma_c, es.future_steps);
    beck.quantum_k = pass.noise.quantum_c;
    for (_, n) in pass.layout()? {
        est.add_channel(&spec, n, beck).map_err(|e| err(e.to_string()))?;
    }
    let every = ((es.estimate_every_s / dt).round() as usize).max(1);

    let mut csv = String::new();
    let _ = writeln!(
        csv,
        "time_s,data_age_s,pitch_deg,yaw_deg,roll_deg,q_w,q_x,q_y,q_z,cost_w2_m4,used,excluded,in_shadow,\
         yaw_determined,ambiguous,candidates,stop,start,evaluations,true_pitch_deg,true_yaw_deg,true_roll_deg,\
         error_deg,pitch_roll_error_deg,error"
    );
    let mut outcomes: Vec<(f64, Result<Estimate<f64>, EstimatorError>)> = Vec::new();
    let total = times.len();
    for (k, (&t, row)) in times.iter().zip(temps).enumerate() {
        progress("estimating", k, total);
        for (m, &y) in row.iter().enumerate() {
            est.push(m, Sample::new(t, y)).map_err(|e| err(e.to_string()))?;
        }
        if k % every == 0 && k > 0 {
            match est.aligned_time() {
                Some(ta) => outcomes.push((ta, est.estimate(ta))),
                None => continue,
            }
        }
    }

    // Shadow boundaries, for the transition-free statistic.
    let window = 2.0 * (es.future_steps as f64 + 1.0) * dt;
    let shadow_at = |t: f64| -> bool {
        pass.provider()
            .ok()
            .and_then(|p| p.geometry(t).ok())
            .is_some_and(|g| g.in_shadow)
    };
    let (mut sunlit, mut sunlit_far, mut shadow) = (Vec::new(), Vec::new(), Vec::new());
    let mut s = RunSummary {
        pass: pass.name.clone().unwrap_or_default(),
        epochs: 0,
        failed_epochs: 0,
        warmup_epochs: 0,
        sunlit_epochs: 0,
        shadow_epochs: 0,
        sunlit_p50_deg: f64::NAN,
        sunlit_p95_deg: f64::NAN,
        sunlit_max_deg: f64::NAN,
        sunlit_p95_away_from_transitions_deg: f64::NAN,
        transition_window_s: window,
        shadow_pitch_roll_p95_deg: f64::NAN,
        excluded_sensor_epochs: 0,
        excluded_any_sensor_epochs: 0,
        ambiguous_epochs: 0,
        warm_epochs: 0,
        cold_epochs: 0,
        mean_warm_evaluations: 0.0,
        mean_cold_evaluations: 0.0,
        noise_sigma_c: pass.noise.sigma_c,
    };
    let (mut warm_ev, mut cold_ev) = (0usize, 0usize);
    let mut records = Vec::with_capacity(outcomes.len());
    for (t, o) in &outcomes {
        let tr = truth.at(*t)?;
        let [tp, ty, trr] = tr.to_degrees();
        let warming = matches!(o, Err(EstimatorError::NotEnoughSensors { usable: 0, exclusions, .. })
            if exclusions.iter().flatten().all(|x| *x == thermatt::estimator::Exclusion::Warmup));
        if warming {
            s.warmup_epochs += 1;
        } else {
            s.epochs += 1;
        }
        match o {
            Err(e) => {
                s.failed_epochs += usize::from(!warming);
                records.push(EpochRecord {
                    t_s: *t,
                    error_deg: None,
                    pitch_roll_error_deg: None,
                    in_shadow: shadow_at(*t),
                    ambiguous: false,
                    faulted: 0,
                    failed: !warming,
                });
                let _ = writeln!(csv, "{t},,,,,,,,,,,,,,,,,,,{tp:.4},{ty:.4},{trr:.4},,,\"{e}\"");
            }
            Ok(e) => {
                let err_deg = e.attitude.rotation_angle_to(&tr).to_degrees();
                let pr_deg = nadir_error_deg(e, &tr);
                records.push(EpochRecord {
                    t_s: *t,
                    error_deg: Some(err_deg),
                    pitch_roll_error_deg: Some(pr_deg),
                    in_shadow: e.in_shadow,
                    ambiguous: e.ambiguous,
                    faulted: e.faulted().count(),
                    failed: false,
                });
                if e.in_shadow {
                    s.shadow_epochs += 1;
                    shadow.push(pr_deg);
                } else {
                    s.sunlit_epochs += 1;
                    sunlit.push(err_deg);
                    let near = [-window, window].iter().any(|d| shadow_at(t + d));
                    if !near {
                        sunlit_far.push(err_deg);
                    }
                }
                s.excluded_sensor_epochs += e.faulted().count();
                s.excluded_any_sensor_epochs += e.exclusions.iter().take(e.channels).flatten().count();
                s.ambiguous_epochs += usize::from(e.ambiguous);
                match e.start {
                    StartKind::Warm => {
                        s.warm_epochs += 1;
                        warm_ev += e.evaluations;
                    }
                    StartKind::Cold => {
                        s.cold_epochs += 1;
                        cold_ev += e.evaluations;
                    }
                }
                let [p, y, r] = e.attitude.to_degrees();
                let q = e.quaternion;
                let ex: Vec<String> = e
                    .exclusions
                    .iter()
                    .take(e.channels)
                    .enumerate()
                    .filter_map(|(i, x)| x.map(|x| format!("{}:{}", names.get(i).map_or("?", |n| n.as_str()), x)))
                    .collect();
                let _ = writeln!(
                    csv,
                    "{t},{:.3},{p:.4},{y:.4},{r:.4},{:.6},{:.6},{:.6},{:.6},{:.4},{},{},{},{},{},{},{:?},{:?},{},{tp:.4},{ty:.4},{trr:.4},{err_deg:.4},{pr_deg:.4},",
                    e.data_age_s,
                    q.w,
                    q.i,
                    q.j,
                    q.k,
                    e.cost,
                    e.used.count(),
                    ex.join(";"),
                    u8::from(e.in_shadow),
                    u8::from(e.determined[1]),
                    u8::from(e.ambiguous),
                    e.candidate_count,
                    e.stop,
                    e.start,
                    e.evaluations,
                );
            }
        }
    }
    s.sunlit_p50_deg = percentile(&mut sunlit, 50.0);
    s.sunlit_p95_deg = percentile(&mut sunlit, 95.0);
    s.sunlit_max_deg = sunlit.iter().copied().fold(f64::NAN, f64::max);
    s.sunlit_p95_away_from_transitions_deg = percentile(&mut sunlit_far, 95.0);
    s.shadow_pitch_roll_p95_deg = percentile(&mut shadow, 95.0);
    s.mean_warm_evaluations = warm_ev as f64 / s.warm_epochs.max(1) as f64;
    s.mean_cold_evaluations = cold_ev as f64 / s.cold_epochs.max(1) as f64;
    Ok(RunOutput {
        csv,
        summary: s,
        records,
    })
}

/// The error plot as SVG: rotation error (sunlit) and pitch/roll error (shadow) against time on a log scale,
/// shadow arcs shaded, and a flag strip (ambiguous, faulted channels, failed estimates).
pub fn plot_svg(title: &str, records: &[EpochRecord]) -> String {
    let (w, h) = (1000.0, 520.0);
    let (x0, x1, y0, y1) = (70.0, 980.0, 40.0, 400.0);
    let t_max = records.iter().map(|r| r.t_s).fold(1.0f64, f64::max);
    let (lo, hi) = (0.01f64, 180.0f64);
    let xs = |t: f64| x0 + (x1 - x0) * t / t_max;
    let ys = |e: f64| {
        let e = e.clamp(lo, hi);
        y1 - (y1 - y0) * (e.log10() - lo.log10()) / (hi.log10() - lo.log10())
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    let _ = writeln!(s, r#"<text x="{x0}" y="24" font-size="15">{title}</text>"#);
    // Shadow arcs.
    let mut start: Option<f64> = None;
    let close = |s: &mut String, a: f64, b: f64| {
        let _ = writeln!(
            s,
            r##"<rect x="{:.1}" y="{y0}" width="{:.1}" height="{:.1}" fill="#dddddd"/>"##,
            xs(a),
            (xs(b) - xs(a)).max(1.0),
            y1 - y0
        );
    };
    for r in records {
        match (r.in_shadow, start) {
            (true, None) => start = Some(r.t_s),
            (false, Some(a)) => {
                close(&mut s, a, r.t_s);
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(a), Some(last)) = (start, records.last()) {
        close(&mut s, a, last.t_s);
    }
    // Axes and decades.
    for d in [0.01, 0.1, 1.0, 3.0, 10.0, 100.0] {
        let y = ys(d);
        let dash = if d == 3.0 {
            r##" stroke="#c00000" stroke-dasharray="4 3""##
        } else {
            r##" stroke="#bbbbbb""##
        };
        let _ = writeln!(s, r#"<line x1="{x0}" y1="{y:.1}" x2="{x1}" y2="{y:.1}"{dash}/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="end">{d}°</text>"#,
            x0 - 6.0,
            y + 4.0
        );
    }
    let _ = writeln!(
        s,
        r#"<rect x="{x0}" y="{y0}" width="{}" height="{}" fill="none" stroke="black"/>"#,
        x1 - x0,
        y1 - y0
    );
    for k in 0..=10 {
        let t = t_max * k as f64 / 10.0;
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{t:.0}</text>"#,
            xs(t),
            y1 + 16.0
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">time (s)</text>"#,
        (x0 + x1) / 2.0,
        y1 + 32.0
    );
    // Error points.
    for r in records {
        let (e, colour) = if r.in_shadow {
            (r.pitch_roll_error_deg, "#1f77b4")
        } else {
            (r.error_deg, "#d62728")
        };
        if let Some(e) = e {
            let _ = writeln!(
                s,
                r#"<circle cx="{:.1}" cy="{:.1}" r="1.8" fill="{colour}"/>"#,
                xs(r.t_s),
                ys(e)
            );
        }
    }
    // Flag strip.
    let fy = y1 + 50.0;
    for (row, label) in ["ambiguous", "faulted channel", "failed"].iter().enumerate() {
        let y = fy + 18.0 * row as f64;
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="end">{label}</text>"#,
            x0 - 6.0,
            y + 4.0
        );
        for r in records {
            let on = match row {
                0 => r.ambiguous,
                1 => r.faulted > 0,
                _ => r.failed,
            };
            if on {
                let _ = writeln!(
                    s,
                    r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="#444444"/>"##,
                    y - 6.0,
                    y + 6.0,
                    x = xs(r.t_s)
                );
            }
        }
    }
    let _ = writeln!(
        s,
        r##"<text x="{x1}" y="{:.1}" text-anchor="end"><tspan fill="#d62728">● sunlit rotation error</tspan>  <tspan fill="#1f77b4">● shadow pitch/roll error</tspan>  grey: shadow  dashed: 3°</text>"##,
        y0 - 6.0
    );
    s.push_str("</svg>\n");
    s
}

/// `thermatt run`.
pub fn run(args: &RunArgs) -> Result<(), CommandError> {
    let pass = PassFile::load(&args.pass)?;
    let bar = indicatif::ProgressBar::new(0);
    if let Ok(style) = indicatif::ProgressStyle::with_template("{msg:>10} [{bar:40}] {pos}/{len} samples") {
        bar.set_style(style.progress_chars("=> "));
    }
    let mut stage = "";
    let out = run_pass_with_progress(&pass, args.data.as_deref(), &mut |st, k, n| {
        if st != stage {
            stage = st;
            bar.set_message(st);
            bar.set_length(n as u64);
        }
        if k % 50 == 0 || k + 1 >= n {
            bar.set_position(k as u64 + 1);
        }
    })?;
    bar.finish_and_clear();
    let (csv, summary) = (out.csv, out.summary);
    if let Some(dir) = &args.output {
        std::fs::create_dir_all(dir).map_err(|e| err(format!("{}: {e}", dir.display())))?;
        std::fs::write(dir.join("estimates.csv"), csv).map_err(|e| err(e.to_string()))?;
        let title = format!(
            "thermatt run {}: sunlit p95 {:.2}°, shadow pitch/roll p95 {:.2}°",
            summary.pass, summary.sunlit_p95_deg, summary.shadow_pitch_roll_p95_deg
        );
        std::fs::write(dir.join("errors.svg"), plot_svg(&title, &out.records)).map_err(|e| err(e.to_string()))?;
        let j = serde_json::to_string_pretty(&summary).map_err(|e| err(e.to_string()))?;
        std::fs::write(dir.join("summary.json"), j).map_err(|e| err(e.to_string()))?;
    }
    if args.json {
        return print_json(&summary);
    }
    let s = &summary;
    println!(
        "pass {}: {} estimates ({} failed, {} more during warm-up), {} sunlit, {} in shadow",
        s.pass, s.epochs, s.failed_epochs, s.warmup_epochs, s.sunlit_epochs, s.shadow_epochs
    );
    println!(
        "sunlit error: p50 {:.2} deg, p95 {:.2} deg, max {:.2} deg (p95 away from shadow boundaries {:.2} deg)",
        s.sunlit_p50_deg, s.sunlit_p95_deg, s.sunlit_max_deg, s.sunlit_p95_away_from_transitions_deg
    );
    println!(
        "shadow pitch/roll (nadir) error p95 {:.2} deg; yaw not determined in shadow",
        s.shadow_pitch_roll_p95_deg
    );
    println!(
        "excluded sensor-epochs: {} for faults, {} in all; ambiguous epochs {}; warm {} (mean {:.0} evaluations), cold {} (mean {:.0})",
        s.excluded_sensor_epochs, s.excluded_any_sensor_epochs, s.ambiguous_epochs, s.warm_epochs, s.mean_warm_evaluations, s.cold_epochs, s.mean_cold_evaluations
    );
    Ok(())
}
