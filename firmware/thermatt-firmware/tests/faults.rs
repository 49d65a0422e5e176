//! The on-target fault-injection campaign (issue 11): when `THERMATT_QEMU_FAULTS_LOG` names a log of the QEMU run
//! of `thermatt-qemu-faults` (`firmware/check.sh` sets it), its per-level and per-site tallies are checked with the
//! host campaign's criteria (`host-tests/tests/fault_injection.rs`): no escape and no crash under FULL, every
//! configuration and state flip detected under STANDARD (CRC-32C detects every single-bit error) with escapes
//! below 1 %, and at least one escape without protection (so the harness is not vacuous).
#![cfg(not(target_os = "none"))]

mod common;

use std::collections::BTreeMap;

/// The `key=value` fields of a line after its first word.
fn fields(line: &str) -> BTreeMap<&str, &str> {
    line.split_whitespace()
        .skip(1)
        .filter_map(|kv| kv.split_once('='))
        .collect()
}

/// Counts of one `faults` or `faults_site` line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Counts {
    injections: u64,
    harmless: u64,
    detected: u64,
    rejected: u64,
    escaped: u64,
    crashed: u64,
}

fn counts(f: &BTreeMap<&str, &str>) -> Counts {
    let n = |k: &str| -> u64 {
        f.get(k)
            .unwrap_or_else(|| panic!("no {k}= in {f:?}"))
            .parse()
            .unwrap_or_else(|e| panic!("{k}: {e}"))
    };
    let c = Counts {
        injections: n("injections"),
        harmless: n("harmless"),
        detected: n("detected"),
        rejected: n("rejected"),
        escaped: n("escaped"),
        crashed: n("crashed"),
    };
    assert_eq!(
        c.harmless + c.detected + c.rejected + c.escaped + c.crashed,
        c.injections,
        "outcomes do not add up: {c:?}"
    );
    c
}

/// Per level: the total and the per-site counts.
fn parse(log: &str) -> BTreeMap<String, (Counts, BTreeMap<String, Counts>)> {
    let mut levels: BTreeMap<String, (Counts, BTreeMap<String, Counts>)> = BTreeMap::new();
    for line in log.lines() {
        if line.starts_with("faults ") {
            let f = fields(line);
            let level = f["level"].to_string();
            let prev = levels.insert(level.clone(), (counts(&f), BTreeMap::new()));
            assert!(prev.is_none(), "level {level} twice");
        }
    }
    for line in log.lines().filter(|l| l.starts_with("faults_site ")) {
        let f = fields(line);
        let (_, sites) = levels
            .get_mut(f["level"])
            .unwrap_or_else(|| panic!("site line before its level: {line}"));
        sites.insert(f["site"].to_string(), counts(&f));
    }
    levels
}

#[test]
fn qemu_fault_injection_meets_the_targets() {
    let Some(log) = common::qemu_log("THERMATT_QEMU_FAULTS_LOG") else {
        return;
    };
    assert!(log.lines().any(|l| l == "result ok"), "the QEMU run did not finish");
    let levels = parse(&log);
    assert_eq!(
        levels.keys().map(String::as_str).collect::<Vec<_>>(),
        ["full", "none", "standard"],
        "every protection level ran"
    );
    for (level, (total, sites)) in &levels {
        let sum = sites.values().fold(0, |a, c| a + c.injections);
        assert_eq!(sum, total.injections, "{level}: per-site injections add up");
        let expected_sites = if level == "full" { 6 } else { 5 };
        assert_eq!(sites.len(), expected_sites, "{level}: {sites:?}");
        // Not vacuous: enough injections that a 1 % escape rate would show (P(0 | 1 %, 300) = e^-3 at the least),
        // and every site hit.
        assert!(total.injections >= 300, "{level}: {total:?}");
        assert!(sites.values().all(|c| c.injections > 0), "{level}: {sites:?}");
        assert_eq!(total.crashed, 0, "{level}: {total:?}");
    }
    // The checkpoints cover sunlit and shadow (entry at 1300 s; the inverse solvers' window clears the step 22 s
    // later).
    let times: Vec<f64> = log
        .lines()
        .filter(|l| l.starts_with("faults_checkpoint level=full "))
        .map(|l| fields(l)["t"].parse().unwrap())
        .collect();
    assert!(times.len() >= 8, "{times:?}");
    assert!(
        times.iter().any(|&t| t < 1300.0) && times.iter().any(|&t| t > 1322.0),
        "{times:?}"
    );

    let (full, full_sites) = &levels["full"];
    assert_eq!(full.escaped, 0, "FULL: {full:?} {full_sites:?}");
    assert!(
        full.detected * 4 > full.injections,
        "FULL detects a large share: {full:?}"
    );

    let (standard, standard_sites) = &levels["standard"];
    for site in ["config", "state"] {
        let c = standard_sites[site];
        // CRC-32C detects every single-bit error, so every flip at rest is caught.
        assert_eq!(c.detected, c.injections, "STANDARD {site}: {c:?}");
    }
    assert!(
        standard.escaped * 100 < standard.injections,
        "STANDARD escapes stay below 1 %: {standard:?} {standard_sites:?}"
    );

    let (none, _) = &levels["none"];
    assert!(none.escaped > 0, "without protection some upsets escape: {none:?}");
    println!(
        "QEMU fault injection: none {none:?}\n  standard {standard:?}\n  full {full:?}\n  ({} checkpoints)",
        times.len()
    );
}

#[test]
fn the_log_parser_reads_the_target_lines() {
    let log = "faults level=none injections=3 harmless=1 detected=0 rejected=1 escaped=1 crashed=0 checkpoints=2 \
               seed=11 ticks_ns=5\n\
               faults_site level=none site=config injections=2 harmless=1 detected=0 rejected=0 escaped=1 crashed=0\n\
               faults_site level=none site=state injections=1 harmless=0 detected=0 rejected=1 escaped=0 crashed=0\n";
    let levels = parse(log);
    let (total, sites) = &levels["none"];
    assert_eq!((total.injections, total.escaped, total.rejected), (3, 1, 1));
    assert_eq!(sites["config"].escaped, 1);
    assert_eq!(sites["state"].rejected, 1);
}

#[test]
#[should_panic(expected = "outcomes do not add up")]
fn the_log_parser_rejects_counts_that_do_not_add_up() {
    parse("faults level=full injections=3 harmless=1 detected=1 rejected=0 escaped=0 crashed=0\n");
}
