//! Shared helpers for the golden replays in `tests/`.

use std::path::{Path, PathBuf};
use thermatt_cli::scenario::Scenario;

/// The repository's `fixtures/` folder.
pub fn fixtures_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("fixtures")
}

/// The nine dissertation cases as (file stem, scenario), in case order.
pub fn dissertation_cases() -> Vec<(String, Scenario)> {
    let dir = fixtures_dir().join("dissertation");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension().is_some_and(|x| x == "toml")
                && p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("case-"))
        })
        .collect();
    paths.sort();
    paths
        .into_iter()
        .map(|p| {
            let stem = p.file_stem().and_then(|s| s.to_str()).unwrap_or_default().to_string();
            let scenario = Scenario::load(&p).unwrap_or_else(|e| panic!("{e}"));
            (stem, scenario)
        })
        .collect()
}

/// A string field of a case's `[expected]` table.
pub fn expected_str<'a>(scenario: &'a Scenario, key: &str) -> &'a str {
    scenario
        .expected
        .as_ref()
        .and_then(|t| t.get(key))
        .and_then(|v| v.as_str())
        .unwrap_or_else(|| panic!("[expected] {key} missing"))
}

/// A boolean field of a case's `[expected]` table.
pub fn expected_bool(scenario: &Scenario, key: &str) -> bool {
    scenario
        .expected
        .as_ref()
        .and_then(|t| t.get(key))
        .and_then(|v| v.as_bool())
        .unwrap_or_else(|| panic!("[expected] {key} missing"))
}

/// The published starting points of a case, `[expected] starts_deg`, as (pitch, yaw, roll) in degrees.
pub fn expected_starts_deg(scenario: &Scenario) -> Vec<[f64; 3]> {
    let starts = scenario
        .expected
        .as_ref()
        .and_then(|t| t.get("starts_deg"))
        .and_then(|v| v.as_array())
        .unwrap_or_else(|| panic!("[expected] starts_deg missing"));
    starts
        .iter()
        .map(|s| {
            let a = s.as_array().expect("start is an array");
            let f = |i: usize| {
                a[i].as_float()
                    .or_else(|| a[i].as_integer().map(|x| x as f64))
                    .expect("number")
            };
            [f(0), f(1), f(2)]
        })
        .collect()
}
