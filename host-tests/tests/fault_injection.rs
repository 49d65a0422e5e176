//! A CI-sized fault-injection campaign (issue 11): single-bit upsets of the estimator on the case-2 pass under each
//! protection level. The full campaign (100 000 injections per level) is `thermatt fault-inject`; its figures are
//! in docs/RELIABILITY.md.

use host_tests::fixtures_dir;
use thermatt::estimator::Protection;
use thermatt_cli::commands::simulate_pass::PassFile;
use thermatt_cli::fault_injection::{checkpoints, inject, Outcome, Site, Tallies, Tally};

/// Injections per level: enough that a 1 % escape rate would show ~15 escapes (P(0 | 1 %) = e^-15).
const INJECTIONS: u64 = 1500;

fn campaign(protection: Protection) -> (Tally, Vec<(Site, Tally)>) {
    let mut pass = PassFile::load(&fixtures_dir().join("passes").join("case2-orbit.toml")).unwrap();
    // Sunlit start and the first shadow entry: 2400 s, checkpoints every 150 s after warm-up.
    pass.duration_s = 2400.0;
    let cps = checkpoints(&pass, protection, 150.0, 12).unwrap();
    assert!(cps.len() >= 8, "{} checkpoints", cps.len());
    let mut tallies = Tallies::default();
    for i in 0..INJECTIONS {
        let r = inject(&cps, protection, 2026, i);
        tallies.add(r.site, r.outcome);
        assert_ne!(r.outcome, Outcome::Crash, "injection {i} at {:?} panicked", r.site);
    }
    (tallies.total, tallies.sites(protection).collect())
}

#[test]
fn full_protection_lets_no_upset_escape() {
    let (total, sites) = campaign(Protection::FULL);
    assert_eq!(total.escaped, 0, "{total:?} {sites:?}");
    assert_eq!(total.crashed, 0);
    // Not vacuous: a large share of the upsets is detected, and every site was hit.
    assert!(total.detected * 4 > total.injections, "{total:?}");
    assert!(sites.iter().all(|(_, t)| t.injections > 100), "{sites:?}");
}

#[test]
fn standard_protection_catches_every_upset_of_configuration_and_state() {
    let (total, sites) = campaign(Protection::STANDARD);
    for (site, t) in &sites {
        if matches!(site, Site::Config | Site::State) {
            // CRC-32C detects every single-bit error, so every flip at rest is caught.
            assert_eq!(t.detected, t.injections, "{site:?}: {t:?}");
        }
    }
    assert_eq!(total.crashed, 0);
    // Without dual execution some upsets of the buffers may escape; they must stay rare.
    assert!(total.rate(total.escaped) < 0.01, "{total:?} {sites:?}");
}

#[test]
fn unprotected_estimator_lets_upsets_escape() {
    // The baseline the protections are measured against: without checks, some flips give a wrong valid estimate.
    let (total, _) = campaign(Protection::NONE);
    assert!(total.escaped > 0, "{total:?}");
    assert_eq!(total.crashed, 0, "{total:?}");
}
