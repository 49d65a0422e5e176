//! End-to-end replays of the shipped passes (`fixtures/passes/`), shortened so that tests stay quick; the full
//! passes run with `thermatt run` (numbers in `docs/ESTIMATOR.md`).

use host_tests::fixtures_dir;
use thermatt_cli::commands::run::run_pass;
use thermatt_cli::commands::simulate_pass::{simulate, temperatures_csv, truth_csv, PassFile};

fn pass(name: &str) -> PassFile {
    PassFile::load(&fixtures_dir().join("passes").join(name)).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn case2_sunlit_arc_meets_three_degrees() {
    // The first 1200 s from the ascending node are sunlit (the shadow starts near u = 85°).
    let mut p = pass("case2-orbit.toml");
    p.duration_s = 1200.0;
    let (_, s) = run_pass(&p, None).unwrap();
    assert_eq!(s.failed_epochs, 0);
    assert!(s.epochs >= 100, "{}", s.epochs);
    assert_eq!(s.shadow_epochs, 0);
    // The requirement, at σ_T = 0.05 °C.
    assert!(s.sunlit_p95_deg <= 3.0, "p95 {}", s.sunlit_p95_deg);
    assert!(s.sunlit_p50_deg <= 1.5, "p50 {}", s.sunlit_p50_deg);
    assert!(s.sunlit_max_deg.is_finite());
}

#[test]
fn case2_shadow_arc_flags_yaw_and_keeps_pitch_roll() {
    // u ≈ 100°–160° is inside the shadow.
    let mut p = pass("case2-orbit.toml");
    p.orbit.arg_latitude_deg = Some(100.0);
    p.duration_s = 600.0;
    let (csv, s) = run_pass(&p, None).unwrap();
    assert!(s.shadow_epochs >= 50, "{}", s.shadow_epochs);
    assert!(s.shadow_pitch_roll_p95_deg <= 3.0, "{}", s.shadow_pitch_roll_p95_deg);
    // Every shadow row says yaw was not determined.
    let rows: Vec<&str> = csv
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(12) == Some("1"))
        .collect();
    assert!(!rows.is_empty());
    assert!(rows.iter().all(|l| l.split(',').nth(13) == Some("0")));
}

#[test]
fn run_is_bit_reproducible() {
    let mut p = pass("tle-tumble.toml");
    p.duration_s = 300.0;
    let (a, _) = run_pass(&p, None).unwrap();
    let (b, _) = run_pass(&p, None).unwrap();
    assert_eq!(a, b);
}

#[test]
fn tumble_pass_tracks() {
    let mut p = pass("tle-tumble.toml");
    p.duration_s = 600.0;
    let (_, s) = run_pass(&p, None).unwrap();
    assert_eq!(s.failed_epochs, 0);
    // Median only: the tumble has epochs of weak geometry and ambiguity (see docs/ESTIMATOR.md).
    assert!(s.sunlit_p50_deg < 3.0, "p50 {}", s.sunlit_p50_deg);
    assert!(s.warm_epochs > s.cold_epochs);
}

#[test]
fn simulated_traces_have_the_documented_columns() {
    let mut p = pass("case2-orbit.toml");
    p.duration_s = 20.0;
    let rows = simulate(&p, &mut |_, _| {}).unwrap();
    assert_eq!(rows.len(), 21);
    let names: Vec<String> = p.layout().unwrap().into_iter().map(|(n, _)| n).collect();
    let t = temperatures_csv(&p, &names, &rows);
    assert!(t.lines().any(|l| l == "time_s,+X,+Y,+Z,-X,-Y,-Z"), "{t}");
    let tr = truth_csv(&names, &rows);
    assert!(tr.starts_with("time_s,pitch_deg,yaw_deg,roll_deg,in_shadow,q_+X_w_m2"));
    // The truth is the orbital-frame fixed attitude.
    assert!(tr.lines().nth(1).unwrap().contains(",50.000000,50.000000,50.000000,0,"));
}

#[test]
fn recorded_data_with_an_open_thermocouple_is_excluded_not_fatal() {
    let mut p = pass("case2-orbit.toml");
    p.duration_s = 300.0;
    let names: Vec<String> = p.layout().unwrap().into_iter().map(|(n, _)| n).collect();
    let mut rows = simulate(&p, &mut |_, _| {}).unwrap();
    for r in rows.iter_mut().filter(|r| r.t_s >= 150.0) {
        r.temps_k[0] = f64::NAN; // +X opens mid-pass
    }
    let dir = std::env::temp_dir().join(format!("thermatt-estimator-open-tc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("temperatures.csv"), temperatures_csv(&p, &names, &rows)).unwrap();
    let (csv, s) = run_pass(&p, Some(&dir)).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(s.failed_epochs, 0);
    assert!(s.excluded_sensor_epochs >= 10, "{}", s.excluded_sensor_epochs);
    assert!(csv.contains("+X:non-finite"));
    assert!(!csv.to_lowercase().contains(",nan"), "NaN in the output");
    assert!(s.sunlit_p95_deg <= 4.0, "p95 {}", s.sunlit_p95_deg);
}
