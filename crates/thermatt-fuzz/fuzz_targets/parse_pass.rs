//! Pass TOML (thermatt-cli's `simulate_pass.rs`): parse and check, build the epoch provider, the plates and the
//! true-attitude profile, and (for short passes) simulate the traces and run the estimator on them, as
//! `thermatt simulate-pass` and `thermatt run` do.
//!
//! Invariants: no panic; a simulated row's truth is finite; every `Ok` estimate's fields are finite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use thermatt_cli::commands::run::run_pass_on_temperatures;
use thermatt_cli::commands::simulate_pass::{simulate, PassFile, Truth};
use thermatt_fuzz::finite;

/// Passes longer than this many samples are only parsed and resolved (the harness's time budget per input).
const MAX_SIMULATED_SAMPLES: f64 = 40.0;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(mut pass) = PassFile::parse(text) else {
        return;
    };
    let _ = pass.planet();
    let _ = pass.spec();
    let _ = pass.layout();
    let _ = pass.plates();
    let Ok(provider) = pass.provider() else {
        return;
    };
    for t in [0.0, pass.duration_s, -1.0] {
        if let Ok(g) = provider.geometry(t) {
            finite(g.radius_m, "radius");
            finite(g.gamma_s_rad, "gamma_s");
        }
    }
    let Ok(truth) = Truth::new(&pass) else {
        return;
    };
    if let Ok(a) = truth.at(pass.duration_s) {
        for v in a.as_array() {
            finite(v, "true attitude");
        }
    }
    let samples = pass.duration_s / pass.sample_interval_s;
    if samples.is_nan() || samples > MAX_SIMULATED_SAMPLES {
        return;
    }
    // Keep the estimator's share of the budget small as well.
    pass.estimator.cold_restarts = pass.estimator.cold_restarts.min(4);
    pass.estimator.warm_restarts = pass.estimator.warm_restarts.min(2);
    let Ok(rows) = simulate(&pass, &mut |_, _| {}) else {
        return;
    };
    for r in &rows {
        for v in r.truth.as_array() {
            finite(v, "simulated truth");
        }
    }
    let times: Vec<f64> = rows.iter().map(|r| r.t_s).collect();
    let temps: Vec<Vec<f64>> = rows.into_iter().map(|r| r.temps_k).collect();
    if let Ok(out) = run_pass_on_temperatures(&pass, &times, &temps, &mut |_, _, _| {}) {
        for r in &out.records {
            if let Some(e) = r.error_deg {
                finite(e, "estimate error");
            }
        }
    }
});
