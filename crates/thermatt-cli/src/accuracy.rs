//! Shared pieces of the accuracy studies (`study`, `montecarlo`, `plot-cost`, `plot-convergence`): a loaded case,
//! seeded Gaussian noise, one determination with its per-angle errors, a descent from the truth, and percentiles.
//!
//! **Errors.** Per angle, |ϑ̂ − ϑ|, |wrap(ψ̂ − ψ)|, |wrap(γ̂ − γ)| in degrees (4.9), after the solver's range
//! reduction. The *rotation error* is the angle of the rotation between the estimated and the true attitude. When
//! yaw is held (shadow) only the body-frame nadir direction is determined, so the rotation error is replaced by
//! the angle between the estimated and the true nadir directions in the body frame (what pitch and roll fix), and
//! the yaw error is `None`: flagged, not reported.

use crate::commands::CommandError;
use crate::scenario::{ResolvedEpoch, Scenario};
use rand_xoshiro::rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::path::Path;
use thermatt::attitude::{descend, solve, DescentConfig, FluxModel, Observability, PlateModel, Problem, RestartConfig};
use thermatt::attitude::{AttitudeError, Solution};
use thermatt::flux::{absorbed, AlbedoModel, EpochContext, FluxSample, Plate};
use thermatt::frames::{wrap_pi, Attitude};
use thermatt::nalgebra::Vector3;

/// Maps any displayable error into a [`CommandError`].
pub fn cmd<E: std::fmt::Display>(e: E) -> CommandError {
    CommandError(e.to_string())
}

