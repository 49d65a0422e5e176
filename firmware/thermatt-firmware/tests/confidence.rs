//! The issue-12 cost scenario (`thermatt_firmware::cost`) run on the host in f32; and, when
//! `THERMATT_QEMU_CONFIDENCE_LOG` names a log of `thermatt-qemu-confidence` (`firmware/check.sh` sets it), the
//! target's printed results against this host run: every `cost …` line, less its instruction count, identical
//! (the same f32 code with the same `libm`, as in `tests/demo.rs`).
#![cfg(all(not(target_os = "none"), feature = "emulator"))]

mod common;

use thermatt_firmware::cost::{self, Outcome, Snapshot, WindowPass, WINDOW_LENGTHS};

fn host_lines() -> Vec<(String, Outcome)> {
    let mut out = Vec::new();
    let mut line = |name: &str, o: Outcome| {
        let mut s = String::new();
        cost::write_outcome(&mut s, name, &o).unwrap();
        out.push((s, o));
    };
    let mut slot = None;
    cost::snapshot_case(&mut slot).unwrap();
    let case = slot.unwrap();
    for kind in Snapshot::ALL {
        let mut s = cost::solve_snapshot(&case, kind).unwrap();
        line(kind.name(), Outcome::of_solution(&s, &case.truth));
        if kind == Snapshot::Weighted {
            let before = s.evaluations;
            cost::qualify_again(&case, kind, &mut s).unwrap();
            let mut o = Outcome::of_solution(&s, &case.truth);
            o.evaluations = s.evaluations - before;
            line("qualify", o);
        }
    }
    let mut slot = None;
    WindowPass::build_into(&mut slot).unwrap();
    let pass = slot.unwrap();
    let models = pass.models();
    let epochs = pass.epochs(&models);
    let s = cost::solve_window_snapshot(&epochs).unwrap();
    line("window-snapshot", Outcome::of_solution(&s, &pass.truth));
    for k in WINDOW_LENGTHS {
        let w = cost::fit_window(&epochs, k).unwrap();
        line(&format!("window-{k}"), Outcome::of_window(&w, &pass.truth));
    }
    out
}

/// What the measured calls must deliver on the host, so that the instruction counts are of working solves: the
/// weighted snapshots confident and within 3σ of the truth of the unperturbed fluxes (the ±3 % perturbation moves
/// the minimum by ≈ 1.3°); `qualify` alone reproducing the weighted solve's verdict and bound in one evaluation;
/// the window fits (noise-free fluxes) at the truth within 1e-3°, confident from 5 epochs on, their 1σ shrinking
/// with the window.
#[test]
fn cost_scenario_solves_are_the_intended_ones() {
    let lines = host_lines();
    for (l, _) in &lines {
        println!("{l}");
    }
    let get = |name: &str| {
        lines
            .iter()
            .find(|(l, _)| l.starts_with(&format!("cost name={name} ")))
            .unwrap()
            .1
    };
    for name in ["snapshot-weighted", "snapshot-huber"] {
        let o = get(name);
        let sigma = o.sigma_deg.unwrap();
        assert!(o.confident && o.err_deg <= 3.0 * sigma, "{name}: {o:?}");
    }
    assert!(get("snapshot-huber").irls_passes > 0);
    let (w, q) = (get("snapshot-weighted"), get("qualify"));
    assert_eq!(
        (q.confident, q.doubt, q.sigma_deg, q.evaluations),
        (w.confident, w.doubt, w.sigma_deg, 1)
    );
    let mut last = f32::INFINITY;
    for k in WINDOW_LENGTHS {
        let o = get(&format!("window-{k}"));
        assert!(o.err_deg <= 1e-3, "window-{k}: {o:?}");
        assert!(o.confident || k == 1, "window-{k}: {o:?}");
        let sigma = o.sigma_deg.unwrap();
        assert!(sigma < last, "window-{k}: 1σ {sigma}° not below {last}°");
        last = sigma;
    }
    assert!(get("window-snapshot").err_deg <= 1e-3);
}

#[test]
fn qemu_cost_results_match_the_host_run() {
    let Some(log) = common::qemu_log("THERMATT_QEMU_CONFIDENCE_LOG") else {
        return;
    };
    let target: Vec<&str> = log
        .lines()
        .filter(|l| l.starts_with("cost "))
        .map(|l| l.split(" instructions=").next().unwrap())
        .collect();
    let host: Vec<String> = host_lines().into_iter().map(|(l, _)| l).collect();
    assert_eq!(target.len(), host.len(), "number of measurements");
    for (t, h) in target.iter().zip(&host) {
        assert_eq!(t, h, "target vs host");
    }
    assert!(log.lines().any(|l| l == "result ok"));
    println!(
        "{} / {} cost lines identical to the host f32 run",
        target.len(),
        host.len()
    );
}
