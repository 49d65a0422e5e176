//! `thermatt flux` and `thermatt solve` end to end, including the README's main-job command and bad input.

use std::path::{Path, PathBuf};
use std::process::Command;

fn fixtures_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures")
}

fn thermatt(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_thermatt"))
        .args(args)
        .output()
        .unwrap()
}

fn case(name: &str) -> String {
    fixtures_dir()
        .join("dissertation")
        .join(name)
        .to_string_lossy()
        .to_string()
}

#[test]
fn readme_main_job_solves_case_2_1() {
    let out = thermatt(&["solve", &case("case-2-1.toml"), "--json", "--restarts", "100"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "pitch_deg",
        "yaw_deg",
        "roll_deg",
        "cost",
        "quaternion",
        "iterations",
        "restarts",
        "ambiguous",
        "yaw_observable",
        "candidates",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    // Noise-free fluxes at (50, 50, 50): the restart solver lands on the truth (issue 4: ≤ 0.01°).
    assert!(v["error_deg"].as_f64().unwrap() < 0.01);
    assert!((v["pitch_deg"].as_f64().unwrap() - 50.0).abs() < 0.01);
    assert_eq!(v["yaw_observable"], serde_json::Value::Bool(true));
    let q: Vec<f64> = v["quaternion"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!((q.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-12 && q[0] >= 0.0);
    // Text mode answers too.
    let text = thermatt(&["solve", &case("case-2-1.toml"), "--restarts", "20"]);
    assert!(text.status.success());
    assert!(String::from_utf8_lossy(&text.stdout).contains("quaternion"));
}

#[test]
fn shadow_case_reports_yaw_unobservable() {
    let out = thermatt(&[
        "solve",
        &case("case-2-2.toml"),
        "--json",
        "--restarts",
        "50",
        "--precision",
        "f32",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["yaw_observable"], serde_json::Value::Bool(false));
    assert_eq!(v["yaw_deg"].as_f64().unwrap(), 0.0);
    // f32: 0.05° (issue 4).
    assert!(v["error_deg"].as_f64().unwrap() < 0.05, "{}", v["error_deg"]);
}

#[test]
fn noise_is_seeded_and_moves_the_answer() {
    let a = thermatt(&[
        "solve",
        &case("case-1-1.toml"),
        "--json",
        "--restarts",
        "50",
        "--noise-rel",
        "0.03",
        "--seed",
        "5",
    ]);
    let b = thermatt(&[
        "solve",
        &case("case-1-1.toml"),
        "--json",
        "--restarts",
        "50",
        "--noise-rel",
        "0.03",
        "--seed",
        "5",
    ]);
    assert!(a.status.success() && b.status.success());
    assert_eq!(a.stdout, b.stdout, "same seed, same output");
    let v: serde_json::Value = serde_json::from_slice(&a.stdout).unwrap();
    assert!(v["cost"].as_f64().unwrap() > 1.0, "3 % noise leaves a residual");
}

#[test]
fn flux_json_has_the_documented_fields() {
    let out = thermatt(&["flux", &case("case-3-1.toml"), "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["in_shadow"], serde_json::Value::Bool(false));
    let sensors = v["sensors"].as_array().unwrap();
    assert_eq!(sensors.len(), 6);
    for s in sensors {
        for key in [
            "name",
            "direct_w_m2",
            "albedo_w_m2",
            "planet_ir_w_m2",
            "albedo_model",
            "absorbed_w_m2",
            "gradient_w_m2_per_rad",
        ] {
            assert!(s.get(key).is_some(), "missing {key}");
        }
        let q = s["absorbed_w_m2"].as_f64().unwrap();
        assert!(q.is_finite() && q >= 0.0);
        // q_Σ = A_S (q_S + q_R) + ε q_e with the cubesat-6 coating (0.96, 0.92).
        let expect = 0.96 * (s["direct_w_m2"].as_f64().unwrap() + s["albedo_w_m2"].as_f64().unwrap())
            + 0.92 * s["planet_ir_w_m2"].as_f64().unwrap();
        assert!((q - expect).abs() < 1e-9);
    }
    let quad = thermatt(&["flux", &case("case-3-1.toml"), "--json", "--albedo", "quadrature"]);
    assert!(quad.status.success());
    let bad = thermatt(&["flux", &case("case-3-1.toml"), "--albedo", "mirror"]);
    assert_eq!(bad.status.code(), Some(2));
}

fn scenario_with(extra: &str) -> PathBuf {
    let base = std::fs::read_to_string(fixtures_dir().join("dissertation/case-1-1.toml")).unwrap();
    let dir = std::env::temp_dir().join(format!("thermatt-solve-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("s{}.toml", extra.len()));
    std::fs::write(&path, format!("{base}\n{extra}")).unwrap();
    path
}

#[test]
fn bad_measurements_are_typed_errors() {
    for (extra, needle) in [
        (
            "[measurement]\nabsorbed_flux_w_m2 = [1.0, 2.0, 3.0]\n",
            "3 measurements given for 6 sensors",
        ),
        (
            "[measurement]\nabsorbed_flux_w_m2 = [1.0, 2.0, nan, 4.0, 5.0, 6.0]\n",
            "not finite",
        ),
        (
            "[measurement]\nabsorbed_flux_w_m2 = [1.0, 2.0, -3.0, 4.0, 5.0, 6.0]\n",
            "negative",
        ),
        (
            "[[sensor]]\nname = \"bad\"\nnormal = [0.0, 0.0, 0.0]\nabsorptivity = 0.9\nemissivity = 0.9\n",
            "bad",
        ),
        (
            "[[sensor]]\nname = \"hot\"\nnormal = [1.0, 0.0, 0.0]\nabsorptivity = 1.5\nemissivity = 0.9\n",
            "hot",
        ),
    ] {
        let path = scenario_with(extra);
        let out = thermatt(&["solve", path.to_str().unwrap(), "--restarts", "5"]);
        assert_eq!(out.status.code(), Some(2), "{needle}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "expected '{needle}' in {err}");
        assert!(!err.contains("panicked"));
    }
    // Two sensors only: too few.
    let two = std::env::temp_dir().join(format!("thermatt-two-{}.toml", std::process::id()));
    std::fs::write(
        &two,
        "[orbit]\nperigee_altitude_km = 500.0\napogee_altitude_km = 500.0\nraan_deg = 0.0\ninclination_deg = 10.0\narg_latitude_deg = 0.0\n[sun]\ndays_since_vernal_equinox = 0.0\n[[sensor]]\nnormal = [1.0, 0.0, 0.0]\nabsorptivity = 0.9\nemissivity = 0.9\n[[sensor]]\nnormal = [0.0, 1.0, 0.0]\nabsorptivity = 0.9\nemissivity = 0.9\n[measurement]\nabsorbed_flux_w_m2 = [100.0, 200.0]\n",
    )
    .unwrap();
    let out = thermatt(&["solve", two.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("at least 3"));
}
