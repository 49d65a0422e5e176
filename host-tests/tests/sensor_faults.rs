//! Sensor faults injected into a simulated pass (issue 11, `docs/RELIABILITY.md` "Sensor faults").
//!
//! The pass is the sunlit arc of the dissertation's case-2 orbit (`fixtures/passes/case2-orbit.toml`, the first
//! 1200 s from the ascending node, six ДРТП-1 plates, type K, σ_T = 0.05 °C, 0.01 °C quantum, 1 Hz, estimates
//! every 10 s). `simulate-pass`'s forward model makes the temperatures; the fault is then applied to the readings
//! of one sensor from `ONSET_S` on (test-only code, the CLI is unchanged), and `thermatt run`'s estimator runs
//! on them. The faulty sensor is the one with the largest mean absorbed flux after the onset (the one whose loss
//! matters most), picked from the simulation's truth. Statistics are over the estimates describing times
//! ≥ `ONSET_S` and compared with the fault-free run over the same window.
//!
//! `cargo test -p host-tests --test sensor_faults -- --nocapture` prints the table that `docs/RELIABILITY.md`
//! quotes.

use host_tests::fixtures_dir;
use std::collections::BTreeSet;
use thermatt::flux::Plate;
use thermatt::sensor::material::ZERO_CELSIUS_K;
use thermatt::thermocouple::ThermocoupleType;
use thermatt_cli::commands::run::{run_pass_on_temperatures, RunOutput};
use thermatt_cli::commands::simulate_pass::{simulate_with_plates, PassFile, SimRow};
use thermatt_cli::commands::simulate_sensor::Gauss;

/// Fault onset (s): well after the inverse solvers' warm-up, 2 (2r + 1) Δt = 42 s.
const ONSET_S: f64 = 100.0;
/// The sunlit arc (s): the shadow starts near u = 85°, about 1300 s after the node.
const DURATION_S: f64 = 1200.0;
/// Where the shorted pair forms its junction: the harness at the front end (°C).
const HARNESS_C: f64 = 20.0;
/// The front end's cold-junction temperature (°C), and what a failed cold-junction sensor reads instead.
const COLD_JUNCTION_C: f64 = 20.0;
const FAILED_COLD_JUNCTION_C: f64 = 0.0;
/// An open type K thermocouple with upscale burn-out detection reads the top of the range (°C).
const OPEN_FULL_SCALE_C: f64 = 1372.0;
/// Spikes: one sample in `SPIKE_EVERY`, alternating sign.
const SPIKE_EVERY: usize = 37;

#[derive(Debug, Clone, Copy)]
enum Fault {
    None,
    /// The reading is NaN (a front end that flags an open circuit).
    OpenNan,
    /// The reading is the top of the range (upscale burn-out current).
    OpenFullScale,
    /// The pair is shorted at the front end: it reads the harness temperature, with the same noise.
    Short,
    /// The reading freezes, bit-identical, at its value at the onset.
    Stuck,
    /// An offset growing at this rate (K/s) from the onset.
    Drift(f64),
    /// Single-sample spikes of this height (K).
    Spikes(f64),
    /// The channel's cold-junction sensor reads `FAILED_COLD_JUNCTION_C` instead of the true one.
    ColdJunction,
    /// As `ColdJunction`, for a cold junction shared by all six channels (one front end).
    ColdJunctionShared,
    /// The coating's A_S is larger by this much than the estimator assumes, over the whole pass.
    Coating(f64),
}

impl Fault {
    fn label(self) -> String {
        match self {
            Fault::None => "none (baseline)".into(),
            Fault::OpenNan => "open TC, reads NaN".into(),
            Fault::OpenFullScale => format!("open TC, reads full scale ({OPEN_FULL_SCALE_C} °C)"),
            Fault::Short => format!("short at the front end (reads {HARNESS_C} °C)"),
            Fault::Stuck => "stuck (bit-identical)".into(),
            Fault::Drift(r) => format!("drift {r} K/s ({:.0} K/h)", r * 3600.0),
            Fault::Spikes(h) => format!("spikes ±{h} K, 1 in {SPIKE_EVERY}"),
            Fault::ColdJunction => {
                format!("cold junction reads {FAILED_COLD_JUNCTION_C} °C (true {COLD_JUNCTION_C} °C), one channel")
            }
            Fault::ColdJunctionShared => "the same, cold junction shared by all six".into(),
            Fault::Coating(d) => format!("coating A_S +{d} (0.96 → {:.2})", 0.96 + d),
        }
    }
}

