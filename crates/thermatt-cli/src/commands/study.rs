//! `thermatt study KIND FILE`: the stability studies of §3.2 (SPEC §7) on one reference case.
//!
//! | kind | what is wrong | levels |
//! |---|---|---|
//! | `flux-noise` | every measured flux q (1 + δq N(0, 1)) (4.4) | δq = 0, 0.5, 1, 2, 3, 5, 7, 10 % |
//! | `optics` | the solver's A_S or ε is biased, A_S* = A_S (1 + b) (4.10–4.11) | b = ±5, ±10, ±15 % |
//! | `model` | one measured component scaled, q_S, q_R or q_e × (1 + k) (4.6–4.8) | k = ±5, ±10, ±15 % |
//! | `orbit` | the solver's u, Ω or i off by δ (4.12–4.14), without and with 5 % flux noise | δ = 0, 0.05, 0.1, 0.15° |
//! | `disturbance` | 1, 2 or 3 adjacent sensors' fluxes × (1 + d) (shadowing d < 0, reflection d > 0) | d = ±10, ±20, ±30 % |
//!
//! Noisy settings (flux-noise, the noisy orbit rows) are repeated over `--draws` seeded noise draws (draw d uses
//! the same standard normal per sensor at every level: common random numbers); the other
//! settings are deterministic and run once. Each determination is the restart solver with `--restarts` random
//! starts, and also one descent from the truth (the *true basin*), which separates the accuracy of the method from
//! the choice of basin. Output: `OUT/<case>-<kind>.{csv,md,svg,png}`, and the Markdown table on stdout.
//!
//! "Adjacent" sensors for `disturbance` are chosen as the most illuminated sensor, then the next most illuminated
//! that is not opposite (antiparallel) to those already chosen: the faces a nearby object would shade or lit.

use super::CommandError;
use crate::accuracy::{cell, determine, noisy, quantile, stream, true_basin, write_text, Case, ScaledPlates};
use crate::plot::{write_figure, Figure, Panel, Series};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use thermatt::attitude::{FluxModel, PlateModel};

/// Which study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum StudyKind {
    /// Flux-recovery error on all sensors (§3.2.1, (4.4)).
    FluxNoise,
    /// Biased A_S or ε in the solver's model (§3.2.2.1).
    Optics,
    /// One flux component (q_S, q_R, q_e) scaled (§3.2.2.2).
    Model,
    /// Orbit errors δu, δΩ, δi, with and without 5 % flux noise (§3.2.2.4).
    Orbit,
    /// 1, 2 or 3 adjacent sensors disturbed (§3.2.2.3).
    Disturbance,
}

impl StudyKind {
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            StudyKind::FluxNoise => "flux-noise",
            StudyKind::Optics => "optics",
            StudyKind::Model => "model",
            StudyKind::Orbit => "orbit",
            StudyKind::Disturbance => "disturbance",
        }
    }

    /// All kinds.
    pub const ALL: [StudyKind; 5] = [
        StudyKind::FluxNoise,
        StudyKind::Optics,
        StudyKind::Model,
        StudyKind::Orbit,
        StudyKind::Disturbance,
    ];

    fn x_label(self) -> &'static str {
        match self {
            StudyKind::FluxNoise => "flux error δq (%, 1σ)",
            StudyKind::Optics => "bias of the solver's coefficient (%)",
            StudyKind::Model => "error of the flux component (%)",
            StudyKind::Orbit => "orbit element error (deg)",
            StudyKind::Disturbance => "disturbance of the sensors' flux (%)",
        }
    }
}

/// Arguments of `thermatt study`.
#[derive(Debug, Clone, clap::Args)]
pub struct StudyArgs {
    /// The study.
    #[arg(value_enum)]
    pub kind: StudyKind,
    /// Scenario TOML with `[attitude]` (the truth), e.g. fixtures/dissertation/case-1-1.toml.
    pub file: PathBuf,
    /// Output folder for the CSV, Markdown and figures.
    #[arg(long, default_value = "docs/figures/accuracy")]
    pub out: PathBuf,
    /// Noise draws per noisy setting.
    #[arg(long, default_value_t = 20)]
    pub draws: usize,
    /// Random restarts per determination (the dissertation uses 1000).
    #[arg(long, default_value_t = 1000)]
    pub restarts: usize,
    /// Seed of the noise and restart streams.
    #[arg(long, default_value_t = 2026)]
    pub seed: u64,
    /// A reduced configuration for smoke tests: 2 draws, 10 restarts.
    #[arg(long)]
    pub small: bool,
    /// Write the CSV and Markdown only, no figure.
    #[arg(long)]
    pub no_plot: bool,
}

