//! The on-target scenario run on the host in f32, checked against the fixture's truth; and, when
//! `THERMATT_QEMU_LOG` names a log of the QEMU run (`firmware/check.sh` sets it), the target's printed results
//! against this host run.
//!
//! Tolerances:
//! * IHCP against truth: RMS ≤ 3 % of the 1518 W/m² peak after the first 60 s, per channel — the host
//!   `thermatt ihcp` replay's tolerance on the same fixture (SPEC §1: the method needs ≤ ±3 %).
//! * Solver against truth: rotation error ≤ 0.05°, the host f32 replay's tolerance (host-tests).
//! * Target against host: the same f32 code with the same `libm`; IEEE-754 single precision has no
//!   platform freedom here (no fused multiply-add contraction in Rust), so identical output is expected; the test
//!   allows 1e-3 W/m² and 1e-3° and reports the largest difference.
#![cfg(all(not(target_os = "none"), feature = "emulator"))]

mod common;

use thermatt_firmware::demo::{self, SolveCase, CASES, CHANNEL_OFFSET_SAMPLES};

fn truth() -> (Vec<f64>, Vec<f64>) {
    let text = include_str!("../../../fixtures/ihcp/drtp1_orbit.csv");
    let mut t = Vec::new();
    let mut q = Vec::new();
    for l in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        t.push(f[0]);
        q.push(f[2]);
    }
    (t, q)
}

fn host_ihcp_lines() -> (Vec<String>, Vec<demo::IhcpEvent>, demo::IhcpSummary) {
    let mut est = [None; demo::CHANNELS];
    let r = demo::ihcp_estimators_into(&mut est).unwrap();
    let mut lines = Vec::new();
    let mut events = Vec::new();
    let summary = demo::run_ihcp(&mut est, r, |e| {
        let mut s = String::new();
        demo::write_ihcp_line(&mut s, e).unwrap();
        lines.push(s);
        events.push(*e);
    })
    .unwrap();
    (lines, events, summary)
}

fn host_solve_lines() -> Vec<String> {
    let mut out = Vec::new();
    for spec in CASES {
        let mut slot = None;
        SolveCase::build_into(spec, &mut slot).unwrap();
        let case = slot.unwrap();
        assert_eq!(case.measured_w_m2, SolveCase::new(spec).unwrap().measured_w_m2);
        let cold = case.solve_cold(demo::COLD_RESTARTS, demo::SEED).unwrap();
        let warm = case.solve_warm(&case.warm_start().unwrap()).unwrap();
        for (mode, s) in [("cold", &cold), ("warm", &warm)] {
            let err = s.attitude.rotation_angle_to(&case.truth).to_degrees();
            assert!(err <= 0.05, "case {} {mode}: error {err}°", spec.name);
            let mut line = String::new();
            demo::write_solve_line(&mut line, &case, mode, s).unwrap();
            out.push(line);
        }
    }
    out
}

#[test]
fn ihcp_on_the_emulated_front_ends_meets_the_host_tolerance() {
    let (_, events, summary) = host_ihcp_lines();
    assert_eq!(summary.rounds, demo::ROUNDS as u64);
    assert_eq!(summary.missed, 0);
    assert_eq!(summary.channel_errors, 0);
    assert_eq!(summary.samples, (demo::ROUNDS * demo::CHANNELS) as u32);
    assert_eq!(summary.rejected, 0);
    let (t, q) = truth();
    for ch in 0..demo::CHANNELS {
        let offset_s = (ch * CHANNEL_OFFSET_SAMPLES) as f64 * 5.0;
        let (mut sum, mut n) = (0.0, 0);
        for e in events.iter().filter(|e| e.channel == ch && e.t_s > 60.0) {
            let tt = e.t_s + offset_s;
            let i = t.iter().position(|&ti| ti > tt).unwrap();
            let truth = 0.5 * (q[i - 1] + q[i]);
            sum += (f64::from(e.flux_w_m2) - truth).powi(2);
            n += 1;
        }
        let rms = (sum / n as f64).sqrt();
        println!(
            "channel {ch}: {n} estimates, RMS {rms:.2} W/m² (r = {})",
            summary.future_steps
        );
        assert!(n > 900, "{n}");
        assert!(rms <= 0.03 * 1518.0, "channel {ch}: RMS {rms}");
    }
}

#[test]
fn solver_cases_in_f32() {
    for l in host_solve_lines() {
        println!("{l}");
    }
}

fn field(line: &str, key: &str) -> f64 {
    line.split_whitespace()
        .find_map(|kv| kv.strip_prefix(key).and_then(|v| v.strip_prefix('=')))
        .unwrap_or_else(|| panic!("{key} missing in {line}"))
        .parse()
        .unwrap()
}

#[test]
fn qemu_output_matches_the_host_run() {
    let Some(log) = common::qemu_log("THERMATT_QEMU_LOG") else {
        return;
    };
    let target_ihcp: Vec<&str> = log.lines().filter(|l| l.starts_with("ihcp ")).collect();
    let target_solve: Vec<&str> = log.lines().filter(|l| l.starts_with("solve ")).collect();
    let (host_ihcp, _, _) = host_ihcp_lines();
    let host_solve = host_solve_lines();
    assert_eq!(target_ihcp.len(), host_ihcp.len(), "number of flux estimates");
    assert_eq!(target_solve.len(), host_solve.len(), "number of solutions");
    let (mut dq, mut identical) = (0.0f64, 0usize);
    for (a, b) in target_ihcp.iter().zip(&host_ihcp) {
        if a == b {
            identical += 1;
        }
        assert_eq!(field(a, "ch"), field(b, "ch"));
        assert_eq!(field(a, "t"), field(b, "t"));
        assert_eq!(field(a, "f"), field(b, "f"), "{a} vs {b}");
        dq = dq.max((field(a, "q") - field(b, "q")).abs());
    }
    let mut da = 0.0f64;
    for (a, b) in target_solve.iter().zip(&host_solve) {
        for k in ["pitch", "yaw", "roll"] {
            da = da.max((field(a, k) - field(b, k)).abs());
        }
        assert!(field(a, "err_deg") <= 0.05, "{a}");
    }
    println!(
        "QEMU vs host: {identical}/{} flux lines identical, max |Δq| = {dq:e} W/m²; max angle difference {da:e}°",
        host_ihcp.len()
    );
    assert!(dq <= 1e-3, "{dq}");
    assert!(da <= 1e-3, "{da}");
    assert!(log.lines().any(|l| l == "result ok"), "the run did not report success");
}