#[derive(Debug, Clone)]
struct Metrics {
    label: String,
    epochs: usize,
    failed: usize,
    sunlit_p50_deg: f64,
    sunlit_p95_deg: f64,
    sunlit_max_deg: f64,
    /// Fraction of the estimates in which the faulty channel was excluded for a fault.
    excluded_fraction: f64,
    /// Fraction flagged in any way: failed, ambiguous, or any channel excluded for a fault.
    flagged_fraction: f64,
    /// Time from the onset to the first estimate that excludes the faulty channel (s of estimate time).
    first_exclusion_s: Option<f64>,
    reasons: BTreeSet<String>,
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((p / 100.0) * (v.len() - 1) as f64).round() as usize]
}

fn base_pass() -> PassFile {
    let mut p = PassFile::load(&fixtures_dir().join("passes").join("case2-orbit.toml")).unwrap();
    p.duration_s = DURATION_S;
    p
}

/// The layout's sensor with the largest mean absorbed flux after the onset.
fn most_loaded_sensor(rows: &[SimRow]) -> usize {
    let n = rows[0].fluxes_w_m2.len();
    let mean = |m: usize| {
        rows.iter()
            .filter(|r| r.t_s >= ONSET_S)
            .map(|r| r.fluxes_w_m2[m])
            .sum::<f64>()
    };
    (0..n).max_by(|&a, &b| mean(a).total_cmp(&mean(b))).unwrap()
}

/// The reading a type K front end reports for a junction at `t_k` when its cold-junction sensor reads
/// `cj_read_c` while the terminals sit at `COLD_JUNCTION_C`: E_meas = E(t) − E(t_cj), then compensation with
/// the wrong t_cj (NIST ITS-90 functions of `thermatt::thermocouple`).
fn with_failed_cold_junction(t_k: f64, cj_read_c: f64) -> f64 {
    let k = ThermocoupleType::K;
    let e_meas = k.emf_mv(t_k - ZERO_CELSIUS_K).unwrap() - k.emf_mv(COLD_JUNCTION_C).unwrap();
    k.compensated_temperature_c(e_meas, cj_read_c).unwrap() + ZERO_CELSIUS_K
}

fn run(fault: Fault) -> (Metrics, usize) {
    let pass = base_pass();
    let names: Vec<String> = pass.layout().unwrap().into_iter().map(|(n, _)| n).collect();
    let nominal = pass.plates().unwrap();
    // The sensor choice is made on the fault-free truth, so that every case degrades the same sensor.
    let clean = simulate_with_plates(&pass, &nominal, &mut |_, _| {}).unwrap();
    let m = most_loaded_sensor(&clean);
    let mut rows = match fault {
        Fault::Coating(d) => {
            let mut plates = nominal.clone();
            let p = plates[m];
            plates[m] = Plate::new(p.normal_body(), p.absorptivity() + d, p.emissivity()).unwrap();
            simulate_with_plates(&pass, &plates, &mut |_, _| {}).unwrap()
        }
        _ => clean,
    };
    let mut gauss = Gauss::new(0x5eed);
    let q = pass.noise.quantum_c;
    let quantise = |v: f64| if q > 0.0 { (v / q).round() * q } else { v };
    let mut frozen = None;
    for (k, r) in rows.iter_mut().enumerate().filter(|(_, r)| r.t_s >= ONSET_S) {
        let y = &mut r.temps_k[m];
        let age = r.t_s - ONSET_S;
        match fault {
            Fault::None | Fault::Coating(_) => {}
            Fault::OpenNan => *y = f64::NAN,
            Fault::OpenFullScale => *y = OPEN_FULL_SCALE_C + ZERO_CELSIUS_K,
            Fault::Short => {
                *y = quantise(HARNESS_C + pass.noise.sigma_c * gauss.normal()) + ZERO_CELSIUS_K;
            }
            Fault::Stuck => *y = *frozen.get_or_insert(*y),
            Fault::Drift(rate) => *y += rate * age,
            Fault::Spikes(h) => {
                let (n, rest) = (k / SPIKE_EVERY, k % SPIKE_EVERY);
                if rest == 0 {
                    *y += if n & 1 == 0 { h } else { -h };
                }
            }
            Fault::ColdJunction => *y = with_failed_cold_junction(*y, FAILED_COLD_JUNCTION_C),
            Fault::ColdJunctionShared => {
                for t in r.temps_k.iter_mut() {
                    *t = with_failed_cold_junction(*t, FAILED_COLD_JUNCTION_C);
                }
            }
        }
    }
    let times: Vec<f64> = rows.iter().map(|r| r.t_s).collect();
    let temps: Vec<Vec<f64>> = rows.into_iter().map(|r| r.temps_k).collect();
    let out = run_pass_on_temperatures(&pass, &times, &temps, &mut |_, _, _| {}).unwrap();
    (metrics(fault.label(), &out, &names[m]), m)
}

