//! The real pipeline (emulated MAX31856 ×6 → driver → acquisition → `Estimator<f32>`) on the case-2 window, run
//! on the host in f32 and checked against the pass's truth; and, when `THERMATT_QEMU_ESTIMATOR_LOG` names a log
//! of the QEMU run of `thermatt-qemu-estimator` (`firmware/check.sh` sets it), the target's printed estimates
//! against this host run.
//!
//! Tolerances against the truth (the host end-to-end run's, `host-tests/tests/estimator_passes.rs`): sunlit p95
//! rotation error ≤ 3° and p50 ≤ 1.5°; shadow p95 pitch/roll (nadir) error ≤ 3°; yaw not determined in shadow.
//! The window (pass time 0–1500 s) is the host test's sunlit arc (the first 1200 s+) plus 200 s of shadow; as the
//! host's `sunlit_p95_away_from_transitions`, the percentiles leave out estimates within 2 (r + 1) Δt = 22 s of
//! the shadow entry at 1300 s, where the inverse solvers' window straddles the step; those are reported, not
//! bounded (the 200 s shadow arc has only ≈ 18 estimates, so two transition estimates would be its p95).
//!
//! Target against host: the same f32 code and `libm`; the printed lines (every float as its IEEE-754 bits) must be
//! identical, instruction counts aside.
#![cfg(all(not(target_os = "none"), feature = "emulator"))]

mod common;

use thermatt::frames::Attitude;
use thermatt_firmware::demo::{self, EstimateEvent};

const SHADOW_ENTRY_S: f64 = 1300.0;
const TRANSITION_S: f64 = 2.0 * (demo::PASS_FUTURE_STEPS as f64 + 1.0);

fn host_run() -> (Vec<String>, Vec<EstimateEvent>, demo::EstimatorSummary) {
    let mut slots = [None; demo::CHANNELS];
    let est = &mut demo::case2_estimator(&mut slots).unwrap();
    let mut lines = Vec::new();
    let mut events = Vec::new();
    let mut event = EstimateEvent::EMPTY;
    let summary = demo::run_estimator(est, &mut event, &mut || 0, &mut |e| {
        let mut s = String::new();
        demo::write_estimate_line(&mut s, e).unwrap();
        lines.push(s);
        events.push(*e);
    })
    .unwrap();
    (lines, events, summary)
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let k = ((p * (v.len() - 1) as f64).round() as usize).min(v.len() - 1);
    v[k]
}

fn nadir_error_deg(a: &Attitude<f64>, b: &Attitude<f64>) -> f64 {
    let (ma, mb) = (a.matrix_a(), b.matrix_a());
    ma.column(1).dot(&mb.column(1)).clamp(-1.0, 1.0).acos().to_degrees()
}

#[test]
fn pipeline_estimates_match_the_pass_truth() {
    let (_, events, summary) = host_run();
    assert_eq!(summary.rounds, demo::WINDOW_ROUNDS as u64);
    assert_eq!((summary.missed, summary.channel_errors, summary.rejected), (0, 0, 0));
    assert_eq!(summary.samples, 6 * demo::WINDOW_ROUNDS as u32);
    let [p, y, r] = demo::PASS_TRUTH_DEG.map(f64::from);
    let truth = Attitude::<f64>::from_degrees(p, y, r).unwrap();
    let provider = demo::case2_provider().unwrap();
    let (mut sunlit, mut shadow, mut transition) = (Vec::new(), Vec::new(), Vec::new());
    let mut warmup = 0;
    for e in &events {
        let Ok(x) = &e.result else {
            // Only the inverse solvers' warm-up (2 (2r + 1) Δt = 42 s after the first sample) may fail.
            assert!(e.t_s < 42.0 + 10.0, "estimate at {} failed: {:?}", e.t_s, e.result);
            warmup += 1;
            continue;
        };
        let [ep, ey, er] = x.attitude.to_degrees().map(f64::from);
        let est = Attitude::<f64>::from_degrees(ep, ey, er).unwrap();
        let in_shadow = provider.geometry(e.t_s).unwrap().in_shadow;
        assert_eq!(x.in_shadow, in_shadow);
        if in_shadow {
            assert!(!x.determined[1], "yaw determined in shadow at {}", e.t_s);
        }
        let near = (e.t_s - SHADOW_ENTRY_S).abs() <= TRANSITION_S;
        if near {
            transition.push((
                e.t_s,
                est.rotation_angle_to(&truth).to_degrees(),
                nadir_error_deg(&est, &truth),
            ));
        } else if in_shadow {
            shadow.push(nadir_error_deg(&est, &truth));
        } else {
            sunlit.push(est.rotation_angle_to(&truth).to_degrees());
        }
    }
    let (n_sun, n_shadow) = (sunlit.len(), shadow.len());
    let sun_p50 = percentile(&mut sunlit, 0.5);
    let sun_p95 = percentile(&mut sunlit, 0.95);
    let sun_max = percentile(&mut sunlit, 1.0);
    let shadow_p95 = percentile(&mut shadow, 0.95);
    println!(
        "pipeline vs truth: warm-up {warmup}; sunlit {n_sun}: p50 {sun_p50:.3}° p95 {sun_p95:.3}° max {sun_max:.3}°; \
         shadow {n_shadow}: pitch/roll p95 {shadow_p95:.3}°; near the shadow entry (not bounded): {transition:.2?}"
    );
    assert!(n_sun >= 100 && n_shadow >= 10, "{n_sun} {n_shadow}");
    assert!(sun_p95 <= 3.0, "sunlit p95 {sun_p95}");
    assert!(sun_p50 <= 1.5, "sunlit p50 {sun_p50}");
    assert!(shadow_p95 <= 3.0, "shadow pitch/roll p95 {shadow_p95}");
}

