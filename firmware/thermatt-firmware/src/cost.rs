//! The issue-12 cost scenario, shared by the QEMU measurement binary `thermatt-qemu-confidence` (which counts
//! each call's instructions) and its host-side check (which runs the same calls in f32 on the host and compares
//! the printed results).
//!
//! * **Snapshot** ([`snapshot_case`]): case 2.1 of [`crate::demo::CASES`] (compact context, dissertation albedo
//!   model), its fluxes at the truth perturbed by the fixed pattern [`PERTURBATION`] (±3 %, as the host bench
//!   `benches/attitude.rs` "weighted vs unweighted"), solved by [`solve_snapshot`] with [`SNAPSHOT_RESTARTS`]
//!   `Faithful` restarts, seed [`SNAPSHOT_SEED`]: unweighted (the baseline), noise-weighted least squares
//!   (σ_m = 3 % · q_m + 0.5 W/m², [`noise`]) and noise-weighted Huber; every one ends in `attitude::qualify` (the
//!   bound and the verdict). [`qualify_again`] is that last step alone.
//! * **Window** ([`WindowPass::build_into`]): case 1.3's orbit as in the host bench `benches/window.rs` (500 km
//!   circular, Ω = 30°, i = 20°, equinox), inertially fixed truth (−40°, 0°, 110°) at the first epoch, noise-free
//!   fluxes, an epoch every [`WINDOW_STEP_S`] s, σ from [`noise`]; [`fit_window`] fits the first K epochs jointly
//!   with `WindowConfig::default()` (3 `Smart` snapshot seeds + 8 random starts), seed [`SNAPSHOT_SEED`]. The
//!   contexts are the compact form (dissertation albedo model), not the bench's full quadrature context.
//!   [`solve_window_snapshot`] is the window table's baseline: the unweighted `Smart` snapshot at the first epoch.
//! * [`write_outcome`]: the printed result of one measurement, without the instruction count.

use core::fmt;

use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use thermatt::attitude::{
    qualify, solve, AttitudeError, Bound, Doubt, Loss, Motion, NoiseModel, PlateModel, Problem, RestartConfig,
    Solution, Verdict, Window, WindowConfig, WindowEpoch, WindowError, WindowFit,
};
use thermatt::flux::{absorbed, cubesat6, CompactEpochContext, FluxError, FluxSample, Plate};
use thermatt::frames::{Attitude, FramesError};
use thermatt::nalgebra::Matrix3;
use thermatt::orbit::{KeplerOrbit, OrbitElements};
use thermatt::planet::Planet;

use crate::demo::{dissertation_context, DemoError, SolveCase, CASES};

/// Random restarts of every snapshot solve (the dissertation's count; the host bench's).
pub const SNAPSHOT_RESTARTS: usize = 1000;
/// Seed of every solve and fit.
pub const SNAPSHOT_SEED: u64 = 1;
/// The fixed relative perturbation of the snapshot's six fluxes.
pub const PERTURBATION: [f32; 6] = [0.03, -0.03, 0.015, -0.015, 0.03, -0.03];
/// Relative noise δ of the noise model.
pub const NOISE_RELATIVE: f32 = 0.03;
/// Noise floor σ₀ of the noise model (W/m²).
pub const NOISE_FLOOR_W_M2: f32 = 0.5;
/// Epochs in the longest window.
pub const WINDOW_EPOCHS: usize = 20;
/// Time between epochs (s).
pub const WINDOW_STEP_S: f64 = 60.0;
/// The window lengths measured (epochs).
pub const WINDOW_LENGTHS: [usize; 3] = [1, 5, 20];
/// The inertially fixed truth at the first epoch (ϑ, ψ, γ, deg).
pub const WINDOW_TRUTH_DEG: [f64; 3] = [-40.0, 0.0, 110.0];

/// Errors of the cost scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CostError {
    /// Building a case or a snapshot solve.
    Demo(DemoError),
    /// The window fit.
    Window(WindowError),
}

impl fmt::Display for CostError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CostError::Demo(e) => write!(f, "{e}"),
            CostError::Window(e) => write!(f, "window: {e}"),
        }
    }
}

macro_rules! from_error {
    ($($t:ty),*) => {$(
        impl From<$t> for CostError {
            fn from(e: $t) -> Self {
                CostError::Demo(e.into())
            }
        }
    )*};
}
from_error!(DemoError, AttitudeError, FramesError, FluxError);

