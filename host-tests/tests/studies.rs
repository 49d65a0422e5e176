//! Qualitative results of the accuracy studies (issue 9, docs/ACCURACY.md) on small configurations.
//!
//! The full studies and the Monte-Carlo campaign are documented commands, not tests; these check the shapes the
//! report relies on, with sizes that run in about a second.

use std::path::PathBuf;
use thermatt::attitude::PlateModel;
use thermatt_cli::accuracy::{noisy, stream, true_basin, Case};
use thermatt_cli::commands::montecarlo::campaign;
use thermatt_cli::commands::study::{adjacent_sensors, markdown, run_study, StudyKind};

fn case(name: &str) -> Case {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures/dissertation")
        .join(name);
    match Case::load(&path) {
        Ok(c) => c,
        Err(e) => panic!("{}: {e}", path.display()),
    }
}

/// Mean true-basin rotation error (deg) over `draws` noise draws at relative noise `rel`.
fn mean_error(c: &Case, rel: f64, draws: u64) -> f64 {
    let model = PlateModel::new(&c.ctx, &c.plates);
    let q = c.fluxes();
    let mut sum = 0.0;
    for d in 0..draws {
        let measured = noisy(&q, rel, &mut stream(7, &[d]));
        let out = true_basin(&model, &measured, &c.truth).unwrap_or_else(|e| panic!("descent: {e}"));
        sum += out.errors.rotation_deg;
    }
    sum / draws as f64
}

#[test]
fn error_grows_with_flux_noise() {
    // To first order the error is linear in δq, so the means at 1, 3, 10 % should stand near 1 : 3 : 10. With 40
    // draws the sample mean of a |Gaussian|-like error has a relative spread of about 0.6/√40 ≈ 10 %, so a strict
    // increase and a 10 %/1 % ratio above 4 (expected ≈ 10, less where the model's kinks bend it) cannot fail by
    // chance, yet fail if the noise had no effect or the solver ignored the measurement.
    for name in ["case-1-1.toml", "case-2-1.toml", "case-3-1.toml"] {
        let c = case(name);
        let e: Vec<f64> = [0.0, 0.01, 0.03, 0.10].iter().map(|&d| mean_error(&c, d, 40)).collect();
        assert!(e[0] < 1e-6, "{name}: noise-free error {} must vanish", e[0]);
        assert!(e[1] < e[2] && e[2] < e[3], "{name}: error must grow with δq: {e:?}");
        assert!(
            e[3] / e[1] > 4.0,
            "{name}: 10 % vs 1 % ratio {} too small: {e:?}",
            e[3] / e[1]
        );
    }
}

#[test]
fn flux_noise_study_rows_grow_and_start_at_zero() {
    let c = case("case-1-1.toml");
    let r = run_study(&c, StudyKind::FluxNoise, 3, 8, 2026).unwrap_or_else(|e| panic!("{e}"));
    let at = |lvl: f64| {
        r.rows
            .iter()
            .find(|w| w.level == lvl)
            .map_or_else(|| panic!("no row at {lvl} %"), |w| w.true_basin_p50_deg)
    };
    assert!(at(0.0) < 1e-6);
    assert!(at(10.0) > 2.0 * at(1.0), "10 %: {} vs 1 %: {}", at(10.0), at(1.0));
    assert_eq!(r.rows.len(), 8);
    assert!(
        r.rows.iter().all(|w| w.yaw_deg.is_some()),
        "sunlit case: yaw is determined"
    );
}

#[test]
fn shadow_case_yaw_is_flagged_not_reported() {
    let c = case("case-2-2.toml");
    assert!(c.in_shadow());
    let r = run_study(&c, StudyKind::FluxNoise, 2, 6, 2026).unwrap_or_else(|e| panic!("{e}"));
    assert!(r.in_shadow);
    assert!(
        r.rows.iter().all(|w| w.yaw_deg.is_none()),
        "yaw must not be reported in shadow"
    );
    let md = markdown(&r);
    assert!(
        md.contains("not determined"),
        "the table must say yaw is not determined"
    );
    // Pitch and roll are still determined: noise-free they are exact.
    let zero = r
        .rows
        .iter()
        .find(|w| w.level == 0.0)
        .unwrap_or_else(|| panic!("no 0 % row"));
    assert!(zero.pitch_deg < 1e-6 && zero.roll_deg < 1e-6, "{zero:?}");
}

