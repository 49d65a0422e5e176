//! Inverse tests: truth from a different, finer forward model (RK4 lumped or 41/21-node CN slab with small
//! steps) than the estimator's (backward Euler on 1 or 11 nodes at the sampling step): no inverse crime.
extern crate std;

use super::*;
use crate::sensor::{drtp1, drtp2, LumpedPlate, SensorSpec, Slab};
use rand_core::{RngCore, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::vec::Vec;

struct Noise(Xoshiro256PlusPlus);

impl Noise {
    fn new(seed: u64) -> Self {
        Noise(Xoshiro256PlusPlus::seed_from_u64(seed))
    }
    fn uniform(&mut self) -> f64 {
        ((self.0.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// Box–Muller standard normal.
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * core::f64::consts::PI * u2).cos()
    }
}

/// Samples (t, T_measured, T_front) every `dt` s for `n` samples from a fine truth simulation.
fn simulate(spec: &SensorSpec, q: &dyn Fn(f64) -> f64, dt: f64, n: usize, t0_k: f64) -> Vec<(f64, f64, f64)> {
    let mut out = Vec::with_capacity(n);
    match spec.thermocouples {
        crate::sensor::Thermocouples::Plate => {
            let mut p = LumpedPlate::<f64>::new(spec, t0_k).unwrap();
            out.push((0.0, p.temp_k(), p.temp_k()));
            let sub = 10;
            let h = dt / sub as f64;
            for k in 0..n - 1 {
                for s in 0..sub {
                    let t = k as f64 * dt + s as f64 * h;
                    p.advance(h, q(t), q(t + h)).unwrap();
                }
                out.push(((k + 1) as f64 * dt, p.temp_k(), p.temp_k()));
            }
        }
        crate::sensor::Thermocouples::FrontAndBack => {
            let mut p = Slab::<f64, 21>::new(spec, t0_k).unwrap();
            out.push((0.0, p.back_k(), p.front_k()));
            // Δx = 0.15 mm; h = 0.1 s gives a Δt/Δx² Fourier number ≈ 0.05 at 20 °C: CN well resolved.
            let h = 0.1;
            let sub = (dt / h).round() as usize;
            for k in 0..n - 1 {
                for s in 0..sub {
                    let t = k as f64 * dt + s as f64 * h;
                    p.advance(h, q(t), q(t + h), 0.0, 0.0).unwrap();
                }
                out.push(((k + 1) as f64 * dt, p.back_k(), p.front_k()));
            }
        }
    }
    out
}

fn corrupt(data: &[(f64, f64, f64)], sigma: f64, quantum: f64, seed: u64) -> Vec<(f64, f64, f64)> {
    let mut rng = Noise::new(seed);
    let qz = |v: f64| {
        if quantum > 0.0 {
            (v / quantum).round() * quantum
        } else {
            v
        }
    };
    data.iter()
        .map(|&(t, y, f)| (t, qz(y + sigma * rng.normal()), qz(f + sigma * rng.normal())))
        .collect()
}

/// Runs an estimator over samples; returns (t_mid, q̂, σ_q, flags).
fn invert<const N: usize, const R: usize>(
    spec: &SensorSpec,
    cfg: BeckConfig,
    data: &[(f64, f64, f64)],
    front: bool,
) -> Vec<(f64, f64, f64, Flags)> {
    let mut est = SequentialBeck::<f64, N, R>::new(spec, cfg).unwrap();
    let mut out = Vec::new();
    for &(t, y, f) in data {
        let s = Sample {
            t_s: t,
            temp_k: y,
            front_k: if front { Some(f) } else { None },
        };
        let o = est.push(s);
        assert!(!o.flags.contains(Flags::REJECTED), "rejected at {t}: {:?}", o.flags);
        if let Some(e) = o.estimate {
            out.push((e.t_s(), e.absorbed_flux_w_m2, e.sigma_w_m2, e.flags));
        }
    }
    out
}

/// Interval-mean of q over [t − dt/2, t + dt/2] (the estimator's target), by Simpson's rule.
fn mean_q(q: &dyn Fn(f64) -> f64, t: f64, dt: f64) -> f64 {
    let (a, b) = (t - dt / 2.0, t + dt / 2.0);
    let n = 20;
    let h = (b - a) / n as f64;
    let mut s = q(a) + q(b);
    for i in 1..n {
        s += q(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0 / (b - a)
}

/// (RMS, peak) error over estimates with t in [t_from, t_to].
fn errors(est: &[(f64, f64, f64, Flags)], q: &dyn Fn(f64) -> f64, dt: f64, t_from: f64, t_to: f64) -> (f64, f64) {
    let mut s = 0.0;
    let mut peak: f64 = 0.0;
    let mut n = 0;
    for &(t, qe, _, _) in est.iter().filter(|e| e.0 >= t_from && e.0 <= t_to) {
        let e = qe - mean_q(q, t, dt);
        s += e * e;
        peak = peak.max(e.abs());
        n += 1;
    }
    ((s / n as f64).sqrt(), peak)
}

fn step(t: f64) -> f64 {
    if t < 200.0 {
        0.0
    } else {
        1000.0
    }
}

/// Beck's triangular test: 0 → 1000 W/m² over 100–300 s, back to 0 at 500 s.
fn triangle(t: f64) -> f64 {
    if !(100.0..=500.0).contains(&t) {
        0.0
    } else if t < 300.0 {
        1000.0 * (t - 100.0) / 200.0
    } else {
        1000.0 * (500.0 - t) / 200.0
    }
}

/// Orbit-like: 5400 s period; sunlit for 62 % with q = 0.96·1361 cos-shaped on a rotating face plus Earth IR
/// 0.92·230 W/m²; eclipse leaves only the IR.
fn orbit(t: f64) -> f64 {
    let p = 5400.0;
    let ph = (t % p) / p;
    let ir = 0.92 * 230.0;
    if ph < 0.62 {
        ir + 0.96 * 1361.0 * (core::f64::consts::PI * ph / 0.62).sin()
    } else {
        ir
    }
}

const T0_K: f64 = 280.0;

#[test]
fn lumped_constant_flux_sigma_matches_monte_carlo() {
    // drtp1 in radiative quasi-steady state under 800 W/m²; σ_T = 0.05 K, 1 Hz, r = 10.
    let spec = drtp1();
    let q = |_t: f64| 800.0;
    let clean = simulate(&spec, &q, 1.0, 3000, 355.0);
    let data = corrupt(&clean, 0.05, 0.0, 1);
    let cfg = BeckConfig::new(&spec, 1.0, 0.05, 10);
    let est = invert::<1, 16>(&spec, cfg, &data, false);
    let tail: Vec<_> = est.iter().filter(|e| e.0 > 500.0).collect();
    let n = tail.len() as f64;
    let mean = tail.iter().map(|e| e.1).sum::<f64>() / n;
    let sd = (tail.iter().map(|e| (e.1 - mean).powi(2)).sum::<f64>() / n).sqrt();
    let sigma = tail[0].2;
    std::eprintln!("lumped MC: mean {mean:.2} sd {sd:.3} predicted σ_q {sigma:.3}");
    // Bias: the truth is RK4 at 0.1 s, the estimator backward Euler at 1 s; the mean must be within 3 standard
    // errors (sd/√(n/r) for correlated errors ≈ 0.3 W/m²) plus 1 W/m² of model difference.
    assert!((mean - 800.0).abs() < 1.0 + 3.0 * sd / (n / 10.0).sqrt(), "mean {mean}");
    // σ_q prediction within 25 % (the sample sd of 2500 correlated values is good to ≈ 5 %).
    assert!((sd / sigma - 1.0).abs() < 0.25, "sd {sd} vs σ_q {sigma}");
}

#[test]
fn lumped_step_and_triangle() {
    let spec = drtp1();
    let cfg = BeckConfig {
        quantum_k: 0.02,
        ..BeckConfig::new(&spec, 1.0, 0.05, 10)
    };
    // Step.
    let data = corrupt(&simulate(&spec, &step, 1.0, 800, T0_K), 0.05, 0.02, 2);
    let est = invert::<1, 16>(&spec, cfg, &data, false);
    let (rms, _) = errors(&est, &step, 1.0, 260.0, 800.0);
    let sigma = est.last().unwrap().2;
    // Away from the step (> 3 lags after it): pure noise, RMS ≈ σ_q; allow 1.5 σ_q + 2 W/m² model bias.
    assert!(rms < 1.5 * sigma + 2.0, "step rms {rms} σ {sigma}");
    // Lag: first estimate crossing 500 W/m² is attributed within [−r, +r] Δt of the true step at 200 s.
    let t50 = est.iter().find(|e| e.1 > 500.0).unwrap().0;
    std::eprintln!("lumped step: rms {rms:.2} σ_q {sigma:.2} t50 {t50}");
    assert!((t50 - 200.0).abs() <= 10.0, "t50 {t50}");
    // Triangle: the kinks are smoothed over ≈ r Δt. Bound: 2× the RMS measured when this test was written
    // (3.2 W/m²), i.e. a regression guard; 1 % of the 1000 W/m² peak.
    let data = corrupt(&simulate(&spec, &triangle, 1.0, 700, T0_K), 0.05, 0.02, 3);
    let est = invert::<1, 16>(&spec, cfg, &data, false);
    let (rms, peak) = errors(&est, &triangle, 1.0, 50.0, 650.0);
    std::eprintln!("lumped triangle: rms {rms:.2} peak {peak:.2}");
    assert!(rms < 10.0, "triangle rms {rms}");
}

#[test]
fn slab_triangle_and_orbit_drtp2() {
    let spec = drtp2();
    let dt = 2.0;
    // C/Δt ≈ 2800 W/(m²K) for drtp2 at 2 s: σ_T = 0.02 K and r = 10.
    let cfg = BeckConfig {
        quantum_k: 0.01,
        ..BeckConfig::new(&spec, dt, 0.02, 10)
    };
    let data = corrupt(&simulate(&spec, &triangle, dt, 350, T0_K), 0.02, 0.01, 4);
    let est = invert::<11, 16>(&spec, cfg, &data, true);
    let (rms, peak) = errors(&est, &triangle, dt, 50.0, 650.0);
    let sigma = est.last().unwrap().2;
    std::eprintln!("drtp2 triangle (front+back): rms {rms:.2} peak {peak:.2} σ_q {sigma:.2}");
    // Regression guard: 2× the 7.8 W/m² measured when written (kink smoothing over r Δt = 20 s dominates).
    assert!(rms < 16.0, "triangle rms {rms}");
    // Back thermocouple only.
    let cfg_b = BeckConfig {
        use_front: false,
        ..cfg
    };
    let est = invert::<11, 16>(&spec, cfg_b, &data, false);
    let (rms_b, _) = errors(&est, &triangle, dt, 50.0, 650.0);
    std::eprintln!("drtp2 triangle (back only): rms {rms_b:.2}");
    // 3 mm of ceramic at 2 s sampling is nearly isothermal (d²/a ≈ 0.8 s): the back thermocouple alone does
    // almost as well (8.1 W/m² measured; same 2× guard).
    assert!(rms_b < 16.0, "triangle back-only rms {rms_b}");
    // Orbit, 1.2 orbits at Δt = 10 s (the flux changes over minutes), r = 6.
    let cfg_o = BeckConfig {
        future_steps: 6,
        nominal_dt_s: 10.0,
        ..cfg
    };
    let data = corrupt(&simulate(&spec, &orbit, 10.0, 650, T0_K), 0.02, 0.01, 5);
    let est = invert::<11, 16>(&spec, cfg_o, &data, true);
    let (rms, peak) = errors(&est, &orbit, 10.0, 300.0, 6400.0);
    std::eprintln!("drtp2 orbit: rms {rms:.2} peak {peak:.2}");
    // The dissertation needs ≤ 3 % flux error; the eclipse entry/exit kinks are the peak errors.
    assert!(rms < 0.03 * 1306.0, "orbit rms {rms}");
    // The plate runs from 280 K, below Table 4.11's 20 °C first row: those estimates must say so.
    assert!(est.iter().any(|e| e.3.contains(Flags::PROPERTY_EXTRAPOLATED)));
}

#[test]
fn f32_estimator_tracks_f64() {
    let spec = drtp1();
    let data = corrupt(&simulate(&spec, &triangle, 1.0, 600, T0_K), 0.05, 0.0, 6);
    let cfg = BeckConfig::new(&spec, 1.0, 0.05, 10);
    let mut a = SequentialBeck::<f32, 1, 16>::new(&spec, cfg).unwrap();
    let mut b = SequentialBeck::<f64, 1, 16>::new(&spec, cfg).unwrap();
    let mut worst: f64 = 0.0;
    for &(t, y, _) in &data {
        let ea = a.push(Sample::new(t, y as f32)).estimate;
        let eb = b.push(Sample::new(t, y)).estimate;
        if let (Some(ea), Some(eb)) = (ea, eb) {
            worst = worst.max((ea.absorbed_flux_w_m2 as f64 - eb.absorbed_flux_w_m2).abs());
        }
    }
    // f32 readings at 300 K carry 2e-5 K rounding, amplified by C/Δt/√Σj² ≈ 50 → ≈ 1e-3 W/m²; the state
    // recursion adds a few ulps per step. 0.5 W/m² is far below σ_q ≈ 3 W/m².
    assert!(worst < 0.5, "f32 vs f64 {worst}");
}

#[test]
fn flags_and_rejections() {
    let spec = drtp1();
    let cfg = BeckConfig::new(&spec, 1.0, 0.05, 3);
    let mut e = LumpedBeck::<f64, 8>::new(&spec, cfg).unwrap();
    assert!(e.push(Sample::new(0.0, 290.0)).flags.contains(Flags::WARMUP));
    let f = |o: PushOutcome<f64>| o.flags;
    assert!(f(e.push(Sample::new(1.0, f64::NAN))).contains(Flags::NON_FINITE | Flags::REJECTED));
    assert!(f(e.push(Sample::new(f64::INFINITY, 290.0))).contains(Flags::NON_FINITE));
    assert!(f(e.push(Sample::new(1.0, 10.0))).contains(Flags::OUT_OF_RANGE));
    assert!(f(e.push(Sample::new(-1.0, 290.0))).contains(Flags::NON_MONOTONE_TIME));
    assert!(f(e.push(Sample::new(0.0, 290.0))).contains(Flags::STALE_TIME));
    // 5000 W/m² into 1031 J/(m²K) for 1 s is ≤ 5 K (+ noise allowance 0.45 K): a 20 K jump is impossible.
    assert!(f(e.push(Sample::new(1.0, 310.0))).contains(Flags::IMPOSSIBLE_STEP));
    // But 20 K after 10 s is plausible, and flagged as a gap.
    let o = e.push(Sample::new(10.0, 310.0));
    assert!(!o.flags.contains(Flags::REJECTED) && o.flags.contains(Flags::TIME_GAP));
    // Eight rejections in a row reset the estimator.
    let mut last = Flags::NONE;
    for _ in 0..8 {
        last = f(e.push(Sample::new(11.0, f64::NAN)));
    }
    assert!(last.contains(Flags::RESET));
    // Bad configurations are errors, not panics.
    assert!(LumpedBeck::<f64, 8>::new(&spec, BeckConfig::new(&spec, 1.0, 0.05, 9)).is_err());
    assert!(LumpedBeck::<f64, 8>::new(&spec, BeckConfig::new(&spec, f64::NAN, 0.05, 3)).is_err());
    assert!(LumpedBeck::<f64, 8>::new(&spec, BeckConfig::new(&spec, 1.0, -1.0, 3)).is_err());
}

#[test]
fn state_fits_in_2_kib_and_r_follows_sigma() {
    let n = core::mem::size_of::<SequentialBeck<f32, 11, 32>>();
    std::eprintln!(
        "size_of: SequentialBeck<f32, 11, 32> = {n}, <f32, 11, 16> = {}, LumpedBeck<f32, 16> = {}, \
         <f64, 11, 16> = {}, <f64, 11, 64> = {}, LumpedBeck<f64, 16> = {} bytes",
        core::mem::size_of::<SequentialBeck<f32, 11, 16>>(),
        core::mem::size_of::<LumpedBeck<f32, 16>>(),
        core::mem::size_of::<SequentialBeck<f64, 11, 16>>(),
        core::mem::size_of::<SequentialBeck<f64, 11, 64>>(),
        core::mem::size_of::<LumpedBeck<f64, 16>>(),
    );
    assert!(n <= 2048, "{n} bytes");
    let spec = drtp1();
    let r = |s: f64| choose_future_steps::<f64, 1, 64>(&spec, BeckConfig::new(&spec, 1.0, s, 1), 300.0, 5.0).unwrap();
    let (r1, r2) = (r(0.02), r(0.08));
    std::eprintln!("r(σ=0.02) = {r1}, r(σ=0.08) = {r2}");
    // Open-loop σ_q ∝ σ_T r^{-3/2} would give r ∝ σ_T^{2/3}, ×2.5 for ×4 in σ_T; the state feedback
    // (e ← e + Δt δq / C) takes noise back out, κ falls ≈ r^{-2} and r ∝ σ_T^{1/2} (×2 measured).
    // Band 1.6–3.2 covers both exponents; r must grow with σ_T.
    let ratio = r2 as f64 / r1 as f64;
    assert!((1.6..=3.2).contains(&ratio), "r {r1} → {r2}");
}

#[test]
fn known_leak_is_modelled_unknown_leak_biases() {
    // drtp1 with G = 0.02 W/K to a 250 K structure (h = G/A = 22 W/(m²K)): truth RK4 with the leak.
    let leaky = drtp1().with_leak(0.02, 250.0).unwrap();
    let q = |_t: f64| 800.0;
    let data = corrupt(&simulate(&leaky, &q, 1.0, 1500, 300.0), 0.05, 0.0, 7);
    let cfg = BeckConfig::new(&leaky, 1.0, 0.05, 10);
    let with = invert::<1, 16>(&leaky, cfg, &data, false);
    let without = invert::<1, 16>(&drtp1(), cfg, &data, false);
    let mean = |v: &[(f64, f64, f64, Flags)]| {
        let t: Vec<_> = v.iter().filter(|e| e.0 > 500.0).collect();
        t.iter().map(|e| e.1).sum::<f64>() / t.len() as f64
    };
    let (mw, mo) = (mean(&with), mean(&without));
    std::eprintln!("leak: modelled {mw:.2}, ignored {mo:.2} W/m²");
    // Modelled: unbiased to 3 standard errors of the mean (σ_q ≈ 2.3 W/m² over ~100 independent windows:
    // 0.7 W/m²) plus 1 W/m² for RK4-vs-backward-Euler model difference, rounded up to 2.
    assert!((mw - 800.0).abs() < 2.0, "{mw}");
    // Ignored: the estimate misses h (T − T_s) ≈ 22 · (T − 250) W/m², ≈ 500 W/m² at the T ≈ 273 K the leaky
    // plate settles to; 100 W/m² is a safe lower bound.
    assert!(800.0 - mo > 100.0, "{mo}");
}

#[test]
fn plate_estimator_picks_the_model() {
    let e1 = PlateEstimator::<f32>::new(&drtp1(), BeckConfig::new(&drtp1(), 1.0, 0.05, 5)).unwrap();
    let e2 = PlateEstimator::<f32>::new(&drtp2(), BeckConfig::new(&drtp2(), 2.0, 0.05, 5)).unwrap();
    assert!(matches!(e1, PlateEstimator::Lumped(_)));
    assert!(matches!(e2, PlateEstimator::Slab(_)));
    assert_eq!(e2.latency_s(), 9.0);
    assert!(core::mem::size_of::<PlateEstimator<f32>>() <= 2048);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    /// Arbitrary samples (NaN, ±∞, wild temperatures, backwards time) never panic and never yield a
    /// non-finite estimate.
    #[test]
    fn push_never_panics_or_leaks_nan(
        samples in proptest::collection::vec(
            (proptest::prelude::any::<f64>(), proptest::prelude::any::<f64>(), proptest::prelude::any::<bool>()),
            1..60,
        )
    ) {
        let spec = drtp2();
        let mut e = PlateEstimator::<f64>::new(&spec, BeckConfig::new(&spec, 1.0, 0.05, 3)).unwrap();
        let mut t = 0.0;
        for (dt, temp, smooth) in samples {
            // Half the samples are plausible (so estimates are produced), half arbitrary.
            let (ts, tk) = if smooth { t += 1.0; (t, 290.0 + (temp % 2.0).abs()) } else { (t + dt, temp) };
            let o = e.push(Sample { t_s: ts, temp_k: tk, front_k: Some(tk) });
            if let Some(est) = o.estimate {
                proptest::prop_assert!(est.absorbed_flux_w_m2.is_finite() && est.sigma_w_m2.is_finite());
            }
        }
    }
}
