//! Beck's sequential function specification on the N-node plate model (N = 1: lumped plate).
//!
//! ## One update
//!
//! State: the model profile Tⁿ at time tₙ, the last estimate q̂ₙ₋₁, and the r readings Y_{n+1..n+r} taken after
//! tₙ. With the model linearised about Tⁿ (C, λ frozen at Tⁿ; ε σ T⁴ by its tangent at T_0ⁿ; backward Euler,
//! which is L-stable at the Fourier numbers a Δt/Δx² ≫ 1 these plates run at):
//!
//! ```text
//! T̂_{n+j}(q) = T⁰_{n+j} + X_j (q − q̂ₙ₋₁),   j = 1..r    (T⁰: flux held at q̂ₙ₋₁; X_j = ∂T/∂q, the sensitivity)
//! q̂ₙ = q̂ₙ₋₁ + Σ_j X_j (Y_{n+j} − T⁰_{n+j}) / Σ_j X_j²          (least squares, both thermocouples if present)
//! ```
//!
//! q̂ₙ is kept for [tₙ, tₙ₊₁] only, and Tⁿ⁺¹ comes from the full nonlinear step of
//! [`crate::sensor::SlabModel`] with q̂ₙ (two Picard sweeps seeded by the linear prediction).
//!
//! ## Uncertainty σ_q
//!
//! Treating the state error e as a uniform offset (exact for N = 1 without radiation; for N > 1 it is what
//! remains after the diffusion time), the error of q̂ is the linear filter
//! `δqₙ = Σ_j a_j νₙ₊ⱼ − (Σ_j a_j) eₙ`, `eₙ₊₁ = eₙ + (Δt/C) δqₙ`, with a_j = X_j / Σ X² and ν the reading noise.
//! Its impulse response is summed once, at the first update, giving σ_q = κ σ_T with
//! σ_T² = σ_noise² + Δ²/12 for an ADC quantum Δ. The tests check σ_q against Monte Carlo.

use super::{Flags, IhcpError};
use crate::sensor::slab::{thomas, SlabModel};
use crate::sensor::{as_f64, SensorSpec, Thermocouples};
use nalgebra::{convert, RealField};

/// Configuration of a sequential estimator. Build with [`BeckConfig::new`] and adjust fields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeckConfig {
    /// Number of future readings r used per estimate (the regularisation parameter).
    pub future_steps: usize,
    /// Thermocouple noise σ_T (K, one standard deviation, white).
    pub sigma_t_k: f64,
    /// ADC quantum Δ (K); adds Δ²/12 to the noise variance. 0 if the readings are not quantised.
    pub quantum_k: f64,
    /// Nominal sampling interval Δt (s).
    pub nominal_dt_s: f64,
    /// An interval longer than `gap_factor · nominal_dt_s` is flagged [`Flags::TIME_GAP`].
    pub gap_factor: f64,
    /// Largest plausible absorbed flux (W/m²); bounds the temperature step test and flags estimates.
    pub max_abs_flux_w_m2: f64,
    /// Plausible temperature range (K); readings outside are rejected.
    pub temp_range_k: [f64; 2],
    /// Use the front-face thermocouple in the fit when a sample carries it (ДРТП-2).
    pub use_front: bool,
    /// Consecutive rejected samples after which the estimator re-initialises.
    pub max_consecutive_rejects: usize,
}

impl BeckConfig {
    /// Defaults for `spec` sampled every `nominal_dt_s` with noise `sigma_t_k`, using `future_steps` readings.
    ///
    /// Plausibility defaults: |q| ≤ 5000 W/m² (the absorbed solar + albedo + IR at Earth is below ≈ 2000 W/m²
    /// for A_S ≤ 1, §1.4), temperatures within the coating's rated range (ЭКОМ-2: −150…+150 °C, Table 4.9),
    /// gaps over 3 Δt, reset after 8 rejections in a row.
    pub fn new(spec: &SensorSpec, nominal_dt_s: f64, sigma_t_k: f64, future_steps: usize) -> Self {
        BeckConfig {
            future_steps,
            sigma_t_k,
            quantum_k: 0.0,
            nominal_dt_s,
            gap_factor: 3.0,
            max_abs_flux_w_m2: 5000.0,
            temp_range_k: spec.coating.range_k,
            use_front: spec.thermocouples == Thermocouples::FrontAndBack,
            max_consecutive_rejects: 8,
        }
    }