#[test]
fn absorptivity_bias_gives_a_bias_not_a_divergence() {
    // A +10 % A_S in the solver's model shifts the minimum (case 1.1: about 6°) but it stays in the true basin;
    // the shift is first order in the bias, so +10 % gives about twice +5 %.
    let c = case("case-1-1.toml");
    let r = run_study(&c, StudyKind::Optics, 1, 12, 2026).unwrap_or_else(|e| panic!("{e}"));
    let row = |lvl: f64| {
        r.rows
            .iter()
            .find(|w| w.group == "A_S" && w.level == lvl)
            .unwrap_or_else(|| panic!("no A_S {lvl} row"))
    };
    let (five, ten) = (row(5.0), row(10.0));
    assert!(
        ten.true_basin_p50_deg > 1.0,
        "a 10 % bias must move the answer: {ten:?}"
    );
    assert!(
        ten.rotation_p50_deg < 20.0 && ten.wrong_basin == 0,
        "no divergence: {ten:?}"
    );
    let ratio = ten.true_basin_p50_deg / five.true_basin_p50_deg;
    assert!((1.5..2.5).contains(&ratio), "first order in the bias: ratio {ratio}");
}

#[test]
fn disturbed_sensors_are_adjacent_and_lit() {
    let c = case("case-1-1.toml");
    let q = c.fluxes();
    let three = adjacent_sensors(&c, 3);
    assert_eq!(three.len(), 3);
    for (i, &a) in three.iter().enumerate() {
        for &b in &three[i + 1..] {
            assert!(c.plates[a].normal_body().dot(&c.plates[b].normal_body()) > -0.99);
        }
    }
    let brightest = (0..q.len()).fold(0, |m, i| if q[i] > q[m] { i } else { m });
    assert_eq!(three[0], brightest);
}

#[test]
fn montecarlo_is_reproducible_and_separates_shadow() {
    let a = campaign(6, &[0.01, 0.05], 8, 11, false).unwrap_or_else(|e| panic!("{e}"));
    let b = campaign(6, &[0.01, 0.05], 8, 11, false).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(a.runs.len(), 12);
    let key = |r: &thermatt_cli::commands::montecarlo::MonteCarloReport| {
        r.runs
            .iter()
            .map(|x| (x.geometry, x.error_deg.to_bits()))
            .collect::<Vec<_>>()
    };
    let (mut ka, mut kb) = (key(&a), key(&b));
    ka.sort_unstable();
    kb.sort_unstable();
    assert_eq!(ka, kb, "same seed, same results, whatever the thread schedule");
    assert_eq!(a.summaries.len(), 4, "sunlit and shadow per level");
    let total: usize = a.summaries.iter().map(|s| s.runs).sum();
    assert_eq!(total, 12);
    for s in &a.summaries {
        if let Some(c) = s.catch_rate {
            assert!((0.0..=1.0).contains(&c));
        }
    }
    assert!(
        campaign(2, &[-0.1], 4, 1, false).is_err(),
        "negative noise is an error, not a panic"
    );
}

#[test]
fn convergence_history_replays_the_descent() {
    use thermatt::attitude::{descend, DescentConfig, Problem};
    use thermatt_cli::commands::plot_convergence::history;
    // The CLI records iterate k as the end of the same descent bounded at k iterations; the last entry must be
    // the unbounded descent's end point, and with the safeguarded step J never rises along the history.
    let c = case("case-1-1.toml");
    let q = c.fluxes();
    let model = PlateModel::new(&c.ctx, &c.plates);
    let problem = Problem::new(&model, &q).unwrap_or_else(|e| panic!("{e}"));
    let cfg = DescentConfig::default();
    for start in [[0.0, 0.0, 0.0], [-40.0, -60.0, 70.0]] {
        let s =
            thermatt::frames::Attitude::from_degrees(start[0], start[1], start[2]).unwrap_or_else(|e| panic!("{e}"));
        let h = history(&problem, &s, &cfg, &c.truth).unwrap_or_else(|e| panic!("{e}"));
        let d = descend(&problem, &s, &cfg).unwrap_or_else(|e| panic!("{e}"));
        let (k, last, cost) = *h.iterates.last().unwrap_or_else(|| panic!("empty history"));
        assert_eq!(k, d.iterations);
        assert_eq!(last.to_degrees(), d.attitude.to_degrees());
        assert_eq!(cost.to_bits(), d.cost.to_bits());
        assert!(
            h.iterates.windows(2).all(|w| w[1].2 <= w[0].2),
            "J must not rise: {start:?}"
        );
        assert_eq!(h.iterates.first().map(|x| x.0), Some(0));
    }
}