fn metrics(label: String, out: &RunOutput, faulty: &str) -> Metrics {
    // The per-epoch CSV rows are in the same order as the records; column 11 lists `name:reason` exclusions.
    let lines: Vec<&str> = out.csv.lines().skip(1).collect();
    assert_eq!(lines.len(), out.records.len());
    let (mut sunlit, mut epochs, mut failed, mut excluded, mut flagged) = (Vec::new(), 0, 0, 0, 0);
    let mut first = None;
    let mut reasons = BTreeSet::new();
    for (r, line) in out.records.iter().zip(&lines) {
        if r.t_s < ONSET_S {
            continue;
        }
        epochs += 1;
        failed += usize::from(r.failed);
        let col = line.split(',').nth(11).unwrap_or("");
        let mine: Vec<&str> = col
            .split(';')
            .filter_map(|x| x.strip_prefix(faulty).and_then(|x| x.strip_prefix(':')))
            .filter(|reason| !matches!(*reason, "warmup" | "no-data" | "not-yet-estimated" | "too-old"))
            .collect();
        // A failed estimate names the exclusions in its error text instead.
        let failed_names_it = r.failed && line.contains("not enough sensors");
        if !mine.is_empty() || failed_names_it {
            excluded += 1;
            first.get_or_insert(r.t_s - ONSET_S);
            reasons.extend(mine.iter().map(|s| s.to_string()));
        }
        if r.failed || r.ambiguous || r.faulted > 0 {
            flagged += 1;
        }
        if let (false, Some(e)) = (r.in_shadow, r.error_deg) {
            sunlit.push(e);
        }
    }
    assert!(sunlit.iter().all(|e| e.is_finite()), "{label}: non-finite error");
    let max = sunlit.iter().copied().fold(f64::NAN, f64::max);
    Metrics {
        label,
        epochs,
        failed,
        sunlit_p50_deg: percentile(&mut sunlit.clone(), 50.0),
        sunlit_p95_deg: percentile(&mut sunlit, 95.0),
        sunlit_max_deg: max,
        excluded_fraction: excluded as f64 / epochs.max(1) as f64,
        flagged_fraction: flagged as f64 / epochs.max(1) as f64,
        first_exclusion_s: first,
        reasons,
    }
}

fn table_row(m: &Metrics) -> String {
    format!(
        "| {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.0} % | {:.0} % | {} | {} |",
        m.label,
        m.epochs,
        m.failed,
        m.sunlit_p50_deg,
        m.sunlit_p95_deg,
        m.sunlit_max_deg,
        100.0 * m.excluded_fraction,
        100.0 * m.flagged_fraction,
        m.first_exclusion_s.map_or("—".to_string(), |s| format!("{s:.0} s")),
        if m.reasons.is_empty() {
            "—".to_string()
        } else {
            m.reasons.iter().cloned().collect::<Vec<_>>().join(", ")
        },
    )
}

/// Runs the cases on both cores.
fn run_all(faults: &[Fault]) -> Vec<(Metrics, usize)> {
    let mut out: Vec<Option<(Metrics, usize)>> = vec![None; faults.len()];
    std::thread::scope(|s| {
        let (even, odd): (Vec<_>, Vec<_>) = out.iter_mut().zip(faults).enumerate().partition(|(i, _)| i % 2 == 0);
        for half in [even, odd] {
            s.spawn(move || {
                for (_, (slot, f)) in half {
                    *slot = Some(run(*f));
                }
            });
        }
    });
    out.into_iter().map(Option::unwrap).collect()
}