/// One setting of a study, summarised over its draws.
#[derive(Debug, Clone, Serialize)]
pub struct StudyRow {
    /// The group, e.g. `A_S`, `q_R`, `δu, 5 % noise`, `2 sensors (+X, +Y)`.
    pub group: String,
    /// The level, in `unit`.
    pub level: f64,
    /// `%` or `deg`.
    pub unit: &'static str,
    /// Determinations run.
    pub draws: usize,
    /// Median |δϑ| of the restart solution (deg).
    pub pitch_deg: f64,
    /// Median |δψ| (deg); `None` when yaw is not determined (shadow).
    pub yaw_deg: Option<f64>,
    /// Median |δγ| (deg).
    pub roll_deg: f64,
    /// Median rotation error (deg; body-nadir angle in shadow).
    pub rotation_p50_deg: f64,
    /// Largest rotation error (deg).
    pub rotation_max_deg: f64,
    /// Determinations more than 20° off (a wrong basin).
    pub wrong_basin: usize,
    /// Determinations flagged ambiguous.
    pub ambiguous: usize,
    /// Median rotation error of the descent from the truth (deg).
    pub true_basin_p50_deg: f64,
    /// Largest rotation error of the descent from the truth (deg).
    pub true_basin_max_deg: f64,
}

/// A study's result.
#[derive(Debug, Clone, Serialize)]
pub struct StudyReport {
    /// The case.
    pub case: String,
    /// The kind.
    pub kind: StudyKind,
    /// Noise draws per noisy setting.
    pub draws: usize,
    /// Restarts per determination.
    pub restarts: usize,
    /// Seed.
    pub seed: u64,
    /// Whether the epoch is in shadow (yaw held).
    pub in_shadow: bool,
    /// The rows.
    pub rows: Vec<StudyRow>,
}

/// A wrong basin: more than this rotation error (deg).
pub const WRONG_BASIN_DEG: f64 = 20.0;

struct Runner<'a> {
    case: &'a Case,
    draws: usize,
    restarts: usize,
    seed: u64,
    rows: Vec<StudyRow>,
}

impl Runner<'_> {
    /// Runs one setting: `draws` determinations over `model` of the fluxes `make(draw_rng)`.
    #[allow(clippy::too_many_arguments)]
    fn setting<M: FluxModel<f64>>(
        &mut self,
        path: [u64; 2],
        group: &str,
        level: f64,
        unit: &'static str,
        noisy_setting: bool,
        model: &M,
        make: impl Fn(&mut rand_xoshiro::Xoshiro256PlusPlus) -> Vec<f64>,
    ) -> Result<(), CommandError> {
        let draws = if noisy_setting { self.draws.max(1) } else { 1 };
        let (mut p, mut y, mut r, mut rot, mut local) = (vec![], vec![], vec![], vec![], vec![]);
        let (mut wrong, mut amb) = (0usize, 0usize);
        let mut yaw_determined = true;
        for d in 0..draws as u64 {
            // Common random numbers: draw d uses the same N(0, 1) per sensor at every level and in every group,
            // so that a curve against the level shows the level's effect, not a new noise realisation.
            let mut noise = stream(self.seed, &[d, 0]);
            let measured = make(&mut noise);
            let mut rng = stream(self.seed, &[path[0], path[1], d, 1]);
            let (out, _) = determine(model, &measured, &self.case.truth, self.restarts, &mut rng)?;
            let tb = true_basin(model, &measured, &self.case.truth)?;
            p.push(out.errors.pitch_deg);
            y.push(out.errors.yaw_deg.unwrap_or(f64::NAN));
            r.push(out.errors.roll_deg);
            rot.push(out.errors.rotation_deg);
            local.push(tb.errors.rotation_deg);
            yaw_determined &= out.yaw_determined;
            wrong += usize::from(out.errors.rotation_deg > WRONG_BASIN_DEG);
            amb += usize::from(out.ambiguous);
        }
        self.rows.push(StudyRow {
            group: group.to_string(),
            level,
            unit,
            draws,
            pitch_deg: quantile(&p, 0.5),
            yaw_deg: yaw_determined.then(|| quantile(&y, 0.5)),
            roll_deg: quantile(&r, 0.5),
            rotation_p50_deg: quantile(&rot, 0.5),
            rotation_max_deg: quantile(&rot, 1.0),
            wrong_basin: wrong,
            ambiguous: amb,
            true_basin_p50_deg: quantile(&local, 0.5),
            true_basin_max_deg: quantile(&local, 1.0),
        });
        Ok(())
    }
}

