//! `thermatt geometry` answers for every fixture, in text and JSON, and rejects bad scenarios with a message.

use std::path::{Path, PathBuf};
use std::process::Command;

fn fixtures_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures")
}

fn thermatt() -> Command {
    Command::new(env!("CARGO_BIN_EXE_thermatt"))
}

#[test]
fn geometry_json_for_every_dissertation_fixture() {
    let dir = fixtures_dir().join("dissertation");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        if !(name.starts_with("case-") && name.ends_with(".toml")) {
            continue;
        }
        let out = thermatt().arg("geometry").arg(&path).arg("--json").output().unwrap();
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        for key in [
            "sun_eq",
            "radial_eq",
            "radius_km",
            "altitude_km",
            "gamma_s_deg",
            "theta0_deg",
            "in_shadow",
            "solar_flux_w_m2",
        ] {
            assert!(v.get(key).is_some(), "{name}: missing {key}");
        }
        let s = v["sun_eq"].as_array().unwrap();
        let norm: f64 = s.iter().map(|x| x.as_f64().unwrap().powi(2)).sum::<f64>().sqrt();
        assert!((norm - 1.0).abs() < 1e-12);
        assert_eq!(v["solar_flux_w_m2"].as_f64().unwrap(), 1398.0);
        seen += 1;
    }
    assert_eq!(seen, 9);
    let text = thermatt()
        .arg("geometry")
        .arg(dir.join("case-2-1.toml"))
        .output()
        .unwrap();
    assert!(text.status.success());
    assert!(String::from_utf8_lossy(&text.stdout).contains("specular"));
}

fn run_scenario(body: &str) -> std::process::Output {
    let dir = std::env::temp_dir().join(format!("thermatt-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("s{}.toml", body.len()));
    std::fs::write(&path, body).unwrap();
    thermatt().arg("geometry").arg(&path).arg("--json").output().unwrap()
}

#[test]
fn bad_scenarios_get_messages_not_panics() {
    let cases = [
        // perigee below the surface
        ("[orbit]\nperigee_altitude_km = -10.0\napogee_altitude_km = 500.0\nraan_deg = 0.0\ninclination_deg = 10.0\narg_perigee_deg = 0.0\narg_latitude_deg = 0.0\n[sun]\ndays_since_vernal_equinox = 0.0\n", "perigee"),
        // apogee below perigee
        ("[orbit]\nperigee_altitude_km = 600.0\napogee_altitude_km = 500.0\nraan_deg = 0.0\ninclination_deg = 10.0\narg_perigee_deg = 0.0\narg_latitude_deg = 0.0\n[sun]\ndays_since_vernal_equinox = 0.0\n", "apogee"),
        // unknown planet
        ("planet = \"pluto\"\n[orbit]\nperigee_altitude_km = 500.0\napogee_altitude_km = 500.0\nraan_deg = 0.0\ninclination_deg = 10.0\narg_latitude_deg = 0.0\n[sun]\ndays_since_vernal_equinox = 0.0\n", "pluto"),
        // non-finite angle
        ("[orbit]\nperigee_altitude_km = 500.0\napogee_altitude_km = 500.0\nraan_deg = nan\ninclination_deg = 10.0\narg_latitude_deg = 0.0\n[sun]\ndays_since_vernal_equinox = 0.0\n", "finite"),
        // TLE that fails to parse
        ("[orbit]\ntle = [\"1 garbage\", \"2 garbage\"]\n[sun]\nutc = \"2026-06-21T12:00:00Z\"\n", "tle"),
        // TLE without a date
        ("[orbit]\ntle = [\"1 x\", \"2 x\"]\n[sun]\ndays_since_vernal_equinox = 0.0\n", "utc"),
        // a typo in a key
        ("[orbit]\nperigee_altitud_km = 500.0\n[sun]\ndays_since_vernal_equinox = 0.0\n", "unknown field"),
    ];
    for (body, needle) in cases {
        let out = run_scenario(body);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{needle}: {}",
            String::from_utf8_lossy(&out.stdout)
        );
        let err = String::from_utf8_lossy(&out.stderr).to_lowercase();
        assert!(err.contains(needle), "expected '{needle}' in: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn tle_scenario_answers() {
    // ISS (ZARYA) element set, epoch 2008-09-20 (the public example TLE in Wikipedia's "Two-line element set"
    // article); propagated half a day forward.
    let body = "[orbit]\ntle = [\"1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927\", \"2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537\"]\n[sun]\nutc = \"2008-09-21T00:00:00Z\"\n";
    let out = run_scenario(body);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let alt = v["altitude_km"].as_f64().unwrap();
    // The ISS flew at 330–360 km in September 2008.
    assert!((300.0..400.0).contains(&alt), "altitude {alt}");
    // Two days before the September equinox the Sun's longitude is λ ≈ 178°, so Ŝ ≈ −X.
    assert!(v["sun_eq"][0].as_f64().unwrap() < -0.99);
}