    fn validate(&self, capacity: usize) -> Result<(), IhcpError> {
        if self.future_steps == 0 || self.future_steps > capacity {
            return Err(IhcpError::FutureSteps {
                requested: self.future_steps,
                capacity,
            });
        }
        let positive = [
            ("nominal_dt_s", self.nominal_dt_s),
            ("gap_factor", self.gap_factor),
            ("max_abs_flux_w_m2", self.max_abs_flux_w_m2),
        ];
        for (field, value) in positive {
            if !(value > 0.0 && value.is_finite()) {
                return Err(IhcpError::InvalidConfig { field, value });
            }
        }
        for (field, value) in [("sigma_t_k", self.sigma_t_k), ("quantum_k", self.quantum_k)] {
            if !(value >= 0.0 && value.is_finite()) {
                return Err(IhcpError::InvalidConfig { field, value });
            }
        }
        // σ_T² + Δ²/12 must not overflow (σ_T ≳ 1e154 K would make σ_q infinite).
        if !self.effective_sigma_k().is_finite() {
            return Err(IhcpError::InvalidConfig {
                field: "sigma_t_k",
                value: self.sigma_t_k,
            });
        }
        let [lo, hi] = self.temp_range_k;
        if !(lo > 0.0 && hi > lo && hi.is_finite()) {
            return Err(IhcpError::InvalidConfig {
                field: "temp_range_k",
                value: lo,
            });
        }
        Ok(())
    }

    /// Effective reading noise σ_T = √(σ² + Δ²/12) (K).
    pub fn effective_sigma_k(&self) -> f64 {
        libm::sqrt(self.sigma_t_k * self.sigma_t_k + self.quantum_k * self.quantum_k / 12.0)
    }
}

/// One thermocouple sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample<T> {
    /// Time (s), any origin; must increase.
    pub t_s: f64,
    /// The measuring thermocouple (K): the plate (ДРТП-1) or the back face (ДРТП-2).
    pub temp_k: T,
    /// The front-face thermocouple (K), if fitted and read.
    pub front_k: Option<T>,
}

impl<T> Sample<T> {
    /// A sample with the measuring thermocouple only.
    pub fn new(t_s: f64, temp_k: T) -> Self {
        Sample {
            t_s,
            temp_k,
            front_k: None,
        }
    }
}

/// An estimate of the absorbed external flux over one sample interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FluxEstimate<T> {
    /// Start of the interval the estimate applies to (s).
    pub t_start_s: f64,
    /// End of the interval (s).
    pub t_end_s: f64,
    /// Absorbed external flux q_abs,ext (W/m²), excluding the plate's emission (1.12).
    pub absorbed_flux_w_m2: T,
    /// Its standard uncertainty from the reading noise σ_q (W/m²).
    pub sigma_w_m2: T,
    /// Model front-face temperature at `t_end_s` (K).
    pub front_k: T,
    /// Flags on this estimate.
    pub flags: Flags,
}

impl<T> FluxEstimate<T> {
    /// The time the estimate is attributed to: the middle of its interval (s).
    pub fn t_s(&self) -> f64 {
        0.5 * (self.t_start_s + self.t_end_s)
    }
}

/// What one call to `push` produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PushOutcome<T> {
    /// Flags on the sample (contains [`Flags::REJECTED`] if it was dropped).
    pub flags: Flags,
    /// A new estimate, when r readings beyond the state time are available.
    pub estimate: Option<FluxEstimate<T>>,
}