/// The flux-noise levels (%, 1σ).
pub const FLUX_NOISE_PERCENT: [f64; 8] = [0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0];
/// The optics and model error levels (%).
pub const BIAS_PERCENT: [f64; 6] = [-15.0, -10.0, -5.0, 5.0, 10.0, 15.0];
/// The orbit error levels (deg).
pub const ORBIT_DEG: [f64; 4] = [0.0, 0.05, 0.1, 0.15];
/// The flux noise of the noisy orbit rows (%, 1σ).
pub const ORBIT_NOISE_PERCENT: f64 = 5.0;
/// The disturbance levels (%).
pub const DISTURBANCE_PERCENT: [f64; 6] = [-30.0, -20.0, -10.0, 10.0, 20.0, 30.0];

/// The most illuminated sensor, then the next most illuminated not opposite to any already chosen, `count` in all.
pub fn adjacent_sensors(case: &Case, count: usize) -> Vec<usize> {
    let q = case.fluxes();
    let mut order: Vec<usize> = (0..q.len()).collect();
    order.sort_by(|&a, &b| q[b].total_cmp(&q[a]));
    let mut chosen: Vec<usize> = Vec::new();
    for i in order {
        if chosen.len() >= count {
            break;
        }
        let ni = case.plates[i].normal_body();
        if chosen.iter().all(|&j| case.plates[j].normal_body().dot(&ni) > -0.99) {
            chosen.push(i);
        }
    }
    chosen
}

