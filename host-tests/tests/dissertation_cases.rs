//! The nine dissertation reference cases (SPEC §7): geometry against an independent Python implementation, and
//! the shadow/albedo-regime classification the dissertation states.

use host_tests::{dissertation_cases, expected_bool, expected_str, fixtures_dir};
use thermatt_cli::commands::geometry::report;

#[derive(serde::Deserialize)]
struct Reference {
    case: Vec<RefCase>,
}

#[derive(serde::Deserialize)]
struct RefCase {
    case: String,
    radius_km: f64,
    radial_eq: [f64; 3],
    sun_eq: [f64; 3],
    gamma_s_deg: f64,
    theta0_deg: f64,
    in_shadow: bool,
}

#[test]
fn there_are_nine_cases() {
    assert_eq!(dissertation_cases().len(), 9);
}

#[test]
fn geometry_matches_independent_python() {
    let text = std::fs::read_to_string(fixtures_dir().join("dissertation/geometry.toml")).unwrap();
    let reference: Reference = toml::from_str(&text).unwrap();
    let cases = dissertation_cases();
    assert_eq!(reference.case.len(), cases.len());
    for ((stem, scenario), r) in cases.iter().zip(&reference.case) {
        assert_eq!(expected_str(scenario, "case"), r.case, "{stem}");
        let g = report(scenario).unwrap();
        // Tolerances: both sides evaluate the same closed-form geometry in f64 with different Kepler solvers
        // (Rust: safeguarded Newton; Python: brentq to 1e-15) and tropical years that differ by 3.3e-7 d, which moves
        // Φ at Δt = 150 d by ~1.3e-7°. 1e-6° and 1e-8 (unit-vector components) cover that with margin;
        // 1e-7 km is rounding of a 7000 km radius.
        assert!(
            (g.radius_km - r.radius_km).abs() < 1e-7,
            "{stem} radius {} vs {}",
            g.radius_km,
            r.radius_km
        );
        assert!(
            (g.gamma_s_deg - r.gamma_s_deg).abs() < 1e-6,
            "{stem} γ_S {} vs {}",
            g.gamma_s_deg,
            r.gamma_s_deg
        );
        assert!((g.theta0_deg - r.theta0_deg).abs() < 1e-9, "{stem} θ₀");
        for k in 0..3 {
            assert!((g.radial_eq[k] - r.radial_eq[k]).abs() < 1e-12, "{stem} r̂[{k}]");
            assert!((g.sun_eq[k] - r.sun_eq[k]).abs() < 1e-8, "{stem} Ŝ[{k}]");
        }
        assert_eq!(g.in_shadow, r.in_shadow, "{stem}");
    }
}

#[test]
fn shadow_and_regime_classification_holds() {
    // SPEC §7: 2.2 is in shadow, every other case lit; γ_S ≤ 60° (diffuse) in 1.x and 3.2; γ_S > 60° (specular) in
    // 2.1, 2.3, 3.1 and 3.3.
    for (stem, scenario) in dissertation_cases() {
        let g = report(&scenario).unwrap();
        let case = expected_str(&scenario, "case").to_string();
        assert_eq!(g.in_shadow, case == "2.2", "{stem}");
        assert_eq!(g.in_shadow, expected_bool(&scenario, "in_shadow"), "{stem}");
        let regime = expected_str(&scenario, "regime");
        assert_eq!(g.albedo_regime, regime, "{stem}");
        match case.as_str() {
            "1.1" | "1.2" | "1.3" | "3.2" => assert!(g.gamma_s_deg <= 60.0, "{stem}: γ_S = {}", g.gamma_s_deg),
            "2.1" | "2.3" | "3.1" | "3.3" => assert!(g.gamma_s_deg > 60.0, "{stem}: γ_S = {}", g.gamma_s_deg),
            "2.2" => assert!(g.gamma_s_deg > 180.0 - g.theta0_deg),
            other => panic!("unexpected case {other}"),
        }
    }
}