/// The noise model σ_m = 3 % · q_m + 0.5 W/m².
pub fn noise() -> Result<NoiseModel<f32>, AttitudeError> {
    NoiseModel::new(NOISE_RELATIVE, NOISE_FLOOR_W_M2)
}

/// The snapshot solves measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Snapshot {
    /// Unweighted least squares (the baseline; the verdict from the residual-based σ̂).
    Unweighted,
    /// Noise-weighted least squares.
    Weighted,
    /// Noise-weighted Huber loss (IRLS refinement of each candidate).
    Huber,
}

impl Snapshot {
    /// All three, baseline first.
    pub const ALL: [Snapshot; 3] = [Snapshot::Unweighted, Snapshot::Weighted, Snapshot::Huber];

    /// The printed name.
    pub fn name(self) -> &'static str {
        match self {
            Snapshot::Unweighted => "snapshot-unweighted",
            Snapshot::Weighted => "snapshot-weighted",
            Snapshot::Huber => "snapshot-huber",
        }
    }

    /// The solver configuration: [`SNAPSHOT_RESTARTS`] `Faithful` restarts, default thresholds, and for the
    /// weighted ones [`noise`] (and the Huber loss).
    pub fn config(self) -> Result<RestartConfig<f32>, AttitudeError> {
        let base = RestartConfig::<f32> {
            restarts: SNAPSHOT_RESTARTS,
            ..RestartConfig::default()
        };
        Ok(match self {
            Snapshot::Unweighted => base,
            Snapshot::Weighted => RestartConfig {
                noise: Some(noise()?),
                ..base
            },
            Snapshot::Huber => RestartConfig {
                noise: Some(noise()?),
                loss: Loss::huber(),
                ..base
            },
        })
    }
}

/// Builds the snapshot case into `slot`: case 2.1 with its fluxes perturbed by [`PERTURBATION`].
pub fn snapshot_case(slot: &mut Option<SolveCase>) -> Result<(), CostError> {
    let Some(&spec) = CASES.get(1) else {
        return Err(CostError::Demo(DemoError::Channels));
    };
    SolveCase::build_into(spec, slot)?;
    if let Some(case) = slot.as_mut() {
        for (q, p) in case.measured_w_m2.iter_mut().zip(PERTURBATION) {
            *q *= 1.0 + p;
        }
    }
    Ok(())
}

/// One snapshot solve of `case` (`attitude::solve`, which ends in `qualify`).
#[inline(never)]
pub fn solve_snapshot(case: &SolveCase, kind: Snapshot) -> Result<Solution<f32>, CostError> {
    let model = PlateModel::new(&case.ctx, &case.plates);
    let problem = Problem::new(&model, &case.measured_w_m2)?;
    let config = kind.config()?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(SNAPSHOT_SEED);
    Ok(solve(&problem, &config, &[], &mut rng)?)
}

/// The bound and verdict alone: `attitude::qualify` on `solution` (a solve of `kind`) again.
#[inline(never)]
pub fn qualify_again(case: &SolveCase, kind: Snapshot, solution: &mut Solution<f32>) -> Result<(), CostError> {
    let model = PlateModel::new(&case.ctx, &case.plates);
    let problem = Problem::new(&model, &case.measured_w_m2)?;
    let config = kind.config()?;
    Ok(qualify(&problem, &config, solution)?)
}

/// The inputs of the window fits, [`WINDOW_EPOCHS`] epochs (6 696 B on thumbv7em: static storage on a target).
#[derive(Debug, Clone)]
pub struct WindowPass {
    /// Flux context per epoch.
    pub contexts: [CompactEpochContext<f32>; WINDOW_EPOCHS],
    /// The plates.
    pub plates: [Plate<f32>; 6],
    /// Noise-free absorbed fluxes per epoch (W/m²).
    pub measured_w_m2: [[f32; 6]; WINDOW_EPOCHS],
    /// σ per epoch and sensor (W/m²), from [`noise`].
    pub sigma_w_m2: [[f32; 6]; WINDOW_EPOCHS],
    /// Epoch times (s from the first).
    pub times_s: [f32; WINDOW_EPOCHS],
    /// B (equatorial → orbital) per epoch.
    pub b: [Matrix3<f32>; WINDOW_EPOCHS],
    /// The true attitude at the first epoch.
    pub truth: Attitude<f32>,
}