/// Runs a study on a case.
pub fn run_study(
    case: &Case,
    kind: StudyKind,
    draws: usize,
    restarts: usize,
    seed: u64,
) -> Result<StudyReport, CommandError> {
    let mut run = Runner {
        case,
        draws,
        restarts,
        seed,
        rows: Vec::new(),
    };
    let q = case.fluxes();
    let nominal = PlateModel::new(&case.ctx, &case.plates);
    match kind {
        StudyKind::FluxNoise => {
            for (li, &lvl) in FLUX_NOISE_PERCENT.iter().enumerate() {
                run.setting([0, li as u64], "δq", lvl, "%", lvl > 0.0, &nominal, |rng| {
                    noisy(&q, lvl / 100.0, rng)
                })?;
            }
        }
        StudyKind::Optics => {
            for (gi, group) in ["A_S", "ε"].into_iter().enumerate() {
                for (li, &b) in BIAS_PERCENT.iter().enumerate() {
                    let f = 1.0 + b / 100.0;
                    let scaled = if gi == 0 {
                        ScaledPlates::new(&case.plates, f, 1.0)?
                    } else {
                        ScaledPlates::new(&case.plates, 1.0, f)?
                    };
                    let model = scaled.model(&case.ctx);
                    run.setting([gi as u64, li as u64], group, b, "%", false, &model, |_| q.clone())?;
                }
            }
        }
        StudyKind::Model => {
            for (gi, group) in ["q_S", "q_R", "q_e"].into_iter().enumerate() {
                for (li, &k) in BIAS_PERCENT.iter().enumerate() {
                    let f = 1.0 + k / 100.0;
                    let scale = |c: usize| if c == gi { f } else { 1.0 };
                    let measured: Vec<f64> = case
                        .samples
                        .iter()
                        .zip(&case.plates)
                        .map(|(s, p)| {
                            // q_Σ = A_S (q_S + q_R) + ε q_e (3.1), one component scaled (4.6–4.8).
                            p.absorptivity() * (s.direct_w_m2 * scale(0) + s.albedo_w_m2 * scale(1))
                                + p.emissivity() * s.planet_ir_w_m2 * scale(2)
                        })
                        .collect();
                    run.setting([gi as u64, li as u64], group, k, "%", false, &nominal, |_| {
                        measured.clone()
                    })?;
                }
            }
        }
        StudyKind::Orbit => {
            let groups = [("δu", 0usize), ("δΩ", 1), ("δi", 2)];
            for (ni, noise) in [0.0, ORBIT_NOISE_PERCENT].into_iter().enumerate() {
                for &(name, element) in &groups {
                    let group = if noise > 0.0 {
                        format!("{name}, {noise} % noise")
                    } else {
                        name.to_string()
                    };
                    for (li, &delta) in ORBIT_DEG.iter().enumerate() {
                        let mut s = case.scenario.clone();
                        let slot = match element {
                            0 => &mut s.orbit.arg_latitude_deg,
                            1 => &mut s.orbit.raan_deg,
                            _ => &mut s.orbit.inclination_deg,
                        };
                        let Some(v) = slot.as_mut() else {
                            return Err(CommandError(format!(
                                "the orbit study needs Keplerian elements with arg_latitude_deg, raan_deg and inclination_deg in {}",
                                case.name
                            )));
                        };
                        *v += delta;
                        let epoch = s.resolve_epoch()?;
                        let ctx = epoch.flux_context::<f64>(thermatt::flux::AlbedoModel::Dissertation)?;
                        let model = PlateModel::new(&ctx, &case.plates);
                        let path = [(ni * 3 + element) as u64, li as u64];
                        run.setting(path, &group, delta, "deg", noise > 0.0, &model, |rng| {
                            noisy(&q, noise / 100.0, rng)
                        })?;
                    }
                }
            }
        }
        StudyKind::Disturbance => {
            for count in 1..=3usize {
                let chosen = adjacent_sensors(case, count);
                let labels: Vec<&str> = chosen
                    .iter()
                    .filter_map(|&i| case.names.get(i).map(String::as_str))
                    .collect();
                let group = format!(
                    "{count} sensor{} ({})",
                    if count > 1 { "s" } else { "" },
                    labels.join(", ")
                );
                for (li, &d) in DISTURBANCE_PERCENT.iter().enumerate() {
                    let measured: Vec<f64> = q
                        .iter()
                        .enumerate()
                        .map(|(i, &v)| if chosen.contains(&i) { v * (1.0 + d / 100.0) } else { v })
                        .collect();
                    run.setting([count as u64, li as u64], &group, d, "%", false, &nominal, |_| {
                        measured.clone()
                    })?;
                }
            }
        }
    }
    Ok(StudyReport {
        case: case.name.clone(),
        kind,
        draws: draws.max(1),
        restarts,
        seed,
        in_shadow: case.in_shadow(),
        rows: run.rows,
    })
}

/// The CSV text of a report.
pub fn csv(r: &StudyReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# thermatt study {} on case {}: {} draws per noisy setting, {} restarts, seed {}; errors in degrees",
        r.kind.name(),
        r.case,
        r.draws,
        r.restarts,
        r.seed
    );
    let _ = writeln!(s, "group,level,unit,draws,pitch_deg,yaw_deg,roll_deg,rotation_p50_deg,rotation_max_deg,wrong_basin,ambiguous,true_basin_p50_deg,true_basin_max_deg");
    for w in &r.rows {
        let _ = writeln!(
            s,
            "\"{}\",{},{},{},{},{},{},{},{},{},{},{},{}",
            w.group,
            w.level,
            w.unit,
            w.draws,
            w.pitch_deg,
            w.yaw_deg.map_or(String::new(), |v| v.to_string()),
            w.roll_deg,
            w.rotation_p50_deg,
            w.rotation_max_deg,
            w.wrong_basin,
            w.ambiguous,
            w.true_basin_p50_deg,
            w.true_basin_max_deg
        );
    }
    s
}