/// Beck's sequential function specification on an N-node plate with at most R future readings.
///
/// Memory is fixed: `core::mem::size_of::<SequentialBeck<f32, N, R>>()` bytes (see `docs/PERFORMANCE.sensor.md`).
#[derive(Debug, Clone, Copy)]
pub struct SequentialBeck<T, const N: usize, const R: usize> {
    model: SlabModel<T, N>,
    cfg: BeckConfig,
    state_k: [T; N],
    state_t_s: f64,
    q_prev: T,
    buf_t_s: [f64; R],
    buf_y_k: [T; R],
    buf_front_k: [T; R],
    buf_has_front: [bool; R],
    len: usize,
    initialised: bool,
    last_t_s: f64,
    last_y_k: T,
    last_front_k: Option<T>,
    pending: Flags,
    rejects: usize,
    estimates: usize,
    /// κ with σ_q = κ σ_T for the back and front channels (0 until computed).
    kappa: [T; 2],
    sigma_k: T,
}

/// The lumped-plate estimator (N = 1): (1.8) with Beck's regularised derivative.
pub type LumpedBeck<T, const R: usize> = SequentialBeck<T, 1, R>;

fn at<T: Copy>(a: &[T], i: usize, default: T) -> T {
    a.get(i).copied().unwrap_or(default)
}

/// Predicted readings and sensitivities over up to R future steps.
struct Prediction<T, const N: usize, const R: usize> {
    u_back: [T; R],
    u_front: [T; R],
    x_back: [T; R],
    x_front: [T; R],
    first_u: [T; N],
    first_x: [T; N],
}