/// One epoch's geometry (f64) and compact f32 context.
fn window_epoch(orbit: &KeplerOrbit, t: f64) -> Result<(CompactEpochContext<f32>, Matrix3<f64>), DemoError> {
    let state = orbit.state_at_time_since_node(t)?;
    dissertation_context(&state, t / 86400.0)
}

impl WindowPass {
    /// Builds the pass into `slot` (static storage on a target).
    pub fn build_into(slot: &mut Option<WindowPass>) -> Result<(), CostError> {
        *slot = None;
        let orbit = KeplerOrbit::new(
            OrbitElements::from_km_deg(500.0, 500.0, 30.0, 20.0, 0.0),
            &Planet::Earth.constants(),
        )
        .map_err(DemoError::from)?;
        let [p, y, r] = WINDOW_TRUTH_DEG;
        let truth = Attitude::<f64>::from_degrees(p, y, r)?;
        let (ctx0, b0) = window_epoch(&orbit, 0.0)?;
        let noise = noise()?;
        let pass = slot.insert(WindowPass {
            contexts: [ctx0; WINDOW_EPOCHS],
            plates: cubesat6::<f32>(),
            measured_w_m2: [[0.0; 6]; WINDOW_EPOCHS],
            sigma_w_m2: [[0.0; 6]; WINDOW_EPOCHS],
            times_s: [0.0; WINDOW_EPOCHS],
            b: [b0.cast::<f32>(); WINDOW_EPOCHS],
            truth: Attitude::from_degrees(p as f32, y as f32, r as f32)?,
        });
        for k in 0..WINDOW_EPOCHS {
            let t = WINDOW_STEP_S * k as f64;
            let (ctx, b) = window_epoch(&orbit, t)?;
            // Inertially fixed: A_k = A_0 B_0 B_kᵀ.
            let a = Attitude::from_matrix_a(&(truth.matrix_a() * b0 * b.transpose()))?;
            let a32 = Attitude {
                pitch: a.pitch as f32,
                yaw: a.yaw as f32,
                roll: a.roll as f32,
            };
            let mut samples = [FluxSample::<f32>::default(); 6];
            absorbed(&ctx, &pass.plates, &a32, &mut samples)?;
            let (Some(c), Some(m), Some(s), Some(ts), Some(bk)) = (
                pass.contexts.get_mut(k),
                pass.measured_w_m2.get_mut(k),
                pass.sigma_w_m2.get_mut(k),
                pass.times_s.get_mut(k),
                pass.b.get_mut(k),
            ) else {
                return Err(CostError::Window(WindowError::Empty));
            };
            *c = ctx;
            *m = samples.map(|x| x.absorbed_w_m2);
            *s = m.map(|q| noise.sigma(q));
            *ts = t as f32;
            *bk = b.cast::<f32>();
        }
        Ok(())
    }

    /// The flux model of each epoch.
    pub fn models(&self) -> [PlateModel<'_, f32, 0>; WINDOW_EPOCHS] {
        self.contexts.each_ref().map(|c| PlateModel::new(c, &self.plates))
    }

    /// The window epochs over `models` (from [`WindowPass::models`]).
    pub fn epochs<'a>(
        &'a self,
        models: &'a [PlateModel<'a, f32, 0>; WINDOW_EPOCHS],
    ) -> [WindowEpoch<'a, f32, PlateModel<'a, f32, 0>>; WINDOW_EPOCHS] {
        // `from_fn` passes k < WINDOW_EPOCHS, the length of every array indexed.
        #[allow(clippy::indexing_slicing)]
        core::array::from_fn(|k| WindowEpoch {
            model: &models[k],
            measured_w_m2: &self.measured_w_m2[k],
            sigma_w_m2: &self.sigma_w_m2[k],
            time_s: self.times_s[k],
            equatorial_to_orbital: self.b[k],
        })
    }
}

/// The joint fit of the first `count` epochs: inertially fixed, reference epoch 0, `WindowConfig::default()`,
/// seed [`SNAPSHOT_SEED`].
#[inline(never)]
pub fn fit_window(
    epochs: &[WindowEpoch<'_, f32, PlateModel<'_, f32, 0>>],
    count: usize,
) -> Result<WindowFit<f32>, CostError> {
    let epochs = epochs.get(..count).ok_or(CostError::Window(WindowError::Empty))?;
    let window = Window::new(epochs, Motion::inertial(), 0).map_err(CostError::Window)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(SNAPSHOT_SEED);
    window
        .fit(&WindowConfig::default(), &[], &mut rng)
        .map_err(CostError::Window)
}