/// The Markdown table of a report.
pub fn markdown(r: &StudyReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Case {}, study `{}`: {} draw(s) per noisy setting, {} restarts, seed {}.{}",
        r.case,
        r.kind.name(),
        r.draws,
        r.restarts,
        r.seed,
        if r.in_shadow {
            " In shadow: yaw is held at 0 and not determined (—); the rotation columns are the body-nadir angle error."
        } else {
            ""
        }
    );
    let _ = writeln!(s);
    let _ = writeln!(s, "| group | level | draws | δϑ ° | δψ ° | δγ ° | rotation ° p50 | rotation ° max | wrong basin | ambiguous | true basin ° p50 | true basin ° max |");
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for w in &r.rows {
        let lvl = if w.unit == "%" {
            format!("{:+} %", w.level)
        } else {
            format!("{}°", w.level)
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            w.group,
            lvl,
            w.draws,
            cell(Some(w.pitch_deg), 3),
            w.yaw_deg
                .map_or_else(|| "not determined".to_string(), |v| cell(Some(v), 3)),
            cell(Some(w.roll_deg), 3),
            cell(Some(w.rotation_p50_deg), 3),
            cell(Some(w.rotation_max_deg), 3),
            w.wrong_basin,
            w.ambiguous,
            cell(Some(w.true_basin_p50_deg), 3),
            cell(Some(w.true_basin_max_deg), 3),
        );
    }
    s
}

/// The figure of a report: one panel per group, median per-angle errors and the true-basin rotation error
/// against the level.
pub fn figure(r: &StudyReport) -> Figure {
    let mut groups: Vec<&str> = Vec::new();
    for w in &r.rows {
        if !groups.contains(&w.group.as_str()) {
            groups.push(&w.group);
        }
    }
    let panels: Vec<Panel> = groups
        .iter()
        .map(|&g| {
            let rows: Vec<&StudyRow> = r.rows.iter().filter(|w| w.group == g).collect();
            let pts = |f: &dyn Fn(&StudyRow) -> f64| rows.iter().map(|w| (w.level, f(w))).collect::<Vec<_>>();
            let mut series = vec![Series::new("δϑ pitch", pts(&|w| w.pitch_deg), 0)];
            if rows.iter().all(|w| w.yaw_deg.is_some()) {
                series.push(Series::new("δψ yaw", pts(&|w| w.yaw_deg.unwrap_or(f64::NAN)), 1));
            }
            series.push(Series::new("δγ roll", pts(&|w| w.roll_deg), 2));
            series.push(Series::line("rotation, true basin", pts(&|w| w.true_basin_p50_deg), 7));
            Panel {
                title: g.to_string(),
                x_label: r.kind.x_label().to_string(),
                y_label: "angle error (deg)".to_string(),
                series,
                log_y: false,
                log_x: false,
            }
        })
        .collect();
    let columns = panels.len().min(3);
    let rows = panels.len().div_ceil(columns.max(1));
    Figure {
        title: format!(
            "Case {} — {} study ({}, {} restarts)",
            r.case,
            r.kind.name(),
            match r.rows.iter().map(|w| w.draws).max().unwrap_or(1) {
                1 => "one noise-free determination per level".to_string(),
                n => format!("median over {n} noise draws"),
            },
            r.restarts
        ),
        size: ((460 * columns.max(1) as u32).max(760), 60 + 380 * rows as u32),
        panels,
        columns,
    }
}

/// Writes the CSV, Markdown and (unless `no_plot`) the figure; returns the paths written.
pub fn write_outputs(r: &StudyReport, out: &Path, stem: &str, no_plot: bool) -> Result<Vec<PathBuf>, CommandError> {
    let base = out.join(format!("{stem}-{}", r.kind.name()));
    let mut written = Vec::new();
    let csv_path = base.with_extension("csv");
    write_text(&csv_path, &csv(r))?;
    written.push(csv_path);
    let md_path = base.with_extension("md");
    write_text(&md_path, &markdown(r))?;
    written.push(md_path);
    if !no_plot {
        written.extend(write_figure(&base, &figure(r)).map_err(CommandError)?);
    }
    Ok(written)
}

/// The effective (draws, restarts) of the arguments.
pub fn sizes(args: &StudyArgs) -> (usize, usize) {
    if args.small {
        (2, 10)
    } else {
        (args.draws.max(1), args.restarts)
    }
}

/// Runs the command.
pub fn run(args: &StudyArgs) -> Result<(), CommandError> {
    let case = Case::load(&args.file)?;
    let (draws, restarts) = sizes(args);
    if restarts == 0 {
        return Err(CommandError("--restarts must be at least 1".into()));
    }
    let report = run_study(&case, args.kind, draws, restarts, args.seed)?;
    let written = write_outputs(&report, &args.out, &case.stem(), args.no_plot)?;
    print!("{}", markdown(&report));
    for p in written {
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}
