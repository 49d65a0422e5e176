//! The IHCP studies behind `docs/IHCP.md`: the §3.2.1 reproduction and the noise-versus-lag sweep.
//!
//! Run from the repository root: `cargo run --release -p thermatt-cli --example ihcp_study`. Writes CSV series
//! to `docs/ihcp/` (plotted by `docs/ihcp/plot_ihcp.py`) and prints the Markdown tables pasted into the doc.
#![allow(missing_docs)]

use core::fmt::Write as _;
use thermatt::ihcp::{choose_future_steps, BeckConfig, Sample, SequentialBeck};
use thermatt::sensor::material::ZERO_CELSIUS_K;
use thermatt::sensor::{drtp1, drtp2, SensorSpec, STEFAN_BOLTZMANN_W_M2K4};
use thermatt_cli::commands::simulate_sensor::{simulate, Gauss};
use thermatt_cli::ihcp_batch::tikhonov;

const OUT: &str = "docs/ihcp";
const R_MAX: usize = 64;

/// The §3.2.1 flux history (Fig. 3.19 is not in the text we have; this stands in for it): quiet, a ramp to a
/// plateau, a slow decline, a second short pulse, over 3000 s.
fn q321(t: f64) -> f64 {
    if t < 200.0 {
        100.0
    } else if t < 700.0 {
        100.0 + 1100.0 * (t - 200.0) / 500.0
    } else if t < 1500.0 {
        1200.0
    } else if t < 2200.0 {
        1200.0 - 900.0 * (t - 1500.0) / 700.0
    } else if t < 2500.0 {
        300.0 + 500.0 * ((t - 2200.0) / 300.0 * core::f64::consts::PI).sin()
    } else {
        300.0
    }
}

fn online<const N: usize>(
    spec: &SensorSpec,
    t: &[f64],
    y_k: &[f64],
    sigma: f64,
    target: f64,
) -> (Vec<(f64, f64, f64)>, usize) {
    let dt = t[1] - t[0];
    let mut cfg = BeckConfig::new(spec, dt, sigma.max(1e-4), 1);
    cfg.use_front = false;
    let r = choose_future_steps::<f64, N, R_MAX>(spec, cfg, y_k[0], target).unwrap();
    cfg.future_steps = r;
    let mut est = SequentialBeck::<f64, N, R_MAX>::new(spec, cfg).unwrap();
    let mut out = Vec::new();
    for (&ti, &yi) in t.iter().zip(y_k) {
        let o = est.push(Sample::new(ti, yi));
        if let Some(e) = o.estimate {
            out.push((e.t_s(), e.absorbed_flux_w_m2, e.sigma_w_m2));
        }
    }
    (out, r)
}

struct Metrics {
    delta_q: f64,
    rms: f64,
    peak: f64,
}

/// (4.5) δq = ‖q − q̄‖_L2 / ‖q̄‖_L2 and RMS/peak, over estimates with t ≥ `from` (q̄ = interval mean of truth).
fn metrics(est: &[(f64, f64)], truth: &dyn Fn(f64) -> f64, dt: f64, from: f64) -> Metrics {
    let (mut se, mut sq, mut peak, mut n) = (0.0, 0.0, 0.0f64, 0);
    for &(t, q) in est.iter().filter(|e| e.0 >= from) {
        let qt = 0.5 * (truth(t - dt / 2.0) + truth(t + dt / 2.0));
        se += (q - qt).powi(2);
        sq += qt * qt;
        peak = peak.max((q - qt).abs());
        n += 1;
    }
    Metrics {
        delta_q: (se / sq).sqrt(),
        rms: (se / n as f64).sqrt(),
        peak,
    }
}