#[test]
fn qemu_estimates_match_the_host_run() {
    let Some(log) = common::qemu_log("THERMATT_QEMU_ESTIMATOR_LOG") else {
        return;
    };
    assert!(log.lines().any(|l| l == "result ok"), "the QEMU run did not finish");
    let target: Vec<&str> = log
        .lines()
        .filter(|l| l.starts_with("estimate "))
        .map(|l| l.rsplit_once(" instructions=").map_or(l, |(a, _)| a))
        .collect();
    let (host, events, summary) = host_run();
    assert_eq!(target.len(), host.len(), "estimate count");
    let mut same = 0;
    for (t, h) in target.iter().zip(&host) {
        assert_eq!(t, h, "target and host estimates differ");
        same += 1;
    }
    let summary_line = log.lines().find(|l| l.starts_with("estimator_summary ")).unwrap();
    assert!(summary_line.contains(&format!(" estimates={} failed={} ", summary.estimates, summary.failed)));
    println!(
        "target vs host f32: {same} of {} estimate lines identical ({} estimates)",
        host.len(),
        events.len()
    );
}

/// The verdict the firmware prints (issue 12) on the same host run: no estimate is marked confident and wrong
/// (error > 5 × its predicted total 1σ, or > 20°: the definition; the error is the rotation angle in
/// sunlight and the nadir angle in shadow, where yaw is held), the shadow-entry transients with errors of tens of
/// degrees are among the not-confident ones, and the flag is not simply off (most estimates of this clean pass are
/// confident). The firmware's estimator is unweighted (no noise model, so no 100-descent top-up in a warm
/// estimate): its bound uses σ̂ from the residual, and with no random restarts a warm estimate's table holds one
/// minimum, so its verdict rests on the fit and the bound, not on rivals.
#[test]
fn the_verdict_never_vouches_for_a_wrong_estimate() {
    let (_, events, _) = host_run();
    let [p, y, r] = demo::PASS_TRUTH_DEG.map(f64::from);
    let truth = Attitude::<f64>::from_degrees(p, y, r).unwrap();
    let (mut confident, mut solved, mut flagged_large) = (0, 0, 0);
    for e in &events {
        let Ok(x) = &e.result else { continue };
        solved += 1;
        let [ep, ey, er] = x.attitude.to_degrees().map(f64::from);
        let est = Attitude::<f64>::from_degrees(ep, ey, er).unwrap();
        let err = if x.in_shadow {
            nadir_error_deg(&est, &truth)
        } else {
            est.rotation_angle_to(&truth).to_degrees()
        };
        if x.verdict.confident {
            confident += 1;
            let sigma = x.bound.expect("a confident estimate has a bound").total_sigma_rad;
            let sigma_deg = f64::from(sigma).to_degrees();
            assert!(
                err <= 20.0 && err <= 5.0 * sigma_deg,
                "confident and wrong at {}: error {err:.2}°, predicted 1σ {sigma_deg:.2}°",
                e.t_s
            );
        } else if err > 20.0 {
            flagged_large += 1;
        }
    }
    println!("verdict: {confident} of {solved} estimates confident; {flagged_large} not confident with error > 20°");
    assert!(flagged_large >= 1, "the shadow-entry transients should be flagged");
    assert!(2 * confident > solved, "{confident} of {solved} confident");
}