/// The window's snapshot baseline: one unweighted determination at the first epoch with the window fit's own
/// seed settings (`WindowConfig::default().snapshot`: `Smart`, 8 random restarts, 30 if it falls back), seed
/// [`SNAPSHOT_SEED`], as the host bench's "snapshot solve".
#[inline(never)]
pub fn solve_window_snapshot(
    epochs: &[WindowEpoch<'_, f32, PlateModel<'_, f32, 0>>],
) -> Result<Solution<f32>, CostError> {
    let e = epochs.first().ok_or(CostError::Window(WindowError::Empty))?;
    let problem = Problem::new(e.model, e.measured_w_m2)?;
    let config = WindowConfig::<f32>::default().snapshot;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(SNAPSHOT_SEED);
    Ok(solve(&problem, &config, &[], &mut rng)?)
}

/// What one measurement printed besides its instruction count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// The best attitude.
    pub attitude: Attitude<f32>,
    /// Its rotation angle to the truth (deg).
    pub err_deg: f32,
    /// Model evaluations (a window evaluation counts once).
    pub evaluations: usize,
    /// Descents (snapshot) or starts (window).
    pub starts: usize,
    /// IRLS passes (snapshot; 0 for a window).
    pub irls_passes: usize,
    /// The verdict.
    pub confident: bool,
    /// Why not.
    pub doubt: Doubt,
    /// Predicted total 1σ (deg), if there is a bound.
    pub sigma_deg: Option<f32>,
    /// Candidates in the table.
    pub candidates: usize,
}

fn sigma_deg(bound: Option<&Bound<f32>>) -> Option<f32> {
    bound.map(|b| b.total_sigma_rad.to_degrees())
}

impl Outcome {
    /// A snapshot solution against `truth`.
    pub fn of_solution(s: &Solution<f32>, truth: &Attitude<f32>) -> Self {
        Self::new(
            s.attitude,
            truth,
            s.evaluations,
            s.restarts,
            s.irls_passes,
            &s.verdict,
            s.bound.as_ref(),
        )
        .with_candidates(s.candidate_count)
    }

    /// A window fit against `truth`.
    pub fn of_window(w: &WindowFit<f32>, truth: &Attitude<f32>) -> Self {
        Self::new(
            w.attitude,
            truth,
            w.evaluations,
            w.starts,
            0,
            &w.verdict,
            w.bound.as_ref(),
        )
        .with_candidates(w.candidate_count)
    }

    fn new(
        attitude: Attitude<f32>,
        truth: &Attitude<f32>,
        evaluations: usize,
        starts: usize,
        irls_passes: usize,
        verdict: &Verdict<f32>,
        bound: Option<&Bound<f32>>,
    ) -> Self {
        Outcome {
            attitude,
            err_deg: attitude.rotation_angle_to(truth).to_degrees(),
            evaluations,
            starts,
            irls_passes,
            confident: verdict.confident,
            doubt: verdict.doubt,
            sigma_deg: sigma_deg(bound),
            candidates: 0,
        }
    }

    fn with_candidates(self, candidates: usize) -> Self {
        Outcome { candidates, ..self }
    }
}

/// Writes `cost name=… pitch=… yaw=… roll=… err_deg=… evals=… starts=… irls=… candidates=… confident=0|1
/// doubt=… sigma_deg=…|none` (shortest round-trip floats); the binary appends ` instructions=…`.
pub fn write_outcome<W: fmt::Write>(w: &mut W, name: &str, o: &Outcome) -> fmt::Result {
    let [p, y, r] = o.attitude.to_degrees();
    write!(
        w,
        "cost name={name} pitch={p} yaw={y} roll={r} err_deg={} evals={} starts={} irls={} candidates={} confident={} doubt={}",
        o.err_deg,
        o.evaluations,
        o.starts,
        o.irls_passes,
        o.candidates,
        u8::from(o.confident),
        o.doubt.name()
    )?;
    match o.sigma_deg {
        Some(s) => write!(w, " sigma_deg={s}"),
        None => w.write_str(" sigma_deg=none"),
    }
}