fn study_321(md: &mut String) {
    let spec = drtp2();
    let dt = 5.0;
    let n = 601;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    let q: Vec<f64> = t.iter().map(|&x| q321(x)).collect();
    let t0 = ZERO_CELSIUS_K + 20.0;
    let clean = simulate(&spec, &t, &q, t0, 0.0).unwrap();
    let leak = simulate(&spec, &t, &q, t0, 0.1).unwrap();
    let back: Vec<f64> = clean.iter().map(|p| p.0).collect();
    let back_leak: Vec<f64> = leak.iter().map(|p| p.0).collect();
    // (4.1): f = f̄ (1 + ϖ δ) on the reading in °C (the thermocouple's own scale).
    let noisy = |delta: f64, seed: u64| -> (Vec<f64>, f64) {
        let mut g = Gauss::new(seed);
        let y: Vec<f64> = back
            .iter()
            .map(|&b| {
                let c = b - ZERO_CELSIUS_K;
                c * (1.0 + g.normal() * delta) + ZERO_CELSIUS_K
            })
            .collect();
        // The noise is heteroscedastic (σ_i = δ f̄_i); the discrepancy principle needs the RMS level.
        let ms_c = back.iter().map(|b| (b - ZERO_CELSIUS_K).powi(2)).sum::<f64>() / n as f64;
        (y, delta * ms_c.sqrt())
    };
    let (y5, s5) = noisy(0.05, 5);
    let (y10, s10) = noisy(0.10, 10);
    let c_biased = SensorSpec {
        material: spec.material.biased(1.1, 1.0),
        ..spec
    };
    let l_biased = SensorSpec {
        material: spec.material.biased(1.0, 1.1),
        ..spec
    };
    // Noise-free runs use a nominal σ = 0.01 K (r and α need a σ); noisy runs use the mean δ·f̄.
    let cases: Vec<(&str, SensorSpec, &Vec<f64>, f64)> = vec![
        ("exact data", spec, &back, 0.01),
        ("noise δ = 5 %", spec, &y5, s5),
        ("noise δ = 10 %", spec, &y10, s10),
        ("C(T) +10 % in the inverse model", c_biased, &back, 0.01),
        ("λ(T) +10 % in the inverse model", l_biased, &back, 0.01),
        ("leak 10 % of q through the back face", spec, &back_leak, 0.01),
    ];
    let _ = writeln!(md, "| case | σ_T used (K) | online r | online δq (4.5) | online RMS / peak (W/m²) | batch α | batch δq | batch RMS / peak (W/m²) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
    let mut series = String::from("case,time_s,true_w_m2,online_w_m2,batch_w_m2\n");
    for (ci, (name, model_spec, y, sigma)) in cases.iter().enumerate() {
        let (on, r) = online::<11>(model_spec, &t, y, *sigma, 10.0);
        let on2: Vec<(f64, f64)> = on.iter().map(|e| (e.0, e.1)).collect();
        let mo = metrics(&on2, &q321, dt, 300.0);
        let b = tikhonov(model_spec, &t, y, *sigma).unwrap();
        let bt: Vec<(f64, f64)> = b
            .flux_w_m2
            .iter()
            .enumerate()
            .map(|(k, &v)| (t[k] + dt / 2.0, v))
            .collect();
        let mb = metrics(&bt, &q321, dt, 300.0);
        let _ = writeln!(
            md,
            "| {name} | {sigma:.2} | {r} | {:.3} | {:.1} / {:.1} | {:.2e} | {:.3} | {:.1} / {:.1} |",
            mo.delta_q, mo.rms, mo.peak, b.alpha, mb.delta_q, mb.rms, mb.peak
        );
        for (k, &(tb, qb)) in bt.iter().enumerate() {
            let qo = on2.get(k).map(|e| e.1).unwrap_or(f64::NAN);
            let _ = writeln!(
                series,
                "{ci},{tb},{},{qo},{qb}",
                0.5 * (q321(tb - dt / 2.0) + q321(tb + dt / 2.0))
            );
        }
        if *name == "C(T) +10 % in the inverse model" || name.starts_with("leak") {
            // First-order propagation: C bias δ → Δq = δ (q − εσT⁴ − ...) = δ C dT/dt; leak → Δq = −0.1 q.
            let es = spec.coating.emissivity * STEFAN_BOLTZMANN_W_M2K4;
            let mut s_obs = 0.0;
            let mut s_diff = 0.0;
            for (k, &(tb, qb)) in bt.iter().enumerate().filter(|e| e.1 .0 > 300.0) {
                let qt = 0.5 * (q321(tb - dt / 2.0) + q321(tb + dt / 2.0));
                let tf = 0.5 * (clean[k].1 + clean[k + 1].1);
                let pred = if name.starts_with("leak") {
                    -0.1 * qt
                } else {
                    0.1 * (qt - es * tf.powi(4))
                };
                s_obs += (qb - qt).powi(2);
                s_diff += (qb - qt - pred).powi(2);
            }
            let _ =
                writeln!(
                md,
                "|   ↳ first-order prediction ({}) explains the batch error: residual {:.1} % of it | | | | | | | |",
                if name.starts_with("leak") { "Δq = −0.1 q" } else { "Δq = 0.1 (q − εσT⁴) = 0.1 C dT/dτ" },
                100.0 * (s_diff / s_obs).sqrt()
            );
        }
    }
    std::fs::write(format!("{OUT}/s321_series.csv"), series).unwrap();
}

fn sweep(md: &mut String) {
    let _ = writeln!(md, "| sensor | flux | Δt (s) | σ_T (K) | r | latency (r−½)Δt (s) | σ_q predicted (W/m²) | RMS (W/m²) | peak (W/m²) | step 50 % lag (s) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    let step = |t: f64| if t < 400.0 { 0.0 } else { 1000.0 };
    let tri = |t: f64| {
        if !(100.0..=500.0).contains(&t) {
            0.0
        } else if t < 300.0 {
            5.0 * (t - 100.0)
        } else {
            5.0 * (500.0 - t)
        }
    };
    let orbit = |t: f64| {
        let ph = (t % 5400.0) / 5400.0;
        0.92 * 230.0
            + if ph < 0.62 {
                0.96 * 1361.0 * (core::f64::consts::PI * ph / 0.62).sin()
            } else {
                0.0
            }
    };
    type Flux<'a> = (&'a str, &'a dyn Fn(f64) -> f64, f64);
    let fluxes: [Flux; 3] = [
        ("step", &step, 900.0),
        ("triangle", &tri, 700.0),
        ("orbit", &orbit, 6500.0),
    ];
    for (sname, spec, dt) in [("drtp1", drtp1(), 1.0), ("drtp2", drtp2(), 2.0)] {
        for &(fname, f, dur) in &fluxes {
            let dtf = if fname == "orbit" { 10.0 } else { dt };
            let n = (dur / dtf) as usize + 1;
            let t: Vec<f64> = (0..n).map(|i| i as f64 * dtf).collect();
            let q: Vec<f64> = t.iter().map(|&x| f(x)).collect();
            let clean = simulate(&spec, &t, &q, 280.0, 0.0).unwrap();
            for (si, sigma) in [0.01, 0.02, 0.05, 0.1, 0.2].into_iter().enumerate() {
                let mut g = Gauss::new(100 + si as u64);
                let quantum = 0.01;
                let y: Vec<f64> = clean
                    .iter()
                    .map(|p| ((p.0 + sigma * g.normal()) / quantum).round() * quantum)
                    .collect();
                let s_eff = (sigma * sigma + quantum * quantum / 12.0).sqrt();
                let (est, r) = if sname == "drtp1" {
                    online::<1>(&spec, &t, &y, s_eff, 5.0)
                } else {
                    online::<11>(&spec, &t, &y, s_eff, 5.0)
                };
                let e2: Vec<(f64, f64)> = est.iter().map(|e| (e.0, e.1)).collect();
                // Step rows: RMS/peak outside ±2 r Δt of the discontinuity (no method resolves a jump).
                let e2: Vec<(f64, f64)> = if fname == "step" {
                    let w = 2.0 * r as f64 * dtf;
                    e2.into_iter().filter(|e| (e.0 - 400.0).abs() > w).collect()
                } else {
                    e2
                };
                let m = metrics(&e2, f, dtf, 60.0);
                let lag = if fname == "step" {
                    est.iter()
                        .find(|e| e.1 > 500.0)
                        .map(|e| format!("{:+.1}", e.0 - 400.0))
                        .unwrap_or("–".into())
                } else {
                    "".into()
                };
                let sig = est.last().map(|e| e.2).unwrap_or(f64::NAN);
                let _ = writeln!(
                    md,
                    "| {sname} | {fname} | {dtf} | {sigma} | {r} | {:.1} | {sig:.1} | {:.1} | {:.1} | {lag} |",
                    (r as f64 - 0.5) * dtf,
                    m.rms,
                    m.peak
                );
                if si == 2 {
                    let mut s = String::from("time_s,true_w_m2,online_w_m2,sigma_w_m2\n");
                    for e in &est {
                        let _ = writeln!(
                            s,
                            "{},{},{},{}",
                            e.0,
                            0.5 * (f(e.0 - dtf / 2.0) + f(e.0 + dtf / 2.0)),
                            e.1,
                            e.2
                        );
                    }
                    std::fs::write(format!("{OUT}/sweep_{sname}_{fname}.csv"), s).unwrap();
                }
            }
        }
    }
}

/// Online versus batch at a realistic noise level (ДРТП-2, back thermocouple, triangle and orbit).
fn online_vs_batch(md: &mut String) {
    let _ = writeln!(
        md,
        "| flux | Δt (s) | σ_T (K) | online r | online RMS / peak (W/m²) | batch RMS / peak (W/m²) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    let spec = drtp2();
    let tri = |t: f64| {
        if !(100.0..=500.0).contains(&t) {
            0.0
        } else if t < 300.0 {
            5.0 * (t - 100.0)
        } else {
            5.0 * (500.0 - t)
        }
    };
    let orbit = |t: f64| {
        let ph = (t % 5400.0) / 5400.0;
        0.92 * 230.0
            + if ph < 0.62 {
                0.96 * 1361.0 * (core::f64::consts::PI * ph / 0.62).sin()
            } else {
                0.0
            }
    };
    type Flux<'a> = (&'a str, &'a dyn Fn(f64) -> f64, f64, f64);
    let cases: [Flux; 2] = [("triangle", &tri, 2.0, 700.0), ("orbit", &orbit, 10.0, 6500.0)];
    for (name, f, dt, dur) in cases {
        let n = (dur / dt) as usize + 1;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
        let q: Vec<f64> = t.iter().map(|&x| f(x)).collect();
        let clean = simulate(&spec, &t, &q, 280.0, 0.0).unwrap();
        for sigma in [0.02, 0.1] {
            let mut g = Gauss::new(7);
            let y: Vec<f64> = clean.iter().map(|p| p.0 + sigma * g.normal()).collect();
            let (on, r) = online::<11>(&spec, &t, &y, sigma, 5.0);
            let on2: Vec<(f64, f64)> = on.iter().map(|e| (e.0, e.1)).collect();
            let mo = metrics(&on2, f, dt, 60.0);
            let b = tikhonov(&spec, &t, &y, sigma).unwrap();
            let bt: Vec<(f64, f64)> = b
                .flux_w_m2
                .iter()
                .enumerate()
                .map(|(k, &v)| (t[k] + dt / 2.0, v))
                .collect();
            let mb = metrics(&bt, f, dt, 60.0);
            let _ = writeln!(
                md,
                "| {name} | {dt} | {sigma} | {r} | {:.1} / {:.1} | {:.1} / {:.1} |",
                mo.rms, mo.peak, mb.rms, mb.peak
            );
        }
    }
}

fn main() {
    std::fs::create_dir_all(OUT).unwrap();
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## §3.2.1 reproduction (ДРТП-2, 3 mm OTM-931, Δt = 5 s, back thermocouple)\n"
    );
    study_321(&mut md);
    let _ = writeln!(
        md,
        "\n## Online versus batch at realistic noise (ДРТП-2, back thermocouple)\n"
    );
    online_vs_batch(&mut md);
    let _ = writeln!(
        md,
        "\n## Noise-versus-lag sweep (quantum 0.01 K, r chosen for σ_q ≤ 5 W/m²)\n"
    );
    sweep(&mut md);
    // Diffusion times d²/a at 20 °C.
    for (name, spec) in [("drtp1", drtp1()), ("drtp2", drtp2())] {
        let m = spec.material;
        let a = m.conductivity_w_mk(293.15f64) / m.heat_capacity_j_m3k(293.15f64);
        let _ = writeln!(
            md,
            "\n{name}: a = {a:.3e} m²/s, d²/a = {:.4} s",
            spec.thickness_m.powi(2) / a
        );
    }
    print!("{md}");
    std::fs::write(format!("{OUT}/tables.md"), md).unwrap();
}
