//! Issue 12, CI-sized: the weighted fit's verdict over a few hundred snapshots (the nine reference cases × 4 draws
//! and 60 random LEO geometries, at 1, 3 and 5 % noise, 100 restarts), with the library's default thresholds.
//! The full campaign is `thermatt montecarlo --confidence` (docs/ACCURACY.md).

use std::path::PathBuf;
use thermatt::attitude::ConfidenceConfig;
use thermatt_cli::confidence_mc::{campaign, summarise, Settings};

fn settings() -> Settings {
    Settings {
        geometries: 60,
        draws: 4,
        noise: vec![0.01, 0.03, 0.05],
        restarts: 100,
        seed: 12,
        sigma_floor: 0.01,
        sigma_scale: 1.0,
        disturb: None,
        confidence: ConfidenceConfig::default(),
        cases_dir: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fixtures/dissertation"),
        confidence_restarts: None,
    }
}

#[test]
fn confident_results_are_rarely_wrong_and_their_bound_is_right() {
    let s = settings();
    let runs = campaign(&s, None).unwrap();
    let n = runs.len();
    assert_eq!(n, (9 * 4 + 60) * 3, "one run per snapshot and level");
    let wrong = runs.iter().filter(|r| r.confident_wrong).count();
    // Target ≤ 0.1 %. If the true rate were 0.1 %, P(≥ 2 of 288) = 3.5 %; the full campaign measured 0 of
    // 9800 (rate ≲ 0.03 %, P(≥ 2) = 0.4 %). ≤ 1 can fail on a real regression (the unweighted baseline has
    // about 1 % wrong and unflagged) and the seed makes it deterministic.
    assert!(wrong <= 1, "{wrong} confident-wrong of {n}");
    let sums = summarise(&runs, &s.noise);
    for m in sums.iter().filter(|m| m.regime == "sunlit") {
        // The flag must not simply be always on: the full campaign has 4–28 % not confident at 1–5 %; half is a
        // bound a working verdict cannot reach on these geometries.
        assert!(m.ambiguous_rate < 0.5, "{:?}", m);
    }
    // Efficiency: RMS of (error / predicted 1σ) over the confident sunlit results, pooled over the levels. For an
    // efficient estimator with the right bound it is 1; with N ≈ 230 confident results its sampling 1σ is about
    // 1/√(2N) ≈ 0.05, and the non-linearity at 5 % noise measured 0.89–1.04 in the full campaign. [0.75, 1.3]
    // (the 1.3 above, ±5 sampling σ below) fails if the bound is off by a factor 1.3.
    for angle in 0..3 {
        let z: Vec<f64> = runs
            .iter()
            .filter(|r| r.confident && r.sunlit)
            .filter_map(|r| {
                let s = r.sigma_rad[angle];
                (s.is_finite() && s > 0.0).then(|| (r.angle_error_rad[angle] / s).powi(2))
            })
            .collect();
        assert!(z.len() > 150, "angle {angle}: only {} confident results", z.len());
        let rms = (z.iter().sum::<f64>() / z.len() as f64).sqrt();
        assert!((0.75..=1.3).contains(&rms), "angle {angle}: efficiency {rms}");
    }
}

#[test]
fn an_understated_noise_model_is_caught_as_a_poor_fit() {
    // The estimator assumes a quarter of the true noise: J_w/dof is then about 16, far above the bound of 4, so
    // most snapshots must be flagged poor-fit rather than confident.
    let s = Settings {
        geometries: 20,
        draws: 1,
        noise: vec![0.03],
        sigma_scale: 0.25,
        ..settings()
    };
    let runs = campaign(&s, None).unwrap();
    let sunlit: Vec<_> = runs.iter().filter(|r| r.sunlit).collect();
    let poor = sunlit.iter().filter(|r| r.doubt == "poor-fit").count();
    // P(χ²₃ < 3 · 4/16) = P(χ²₃ < 0.75) = 14 % per snapshot: at least 60 % must be flagged (the campaign
    // measured 80 %). The rest keep a bound four times too small; docs/ACCURACY.md reports what that costs.
    assert!(
        poor * 10 >= sunlit.len() * 6,
        "{poor} of {} flagged poor-fit",
        sunlit.len()
    );
}