/// A standard normal draw (Box–Muller from two uniforms in (0, 1]).
pub fn gaussian(rng: &mut Xoshiro256PlusPlus) -> f64 {
    let u = |r: &mut Xoshiro256PlusPlus| ((r.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
    let (u1, u2) = (u(rng), u(rng));
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// A generator seeded from a base seed and a path of indices (SplitMix-style mixing), so that every run of a study
/// has its own reproducible stream whatever the order of evaluation.
pub fn stream(seed: u64, path: &[u64]) -> Xoshiro256PlusPlus {
    let mut h = seed ^ 0x7468_6572_6d61_7474; // "thermatt"
    for &p in path {
        h = h.wrapping_add(p.wrapping_add(1).wrapping_mul(0x9e37_79b9_7f4a_7c15));
        h = (h ^ (h >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        h = (h ^ (h >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        h ^= h >> 31;
    }
    Xoshiro256PlusPlus::seed_from_u64(h)
}

/// Relative Gaussian noise on fluxes, q (1 + δ N(0, 1)), clamped at 0 (absorbed flux cannot be negative).
pub fn noisy(fluxes: &[f64], rel: f64, rng: &mut Xoshiro256PlusPlus) -> Vec<f64> {
    fluxes
        .iter()
        .map(|&q| (q * (1.0 + rel * gaussian(rng))).max(0.0))
        .collect()
}

/// A reference case loaded for a study: the epoch, the nominal plates, the truth and its fluxes.
#[derive(Debug, Clone)]
pub struct Case {
    /// Its name: `[expected] case`, else the file stem.
    pub name: String,
    /// The scenario (kept so that studies can perturb it).
    pub scenario: Scenario,
    /// The resolved epoch.
    pub epoch: ResolvedEpoch,
    /// The flux context (dissertation albedo model).
    pub ctx: EpochContext<f64>,
    /// The nominal plates.
    pub plates: Vec<Plate<f64>>,
    /// The sensors' labels, in order.
    pub names: Vec<String>,
    /// The true attitude.
    pub truth: Attitude<f64>,
    /// The fluxes at the truth, per sensor.
    pub samples: Vec<FluxSample<f64>>,
}

impl Case {
    /// Loads a scenario with an `[attitude]`.
    pub fn load(path: &Path) -> Result<Case, CommandError> {
        let scenario = Scenario::load(path)?;
        let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("case").to_string();
        Case::from_scenario(scenario, &stem)
    }

    /// Builds a case from a parsed scenario; `fallback_name` is used without `[expected] case`.
    pub fn from_scenario(scenario: Scenario, fallback_name: &str) -> Result<Case, CommandError> {
        let name = scenario
            .expected
            .as_ref()
            .and_then(|t| t.get("case"))
            .and_then(|v| v.as_str())
            .map_or_else(|| fallback_name.to_string(), str::to_string);
        let epoch = scenario.resolve_epoch()?;
        let ctx = epoch.flux_context::<f64>(AlbedoModel::Dissertation)?;
        let named = scenario.plates::<f64>()?;
        let names: Vec<String> = named.iter().map(|p| p.name.clone()).collect();
        let plates: Vec<_> = named.into_iter().map(|p| p.plate).collect();
        let truth = scenario
            .attitude::<f64>()?
            .ok_or_else(|| CommandError("the scenario needs an [attitude] (the truth)".into()))?;
        let mut samples = vec![FluxSample::default(); plates.len()];
        absorbed(&ctx, &plates, &truth, &mut samples).map_err(cmd)?;
        Ok(Case {
            name,
            scenario,
            epoch,
            ctx,
            plates,
            names,
            truth,
            samples,
        })
    }

    /// The absorbed fluxes at the truth (W/m²).
    pub fn fluxes(&self) -> Vec<f64> {
        self.samples.iter().map(|s| s.absorbed_w_m2).collect()
    }

    /// Whether the epoch is in shadow.
    pub fn in_shadow(&self) -> bool {
        self.epoch.geometry.in_shadow
    }

    /// A safe file-name stem, e.g. `case-1.1` → `case-1-1`.
    pub fn stem(&self) -> String {
        let clean: String = self
            .name
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
            .collect();
        format!("case-{clean}")
    }
}

/// A plate model whose coatings are scaled: A_S → a·A_S, ε → e·ε, possibly above 1 (a biased model is not a
/// physical plate). It evaluates plates with coatings divided by s = max(1, a·A_S, e·ε) and multiplies fluxes and
/// Jacobian by s, which is exact because the absorbed flux is linear in (A_S, ε) (3.1).
#[derive(Debug, Clone)]
pub struct ScaledPlates {
    plates: Vec<Plate<f64>>,
    scale: f64,
}

impl ScaledPlates {
    /// Scales the coatings of `plates` by `absorptivity_factor` and `emissivity_factor` (both > 0).
    pub fn new(plates: &[Plate<f64>], absorptivity_factor: f64, emissivity_factor: f64) -> Result<Self, CommandError> {
        if !(absorptivity_factor > 0.0 && emissivity_factor > 0.0) {
            return Err(CommandError(format!(
                "coating factors must be positive (A_S × {absorptivity_factor}, ε × {emissivity_factor})"
            )));
        }
        let scale = plates
            .iter()
            .map(|p| (p.absorptivity() * absorptivity_factor).max(p.emissivity() * emissivity_factor))
            .fold(1.0_f64, f64::max);
        let plates = plates
            .iter()
            .map(|p| {
                Plate::new(
                    p.normal_body(),
                    p.absorptivity() * absorptivity_factor / scale,
                    p.emissivity() * emissivity_factor / scale,
                )
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(cmd)?;
        Ok(ScaledPlates { plates, scale })
    }

    /// The model over an epoch context.
    pub fn model<'a>(&'a self, ctx: &'a EpochContext<f64>) -> ScaledModel<'a> {
        ScaledModel {
            inner: PlateModel::new(ctx, &self.plates),
            scale: self.scale,
        }
    }
}

/// The [`FluxModel`] of [`ScaledPlates`].
#[derive(Debug, Clone, Copy)]
pub struct ScaledModel<'a> {
    inner: PlateModel<'a, f64>,
    scale: f64,
}

impl FluxModel<f64> for ScaledModel<'_> {
    fn sensor_count(&self) -> usize {
        self.inner.sensor_count()
    }

    fn evaluate(
        &self,
        attitude: &Attitude<f64>,
        flux: &mut [f64],
        jacobian: &mut [[f64; 3]],
    ) -> Result<(), AttitudeError> {
        self.inner.evaluate(attitude, flux, jacobian)?;
        for q in flux.iter_mut() {
            *q *= self.scale;
        }
        for row in jacobian.iter_mut() {
            for g in row.iter_mut() {
                *g *= self.scale;
            }
        }
        Ok(())
    }

    fn normal(&self, sensor: usize) -> Option<Vector3<f64>> {
        self.inner.normal(sensor)
    }

    fn observability(&self) -> Observability {
        self.inner.observability()
    }
}

/// Per-angle and rotation errors of an estimate (deg).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AngleErrors {
    /// |δϑ|.
    pub pitch_deg: f64,
    /// |δψ|; `None` when yaw was held (not determined).
    pub yaw_deg: Option<f64>,
    /// |δγ|.
    pub roll_deg: f64,
    /// Rotation angle between estimate and truth; with yaw held, the angle between the body-frame nadir
    /// directions.
    pub rotation_deg: f64,
}

/// The body-frame components of the orbital radial axis r (the negated nadir): the second column of A (1.14).
fn radial_in_body(a: &Attitude<f64>) -> Vector3<f64> {
    a.matrix_a().column(1).into_owned()
}

/// The errors of `estimate` against `truth`; `yaw_determined` is false when yaw was held.
pub fn errors(estimate: &Attitude<f64>, truth: &Attitude<f64>, yaw_determined: bool) -> AngleErrors {
    let pitch_deg = (estimate.pitch - truth.pitch).abs().to_degrees();
    let roll_deg = wrap_pi(estimate.roll - truth.roll).abs().to_degrees();
    if yaw_determined {
        AngleErrors {
            pitch_deg,
            yaw_deg: Some(wrap_pi(estimate.yaw - truth.yaw).abs().to_degrees()),
            roll_deg,
            rotation_deg: estimate.rotation_angle_to(truth).to_degrees(),
        }
    } else {
        let (a, b) = (radial_in_body(estimate), radial_in_body(truth));
        let angle = a.cross(&b).norm().atan2(a.dot(&b));
        AngleErrors {
            pitch_deg,
            yaw_deg: None,
            roll_deg,
            rotation_deg: angle.to_degrees(),
        }
    }
}

/// One determination and its errors.
#[derive(Debug, Clone, Copy)]
pub struct Outcome {
    /// The estimate.
    pub attitude: Attitude<f64>,
    /// J at the estimate (W²/m⁴).
    pub cost: f64,
    /// The solver's ambiguity flag.
    pub ambiguous: bool,
    /// `false` when yaw was held.
    pub yaw_determined: bool,
    /// Errors against the truth.
    pub errors: AngleErrors,
}

/// The restart settings of a study: `restarts` random starts, otherwise the defaults.
pub fn restart_config(restarts: usize) -> RestartConfig<f64> {
    RestartConfig {
        restarts,
        ..RestartConfig::default()
    }
}

/// Solves `measured` with the restart solver over `model` and scores it against `truth`.
pub fn determine<M: FluxModel<f64>>(
    model: &M,
    measured: &[f64],
    truth: &Attitude<f64>,
    restarts: usize,
    rng: &mut Xoshiro256PlusPlus,
) -> Result<(Outcome, Solution<f64>), CommandError> {
    let problem = Problem::new(model, measured).map_err(cmd)?;
    let sol = solve(&problem, &restart_config(restarts), &[], rng).map_err(cmd)?;
    let yaw = sol.determined[1];
    Ok((
        Outcome {
            attitude: sol.attitude,
            cost: sol.cost,
            ambiguous: sol.ambiguous,
            yaw_determined: yaw,
            errors: errors(&sol.attitude, truth, yaw),
        },
        sol,
    ))
}

/// One descent from the truth itself: the minimum of the true basin, i.e. the accuracy the method has when the
/// restarts pick the right basin. In shadow yaw is held at 0, as the solver does.
pub fn true_basin<M: FluxModel<f64>>(
    model: &M,
    measured: &[f64],
    truth: &Attitude<f64>,
) -> Result<Outcome, CommandError> {
    let problem = Problem::new(model, measured).map_err(cmd)?;
    let yaw = model.observability().yaw_observable;
    let mut cfg = DescentConfig::default();
    let mut start = *truth;
    if !yaw {
        cfg.free[1] = false;
        start.yaw = 0.0;
    }
    let d = descend(&problem, &start, &cfg).map_err(cmd)?;
    Ok(Outcome {
        attitude: d.attitude,
        cost: d.cost,
        ambiguous: false,
        yaw_determined: yaw,
        errors: errors(&d.attitude, truth, yaw),
    })
}

/// The p-quantile (0 ≤ p ≤ 1) of `values` by linear interpolation between order statistics; NaN if empty.
pub fn quantile(values: &[f64], p: f64) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let pos = p.clamp(0.0, 1.0) * (v.len() - 1) as f64;
    let (i, f) = (pos.floor() as usize, pos - pos.floor());
    match (v.get(i), v.get(i + 1)) {
        (Some(&a), Some(&b)) => a + f * (b - a),
        (Some(&a), None) => a,
        _ => f64::NAN,
    }
}

/// Formats an optional number for a Markdown table (`—` for none or NaN).
pub fn cell(value: Option<f64>, decimals: usize) -> String {
    match value {
        Some(v) if v.is_finite() => format!("{v:.decimals$}"),
        _ => "—".to_string(),
    }
}

/// Writes text to a file, creating the folder.
pub fn write_text(path: &Path, text: &str) -> Result<(), CommandError> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            crate::plot::ensure_dir(dir).map_err(CommandError)?;
        }
    }
    std::fs::write(path, text).map_err(|e| CommandError(format!("{}: {e}", path.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_and_ignore_nan() {
        let v = [3.0, 1.0, f64::NAN, 2.0, 4.0];
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 0.5), 2.5);
        assert_eq!(quantile(&v, 1.0), 4.0);
        assert!(quantile(&[], 0.5).is_nan());
    }

    #[test]
    fn streams_differ_by_path_and_repeat_by_seed() {
        let a = stream(1, &[0, 1]).next_u64();
        assert_eq!(a, stream(1, &[0, 1]).next_u64());
        assert_ne!(a, stream(1, &[1, 0]).next_u64());
        assert_ne!(a, stream(2, &[0, 1]).next_u64());
    }

    #[test]
    fn shadow_error_ignores_yaw() {
        let t = Attitude::from_degrees(30.0, 40.0, -20.0).unwrap_or(Attitude {
            pitch: 0.0,
            yaw: 0.0,
            roll: 0.0,
        });
        let e = Attitude { yaw: 0.0, ..t };
        let err = errors(&e, &t, false);
        assert!(err.yaw_deg.is_none());
        assert!(err.rotation_deg < 1e-9, "yaw alone must not move the body-frame nadir");
        assert!(errors(&e, &t, true).rotation_deg > 30.0);
    }
}