#[test]
fn sensor_faults_detection_and_effect() {
    let faults = [
        Fault::None,
        Fault::OpenNan,
        Fault::OpenFullScale,
        Fault::Short,
        Fault::Stuck,
        Fault::Drift(0.001),
        Fault::Drift(0.003),
        Fault::Drift(0.01),
        Fault::Spikes(30.0),
        Fault::Spikes(1.0),
        Fault::ColdJunction,
        Fault::ColdJunctionShared,
        Fault::Coating(0.01),
        Fault::Coating(0.02),
        Fault::Coating(0.04),
    ];
    let results = run_all(&faults);
    let sensor = results[0].1;
    println!("faulty sensor: index {sensor}; statistics over estimates at t ≥ {ONSET_S} s");
    println!("| fault | estimates | failed | p50 (°) | p95 (°) | max (°) | faulty channel excluded | any flag | first exclusion after onset | exclusion reasons |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (m, _) in &results {
        println!("{}", table_row(m));
    }
    let by = |f: &str| &results.iter().find(|(m, _)| m.label.starts_with(f)).unwrap().0;
    let base = by("none");
    assert!(results.iter().all(|(_, s)| *s == sensor));
    assert!(base.epochs >= 100);
    assert_eq!(base.failed, 0);
    assert!(base.sunlit_p95_deg <= 3.0, "baseline p95 {}", base.sunlit_p95_deg);
    assert!(
        base.excluded_fraction < 0.05,
        "baseline excludes the sensor {}",
        base.excluded_fraction
    );
    for (m, _) in &results[..results.len()] {
        if !m.label.starts_with("the same") {
            // One faulty sensor of six never costs an estimate: five still span three dimensions.
            assert_eq!(m.failed, 0, "{}: {} failed estimates", m.label, m.failed);
        }
    }

    // Detected faults. Tolerance on accuracy: the sunlit requirement (p95 ≤ 3°, docs/ESTIMATOR.md), which
    // the fault-free run meets; the remaining five sensors must still meet it.
    for (label, reason) in [
        ("open TC, reads NaN", "non-finite"),
        ("open TC, reads full scale", "out-of-range"),
        ("stuck", "stuck"),
    ] {
        let m = by(label);
        // Open: rejected from the first faulty sample. Stuck: after `stuck_samples` (10) identical readings,
        // i.e. 10 s, less than the inverse solver's lag (r − ½) Δt = 9.5 s plus one estimate interval (10 s);
        // so the first estimate describing a time after the onset already excludes it.
        let every = base_pass().estimator.estimate_every_s;
        assert!(
            m.first_exclusion_s.is_some_and(|s| s < every),
            "{label}: first exclusion {:?}",
            m.first_exclusion_s
        );
        assert!(
            m.excluded_fraction >= 0.95,
            "{label}: excluded in {}",
            m.excluded_fraction
        );
        assert!(m.reasons.contains(reason), "{label}: {:?}", m.reasons);
        assert!(m.sunlit_p95_deg <= 3.0, "{label}: p95 {}", m.sunlit_p95_deg);
    }
    // A short reads the harness: an impossible step first, then (after the inverse solver re-initialises on the
    // new level) a flux the other five contradict, caught by the outlier test.
    let short = by("short");
    assert!(
        short.excluded_fraction >= 0.9,
        "short excluded in {}",
        short.excluded_fraction
    );
    assert!(short.reasons.contains("impossible-step"), "{:?}", short.reasons);
    assert!(short.sunlit_p95_deg <= 3.0, "short p95 {}", short.sunlit_p95_deg);
    // Large spikes are each rejected (and hold the channel out for the recovery samples); small ones pass the
    // step test and only add noise. Both keep the requirement.
    let big = by("spikes ±30");
    assert!(
        big.reasons.contains("impossible-step") && big.excluded_fraction > 0.1,
        "{big:?}"
    );
    assert!(big.sunlit_p95_deg <= 3.0, "spikes p95 {}", big.sunlit_p95_deg);
    assert!(by("spikes ±1 ").sunlit_p95_deg <= 3.0);

    // Undetected faults: their effect grows with their size (the numbers are in docs/RELIABILITY.md). The
    // largest of each clearly exceeds the baseline: more than twice its p95.
    for family in ["drift", "coating"] {
        let ms: Vec<&Metrics> = results
            .iter()
            .map(|(m, _)| m)
            .filter(|m| m.label.starts_with(family))
            .collect();
        assert!(ms.len() >= 3);
        for w in ms.windows(2) {
            assert!(
                w[1].sunlit_p50_deg > w[0].sunlit_p50_deg,
                "{family}: {} then {}",
                w[0].label,
                w[1].label
            );
        }
        let worst = ms[ms.len() - 1];
        assert!(
            worst.sunlit_p95_deg > 2.0 * base.sunlit_p95_deg,
            "{}: p95 {}",
            worst.label,
            worst.sunlit_p95_deg
        );
    }
    // A failed cold junction shifts the reading by ≈ 20 K at once: the step is rejected, the inverse solver
    // re-initialises after 8 rejections, and the biased channel is used again (documented limitation: the bias
    // is inside the outlier test's 6 σ with its 5 % model uncertainty). Shared by all channels, no channel
    // disagrees with the others.
    let cj = by("cold junction reads");
    assert!(cj.reasons.contains("impossible-step"), "{:?}", cj.reasons);
    assert!(cj.sunlit_p50_deg > 2.0 * base.sunlit_p50_deg, "{cj:?}");
    let shared = by("the same");
    assert!(shared.sunlit_p50_deg > cj.sunlit_p50_deg, "{shared:?}");
}
