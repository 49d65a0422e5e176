//! The window study (issue 12) on a CI-sized configuration: reproducible whatever the thread count, never
//! confident and wrong, windows more accurate than snapshots, and a consistent MEKF.

use std::path::PathBuf;
use thermatt_cli::commands::window_study::{campaign, Report, WindowStudyArgs};

fn args(threads: usize) -> WindowStudyArgs {
    WindowStudyArgs {
        cases: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fixtures/dissertation"),
        case_trials: 1,
        geometries: 3,
        minutes: vec![0.0, 20.0],
        step: 60.0,
        noise: vec![0.03],
        floor: 0.5,
        seed: 99,
        threads,
        output: PathBuf::from("unused"),
        small: false,
        no_progress: true,
        min_lr: None,
    }
}

fn report(threads: usize) -> Report {
    campaign(&args(threads)).unwrap_or_else(|e| panic!("window study: {e}"))
}

#[test]
fn window_study_is_reproducible_trustworthy_and_informative() {
    let a = report(1);
    let b = report(2);
    // Seeded per run: the same numbers whatever the thread count.
    let key = |r: &Report| {
        r.runs
            .iter()
            .map(|x| (x.geometry.clone(), x.minutes, x.inertial, x.error_deg.to_bits()))
            .collect::<Vec<_>>()
    };
    assert_eq!(key(&a), key(&b));
    // 9 cases + 3 random geometries, 2 lengths, 2 frames.
    assert_eq!(a.runs.len(), (a.cases + 3) * 2 * 2);
    // Never confident and wrong (the definition).
    for r in a.runs.iter().filter(|r| r.confident) {
        assert!(
            r.error_deg <= 5.0 * r.sigma_deg && r.error_deg <= 20.0,
            "confident-wrong: {} {} min inertial={} error {}° vs 1σ {}°",
            r.geometry,
            r.minutes,
            r.inertial,
            r.error_deg,
            r.sigma_deg
        );
    }
    // Inertially fixed 20-minute windows know more than their first epoch alone: the median predicted 1σ of
    // confident results shrinks (≈ √21 fewer measurements in the snapshot), and so does the median error.
    let pick = |m: f64| {
        a.summaries
            .iter()
            .find(|s| s.minutes == m && s.inertial && s.regime == "all")
            .cloned()
            .unwrap_or_else(|| panic!("no summary for {m} min"))
    };
    let (snap, win) = (pick(0.0), pick(20.0));
    assert!(
        win.sigma_p50 < 0.7 * snap.sigma_p50,
        "σ {} vs {}",
        win.sigma_p50,
        snap.sigma_p50
    );
    assert!(win.p50 < snap.p50, "p50 {} vs {}", win.p50, snap.p50);
    assert!(
        win.confident >= snap.confident,
        "{} vs {}",
        win.confident,
        snap.confident
    );
    // The MEKF ran on every 20-minute window, with and without gyro; its NIS per degree of freedom over the
    // runs that started in the right basin is near 1 (Σ over ≈ 24 runs × 20 updates × 6 sensors: sd ≈ 0.03;
    // the band allows for the linearisation at the snapshot's degree-level start).
    assert_eq!(a.filters.len(), a.runs.iter().filter(|r| r.minutes == 20.0).count() * 2);
    let good: Vec<_> = a
        .filters
        .iter()
        .filter(|f| !f.failed && f.initial_error_deg < 20.0)
        .collect();
    assert!(!good.is_empty());
    let (nis, dof) = good.iter().fold((0.0, 0usize), |(s, d), f| (s + f.nis, d + f.dof));
    let per = nis / dof as f64;
    assert!((0.7..1.5).contains(&per), "NIS/dof {per}");
}