impl<T: RealField + Copy, const N: usize, const R: usize> SequentialBeck<T, N, R> {
    /// An estimator for `spec` with configuration `cfg` (r = `cfg.future_steps` ≤ R).
    pub fn new(spec: &SensorSpec, cfg: BeckConfig) -> Result<Self, IhcpError> {
        cfg.validate(R)?;
        let model = SlabModel::<T, N>::new(spec)?.with_theta(T::one());
        Ok(SequentialBeck {
            model,
            cfg,
            state_k: [T::one(); N],
            state_t_s: 0.0,
            q_prev: T::zero(),
            buf_t_s: [0.0; R],
            buf_y_k: [T::zero(); R],
            buf_front_k: [T::zero(); R],
            buf_has_front: [false; R],
            len: 0,
            initialised: false,
            last_t_s: 0.0,
            last_y_k: T::zero(),
            last_front_k: None,
            pending: Flags::NONE,
            rejects: 0,
            estimates: 0,
            kappa: [T::zero(); 2],
            sigma_k: convert(cfg.effective_sigma_k()),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &BeckConfig {
        &self.cfg
    }

    /// The model profile at the state time (K), front first.
    pub fn state_k(&self) -> &[T; N] {
        &self.state_k
    }

    /// Latency (s) between an estimate's attributed time (mid-interval) and the sample that releases it, at the
    /// nominal rate: (r − ½) Δt.
    pub fn latency_s(&self) -> f64 {
        (self.cfg.future_steps as f64 - 0.5) * self.cfg.nominal_dt_s
    }

    /// Forgets all samples; the next accepted sample re-initialises the state.
    pub fn reset(&mut self) {
        self.initialised = false;
        self.len = 0;
        self.q_prev = T::zero();
        self.estimates = 0;
        self.rejects = 0;
        self.pending = Flags::NONE;
    }

    /// Screens a sample; returns the flags and whether it is accepted.
    fn screen(&self, s: &Sample<T>) -> Flags {
        let mut f = Flags::NONE;
        let front = if self.cfg.use_front { s.front_k } else { None };
        let finite = s.t_s.is_finite() && s.temp_k.is_finite() && front.is_none_or(|v| v.is_finite());
        if !finite {
            return Flags::REJECTED | Flags::NON_FINITE;
        }
        let [lo, hi] = self.cfg.temp_range_k;
        let in_range = |v: T| {
            let v = as_f64(v);
            v >= lo && v <= hi
        };
        if !in_range(s.temp_k) || !front.is_none_or(in_range) {
            return Flags::REJECTED | Flags::OUT_OF_RANGE;
        }
        if !self.initialised {
            return f;
        }
        let dt = s.t_s - self.last_t_s;
        if dt < 0.0 {
            return Flags::REJECTED | Flags::NON_MONOTONE_TIME;
        }
        if dt == 0.0 {
            return Flags::REJECTED | Flags::STALE_TIME;
        }
        if dt > self.cfg.gap_factor * self.cfg.nominal_dt_s {
            f |= Flags::TIME_GAP;
        }
        // Largest plausible change: (q_max + εσT⁴ + h|T − T_s|) dt / C_total, plus a 6σ noise allowance on the
        // difference of two readings (6√2 σ_T) and one quantum.
        let y = self.last_y_k;
        let c_total = self.model.heat_capacity_j_m2k(&[y; N]);
        let loss = self.model.eps_sigma() * y * y * y * y
            + self.model.leak_w_m2k() * (y - self.model.structure_temp_k()).abs();
        let qmax: T = convert(self.cfg.max_abs_flux_w_m2);
        let dt_t: T = convert(dt);
        let noise: T = convert(6.0 * core::f64::consts::SQRT_2 * self.cfg.effective_sigma_k() + self.cfg.quantum_k);
        let bound_lumped = (qmax + loss) * dt_t / c_total;
        if (s.temp_k - y).abs() > bound_lumped + noise {
            return f | Flags::REJECTED | Flags::IMPOSSIBLE_STEP;
        }
        if let (Some(fr), Some(prev)) = (front, self.last_front_k) {
            // The front face can move faster than the mean: semi-infinite surface response 2 q √(Δt/(π λ ρ c)).
            let m = &self.model.spec().material;
            let lrc = m.conductivity_w_mk(prev) * m.heat_capacity_j_m3k(prev);
            let semi = (qmax + loss) * convert::<f64, T>(2.0) * (dt_t / (T::pi() * lrc)).sqrt();
            if (fr - prev).abs() > bound_lumped.max(semi) + noise {
                return f | Flags::REJECTED | Flags::IMPOSSIBLE_STEP;
            }
        }
        f
    }

    /// Feeds one sample. Returns its flags and, once r readings lie beyond the state time, one estimate.
    pub fn push(&mut self, sample: Sample<T>) -> PushOutcome<T> {
        let mut flags = self.screen(&sample);
        if flags.contains(Flags::REJECTED) {
            self.rejects += 1;
            if self.rejects >= self.cfg.max_consecutive_rejects && self.initialised {
                self.reset();
                flags |= Flags::RESET;
            }
            return PushOutcome { flags, estimate: None };
        }
        self.rejects = 0;
        let front = if self.cfg.use_front { sample.front_k } else { None };
        if !self.initialised {
            self.initialise(&sample, front);
            return PushOutcome {
                flags: flags | Flags::WARMUP,
                estimate: None,
            };
        }
        self.pending |= flags;
        self.last_t_s = sample.t_s;
        self.last_y_k = sample.temp_k;
        self.last_front_k = front;
        let slot = self.len;
        if let (Some(t), Some(y), Some(fk), Some(hf)) = (
            self.buf_t_s.get_mut(slot),
            self.buf_y_k.get_mut(slot),
            self.buf_front_k.get_mut(slot),
            self.buf_has_front.get_mut(slot),
        ) {
            *t = sample.t_s;
            *y = sample.temp_k;
            *fk = front.unwrap_or_else(T::zero);
            *hf = front.is_some();
            self.len += 1;
        }
        if self.len < self.cfg.future_steps {
            return PushOutcome { flags, estimate: None };
        }
        let estimate = self.update();
        if estimate.is_none() {
            flags |= Flags::RESET;
        }
        PushOutcome { flags, estimate }
    }

    fn initialise(&mut self, s: &Sample<T>, front: Option<T>) {
        let back = s.temp_k;
        let fr = front.unwrap_or(back);
        // Linear profile between the faces (uniform when only one thermocouple is read).
        self.state_k = core::array::from_fn(|i| {
            if N <= 1 {
                back
            } else {
                let w: T = convert(i as f64 / (N as f64 - 1.0));
                fr + (back - fr) * w
            }
        });
        self.state_t_s = s.t_s;
        self.q_prev = T::zero();
        self.len = 0;
        self.initialised = true;
        self.last_t_s = s.t_s;
        self.last_y_k = back;
        self.last_front_k = front;
        self.pending = Flags::NONE;
        self.estimates = 0;
    }

    /// T⁰ and X over `steps` future intervals from `state` with flux `q0`, intervals `dts` (s).
    fn predict(&self, state: &[T; N], q0: T, dts: &[T; R], steps: usize) -> Option<Prediction<T, N, R>> {
        let four: T = convert(4.0);
        let co = self.model.coefficients(state);
        let ts = at(state, 0, T::one());
        let es = self.model.eps_sigma();
        let rprime = four * es * ts * ts * ts;
        // εσT⁴ ≈ R' T + (εσT*⁴ − R' T*).
        let affine = es * ts * ts * ts * ts - rprime * ts;
        let h_ts = self.model.leak_w_m2k() * self.model.structure_temp_k();
        let mut p = Prediction {
            u_back: [T::zero(); R],
            u_front: [T::zero(); R],
            x_back: [T::zero(); R],
            x_front: [T::zero(); R],
            first_u: *state,
            first_x: [T::zero(); N],
        };
        let mut u = *state;
        let mut x = [T::zero(); N];
        for (j, &dt) in dts.iter().enumerate().take(steps) {
            let inv_dt = T::one() / dt;
            let (sub, diag, sup) = self.model.implicit_matrix(&co, inv_dt, rprime);
            let mut rhs = [self.model.apply(&co, &u, rprime), self.model.apply(&co, &x, rprime)];
            let [ru, rx] = &mut rhs;
            if let Some(r0) = ru.first_mut() {
                *r0 += q0 - affine;
            }
            if let Some(rl) = ru.last_mut() {
                *rl += h_ts;
            }
            if let Some(r0) = rx.first_mut() {
                *r0 += T::one();
            }
            thomas(&sub, &diag, &sup, &mut rhs)?;
            let [du, dx] = rhs;
            for (ui, d) in u.iter_mut().zip(du) {
                *ui += d;
            }
            for (xi, d) in x.iter_mut().zip(dx) {
                *xi += d;
            }
            if j == 0 {
                p.first_u = u;
                p.first_x = x;
            }
            let last = |a: &[T; N]| a.last().copied().unwrap_or_else(T::zero);
            if let (Some(ub), Some(uf), Some(xb), Some(xf)) = (
                p.u_back.get_mut(j),
                p.u_front.get_mut(j),
                p.x_back.get_mut(j),
                p.x_front.get_mut(j),
            ) {
                *ub = last(&u);
                *uf = at(&u, 0, T::zero());
                *xb = last(&x);
                *xf = at(&x, 0, T::zero());
            }
        }
        Some(p)
    }

    /// κ for one channel with sensitivities `xs` (first `r`), first-step mean sensitivity `x1` = Δt/C.
    fn noise_gain(xs: &[T; R], r: usize, sxx: T, x1: T) -> T {
        if !(sxx > T::zero()) {
            return T::zero();
        }
        let a: [T; R] = core::array::from_fn(|j| at(xs, j, T::zero()) / sxx);
        let g = a.iter().take(r).fold(T::zero(), |s, &v| s + v);
        // Impulse at reading m: δq_n for n = m − r … ; e feeds back through e ← e + x1 δq.
        let mut e = T::zero();
        let mut sum = T::zero();
        let tiny: T = convert(1e-8);
        for k in 0..4096usize {
            let direct = if k < r { at(&a, r - 1 - k, T::zero()) } else { T::zero() };
            let dq = direct - g * e;
            sum += dq * dq;
            e += x1 * dq;
            if k >= r && (g * e).abs() < tiny * sum.sqrt() {
                break;
            }
        }
        sum.sqrt()
    }

    fn update(&mut self) -> Option<FluxEstimate<T>> {
        let r = self.cfg.future_steps;
        let dts: [T; R] = core::array::from_fn(|j| {
            let prev = if j == 0 {
                self.state_t_s
            } else {
                at(&self.buf_t_s, j - 1, self.state_t_s)
            };
            convert(at(&self.buf_t_s, j, prev) - prev)
        });
        let Some(p) = self.predict(&self.state_k, self.q_prev, &dts, r) else {
            self.reset();
            return None;
        };
        let (mut sxx_b, mut sxy, mut sxx_f) = (T::zero(), T::zero(), T::zero());
        for j in 0..r {
            let xb = at(&p.x_back, j, T::zero());
            sxx_b += xb * xb;
            sxy += xb * (at(&self.buf_y_k, j, T::zero()) - at(&p.u_back, j, T::zero()));
            if at(&self.buf_has_front, j, false) {
                let xf = at(&p.x_front, j, T::zero());
                sxx_f += xf * xf;
                sxy += xf * (at(&self.buf_front_k, j, T::zero()) - at(&p.u_front, j, T::zero()));
            }
        }
        let sxx = sxx_b + sxx_f;
        if !(sxx > T::zero()) {
            self.reset();
            return None;
        }
        let q = self.q_prev + sxy / sxx;
        let dt1 = at(&dts, 0, T::one());
        if self.kappa[0] == T::zero() {
            let x1 = dt1 / self.model.heat_capacity_j_m2k(&self.state_k);
            self.kappa[0] = Self::noise_gain(&p.x_back, r, sxx, x1);
            self.kappa[1] = if sxx_f > T::zero() {
                Self::noise_gain(&p.x_front, r, sxx, x1)
            } else {
                T::zero()
            };
        }
        // Nonlinear advance over the first interval, seeded by the linear prediction.
        let guess: [T; N] =
            core::array::from_fn(|i| at(&p.first_u, i, T::one()) + at(&p.first_x, i, T::zero()) * (q - self.q_prev));
        let Ok((next, _)) = self.model.nonlinear_step(&self.state_k, &guess, dt1, q, T::zero(), 2) else {
            self.reset();
            return None;
        };
        let sigma = if sxx_f > T::zero() {
            (self.kappa[0] * self.kappa[0] + self.kappa[1] * self.kappa[1]).sqrt()
        } else {
            self.kappa[0]
        } * self.sigma_k;
        // Every field of an estimate is finite: an overflow of q, of the model state or of σ_q (a huge σ_T over
        // a tiny Δt, found by the `inverse` fuzz target) re-initialises instead.
        if !(q.is_finite() && sigma.is_finite() && next.iter().all(|u| u.is_finite())) {
            self.reset();
            return None;
        }
        let t_start = self.state_t_s;
        let t_end = at(&self.buf_t_s, 0, t_start);
        self.state_k = next;
        self.state_t_s = t_end;
        self.q_prev = q;
        // Pop the oldest reading.
        self.buf_t_s.copy_within(1.., 0);
        self.buf_y_k.copy_within(1.., 0);
        self.buf_front_k.copy_within(1.., 0);
        self.buf_has_front.copy_within(1.., 0);
        self.len = self.len.saturating_sub(1);
        let mut flags = self.pending;
        self.pending = Flags::NONE;
        let m = &self.model.spec().material;
        if self.state_k.iter().any(|&u| !m.in_range(as_f64(u))) {
            flags |= Flags::PROPERTY_EXTRAPOLATED;
        }
        if as_f64(q).abs() > self.cfg.max_abs_flux_w_m2 {
            flags |= Flags::FLUX_IMPLAUSIBLE;
        }
        self.estimates += 1;
        if self.estimates <= 2 * r {
            flags |= Flags::WARMUP;
        }
        Some(FluxEstimate {
            t_start_s: t_start,
            t_end_s: t_end,
            absorbed_flux_w_m2: q,
            sigma_w_m2: sigma,
            front_k: at(&self.state_k, 0, T::zero()),
            flags,
        })
    }

    /// Predicted σ_q (W/m²) at a uniform temperature `temp_k` and interval `dt_s` for `r` future steps, from
    /// the configured σ_T; used to choose r.
    pub fn predicted_sigma_w_m2(&self, temp_k: T, dt_s: T, r: usize) -> Option<T> {
        if r == 0 || r > R {
            return None;
        }
        let state = [temp_k; N];
        let dts = [dt_s; R];
        let p = self.predict(&state, T::zero(), &dts, r)?;
        let x1 = dt_s / self.model.heat_capacity_j_m2k(&state);
        let sxx_b = p.x_back.iter().take(r).fold(T::zero(), |s, &x| s + x * x);
        let sxx_f = if self.cfg.use_front {
            p.x_front.iter().take(r).fold(T::zero(), |s, &x| s + x * x)
        } else {
            T::zero()
        };
        let sxx = sxx_b + sxx_f;
        let kb = Self::noise_gain(&p.x_back, r, sxx, x1);
        let kf = if self.cfg.use_front {
            Self::noise_gain(&p.x_front, r, sxx, x1)
        } else {
            T::zero()
        };
        Some((kb * kb + kf * kf).sqrt() * self.sigma_k)
    }
}

/// The smallest r ∈ 1..=R whose predicted σ_q at `temp_k` is ≤ `target_sigma_w_m2`, or R if none is.
///
/// This is how the regularisation follows from σ_T: σ_q(r) = κ(r) σ_T with κ ≈ (C/Δt) √(6/(r(r+1)(2r+1)))
/// open loop for the lumped plate, falling nearer r^{-2} with the state feedback; halving σ_T lowers r by a
/// factor between 2^{1/2} and 2^{2/3}.
pub fn choose_future_steps<T: RealField + Copy, const N: usize, const R: usize>(
    spec: &SensorSpec,
    cfg: BeckConfig,
    temp_k: T,
    target_sigma_w_m2: T,
) -> Result<usize, IhcpError> {
    let mut c = cfg;
    c.future_steps = 1;
    let est = SequentialBeck::<T, N, R>::new(spec, c)?;
    let dt: T = convert(cfg.nominal_dt_s);
    for r in 1..=R {
        if let Some(s) = est.predicted_sigma_w_m2(temp_k, dt, r) {
            if s <= target_sigma_w_m2 {
                return Ok(r);
            }
        }
    }
    Ok(R)
}

/// Largest r of [`PlateEstimator`].
pub const PLATE_R_MAX: usize = 16;
/// Nodes of [`PlateEstimator`]'s thick-plate model (Δx = 0.3 mm for ДРТП-2).
pub const PLATE_SLAB_NODES: usize = 11;

/// The estimator a preset calls for, behind one type: lumped (N = 1) for a plate thermocouple (ДРТП-1), 11-node
/// 1-D for front/back thermocouples (ДРТП-2); both with r ≤ [`PLATE_R_MAX`].
#[derive(Debug, Clone, Copy)]
pub enum PlateEstimator<T> {
    /// Thin isothermal plate.
    Lumped(LumpedBeck<T, PLATE_R_MAX>),
    /// Thick plate with conduction.
    Slab(SequentialBeck<T, PLATE_SLAB_NODES, PLATE_R_MAX>),
}

impl<T: RealField + Copy> PlateEstimator<T> {
    /// Picks the model from `spec.thermocouples`.
    pub fn new(spec: &SensorSpec, cfg: BeckConfig) -> Result<Self, IhcpError> {
        Ok(match spec.thermocouples {
            Thermocouples::Plate => PlateEstimator::Lumped(SequentialBeck::new(spec, cfg)?),
            Thermocouples::FrontAndBack => PlateEstimator::Slab(SequentialBeck::new(spec, cfg)?),
        })
    }

    /// Feeds one sample (see [`SequentialBeck::push`]).
    pub fn push(&mut self, sample: Sample<T>) -> PushOutcome<T> {
        match self {
            PlateEstimator::Lumped(e) => e.push(sample),
            PlateEstimator::Slab(e) => e.push(sample),
        }
    }

    /// Latency (r − ½) Δt (s).
    pub fn latency_s(&self) -> f64 {
        match self {
            PlateEstimator::Lumped(e) => e.latency_s(),
            PlateEstimator::Slab(e) => e.latency_s(),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &BeckConfig {
        match self {
            PlateEstimator::Lumped(e) => e.config(),
            PlateEstimator::Slab(e) => e.config(),
        }
    }

    /// Forgets all samples.
    pub fn reset(&mut self) {
        match self {
            PlateEstimator::Lumped(e) => e.reset(),
            PlateEstimator::Slab(e) => e.reset(),
        }
    }
}

impl<T: RealField + Copy, const N: usize, const R: usize> SequentialBeck<T, N, R> {
    /// Visits the words fixed at construction: the plate model, the configuration and σ_T.
    pub fn visit_config<V: crate::integrity::Visitor>(&mut self, v: &mut V) {
        crate::integrity::Visit::visit(&mut self.model, v);
        crate::integrity::Visit::visit(&mut self.cfg, v);
        v.real(&mut self.sigma_k);
    }

    /// Visits the words that change with the samples.
    pub fn visit_state<V: crate::integrity::Visitor>(&mut self, v: &mut V) {
        use crate::integrity::{reals, Visit};
        let SequentialBeck {
            model: _,
            cfg: _,
            sigma_k: _,
            state_k,
            state_t_s,
            q_prev,
            buf_t_s,
            buf_y_k,
            buf_front_k,
            buf_has_front,
            len,
            initialised,
            last_t_s,
            last_y_k,
            last_front_k,
            pending,
            rejects,
            estimates,
            kappa,
        } = self;
        reals(state_k, v);
        v.f64(state_t_s);
        v.real(q_prev);
        buf_t_s.visit(v);
        reals(buf_y_k, v);
        reals(buf_front_k, v);
        buf_has_front.visit(v);
        len.visit(v);
        initialised.visit(v);
        v.f64(last_t_s);
        v.real(last_y_k);
        match last_front_k {
            None => v.tag(0),
            Some(x) => {
                v.tag(1);
                v.real(x);
            }
        }
        pending.visit(v);
        rejects.visit(v);
        estimates.visit(v);
        reals(kappa, v);
    }
}

impl<T: RealField + Copy> PlateEstimator<T> {
    /// Visits the words fixed at construction (see [`SequentialBeck::visit_config`]).
    pub fn visit_config<V: crate::integrity::Visitor>(&mut self, v: &mut V) {
        match self {
            PlateEstimator::Lumped(b) => {
                v.tag(0);
                b.visit_config(v);
            }
            PlateEstimator::Slab(b) => {
                v.tag(1);
                b.visit_config(v);
            }
        }
    }

    /// Visits the words that change with the samples.
    pub fn visit_state<V: crate::integrity::Visitor>(&mut self, v: &mut V) {
        match self {
            PlateEstimator::Lumped(b) => b.visit_state(v),
            PlateEstimator::Slab(b) => b.visit_state(v),
        }
    }
}
