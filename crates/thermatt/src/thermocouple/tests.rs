//! Spot values from the printed NIST tables and the error paths. The full comparison against an independent
//! implementation at ≥ 1000 points per type is `crates/thermatt/tests/thermocouple_nist.rs`.

use super::*;
extern crate std;
use std::string::ToString;

/// NIST Monograph 175 table values (mV, rounded to 1 µV), so the tolerance is half a table digit.
const TABLE_TOLERANCE_MV: f64 = 0.0005 + 1e-9;

#[test]
fn type_k_matches_printed_table() {
    // Monograph 175 Table 4.3.x (type K, reference junction 0 °C).
    for (t, e) in [
        (-270.0, -6.458),
        (-200.0, -5.891),
        (-100.0, -3.554),
        (0.0, 0.0),
        (100.0, 4.096),
        (127.0, 5.206), // near a₂ of the exponential term
        (300.0, 12.209),
        (500.0, 20.644),
        (1000.0, 41.276),
        (1372.0, 54.886),
    ] {
        let got = ThermocoupleType::K.emf_mv(t).unwrap();
        assert!((got - e).abs() <= TABLE_TOLERANCE_MV, "K E({t}) = {got}, table {e}");
    }
}

#[test]
fn type_t_matches_printed_table() {
    for (t, e) in [
        (-270.0, -6.258),
        (-200.0, -5.603),
        (-100.0, -3.379),
        (0.0, 0.0),
        (100.0, 4.279),
        (200.0, 9.288),
        (400.0, 20.872),
    ] {
        let got = ThermocoupleType::T.emf_mv(t).unwrap();
        assert!((got - e).abs() <= TABLE_TOLERANCE_MV, "T E({t}) = {got}, table {e}");
    }
}

#[test]
fn exponential_term_is_present_for_type_k() {
    // Without a₀ exp(a₁ (t − a₂)²) E(127 °C) would be 0.1186 mV lower: 30 table digits.
    let e = ThermocoupleType::K.emf_mv(126.9686).unwrap();
    let poly_only = horner(nist::K_DIRECT[1].c, 126.9686);
    assert!((e - poly_only - 0.1185976).abs() < 1e-9, "{e} vs {poly_only}");
}

#[test]
fn seebeck_matches_central_difference() {
    for tc in [ThermocoupleType::K, ThermocoupleType::T] {
        let [lo, hi] = tc.temperature_range_c();
        let mut t = lo + 1.0;
        while t < hi - 1.0 {
            let h = 1e-3;
            let fd = (tc.emf_mv(t + h).unwrap() - tc.emf_mv(t - h).unwrap()) / (2.0 * h);
            let s = tc.seebeck_mv_per_c(t).unwrap();
            // Central-difference error h² E‴/6 and rounding 1e-16 · 50 mV / h ≈ 5e-12 mV/°C. E‴ is largest
            // near −270 °C, where S rises from 0.001 mV/°C tenfold within 20 °C: 1e-5 relative covers it.
            // A wrong derivative coefficient would be off by ≥ 1e-3 relative.
            assert!((fd - s).abs() < 1e-10 + 1e-5 * s.abs(), "{tc} S({t}) = {s}, fd {fd}");
            t += 7.3;
        }
    }
}

#[test]
fn newton_removes_the_inverse_bias() {
    for tc in [ThermocoupleType::K, ThermocoupleType::T] {
        for t in [-150.0, -20.0, 25.0, 127.0, 380.0] {
            let e = tc.emf_mv(t).unwrap();
            let raw = tc.temperature_c_with_steps(e, 0).unwrap();
            let one = tc.temperature_c_with_steps(e, 1).unwrap();
            let two = tc.temperature_c(e).unwrap();
            let band = tc.inverse_polynomial_error_band_c(e).unwrap();
            assert!(
                raw - t >= band[0] - 1e-3 && raw - t <= band[1] + 1e-3,
                "{tc} {t}: raw {raw}"
            );
            assert!((one - t).abs() <= 1e-3, "{tc} {t}: one step {one}");
            assert!((two - t).abs() <= 1e-9, "{tc} {t}: two steps {two}");
        }
    }
}

#[test]
fn cold_junction_compensation() {
    // A K junction at 100 °C read by a meter at 25 °C: E_meas = 4.096 − 1.000 mV (table values).
    let t = ThermocoupleType::K
        .compensated_temperature_c(4.096 - 1.000, 25.0)
        .unwrap();
    assert!((t - 100.0).abs() < 0.02, "{t}");
    // Exactly: E_meas = E(t) − E(t_cj) round-trips for both types, also across 0 mV where the range changes.
    for tc in [ThermocoupleType::K, ThermocoupleType::T] {
        for (t_hot, t_cj) in [(-5.0, 30.0), (10.0, -40.0), (250.0, 20.0), (-190.0, 60.0)] {
            let e_meas = tc.emf_mv(t_hot).unwrap() - tc.emf_mv(t_cj).unwrap();
            let t = tc.compensated_temperature_c(e_meas, t_cj).unwrap();
            assert!((t - t_hot).abs() < 1e-9, "{tc}: {t} vs {t_hot}");
        }
    }
}

#[test]
fn range_errors_carry_the_value() {
    assert_eq!(
        ThermocoupleType::T.emf_mv(400.5),
        Err(ThermocoupleError::TemperatureOutOfRange {
            thermocouple: ThermocoupleType::T,
            temperature_c: 400.5,
            min_c: -270.0,
            max_c: 400.0
        })
    );
    match ThermocoupleType::K.temperature_c(60.0) {
        Err(ThermocoupleError::EmfOutOfRange { emf_mv, max_mv, .. }) => {
            assert_eq!(emf_mv, 60.0);
            assert!((max_mv - 54.886).abs() < 5e-4);
        }
        other => panic!("{other:?}"),
    }
    // Below −200 °C the inverse is not defined: E(−250 °C) is rejected.
    let e = ThermocoupleType::T.emf_mv(-250.0).unwrap();
    assert!(matches!(
        ThermocoupleType::T.temperature_c(e),
        Err(ThermocoupleError::EmfOutOfRange { .. })
    ));
    // E_total, not E_meas, decides: 20 mV measured at a 25 °C cold junction is beyond type T's 20.872 mV.
    match ThermocoupleType::T.compensated_temperature_c(20.0, 25.0) {
        Err(ThermocoupleError::EmfOutOfRange { emf_mv, .. }) => assert!((emf_mv - 20.992).abs() < 1e-3),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        ThermocoupleType::K.compensated_temperature_c(1.0, 2000.0),
        Err(ThermocoupleError::ColdJunctionOutOfRange { cold_junction_c, .. }) if cold_junction_c == 2000.0
    ));
    // NaN is a range error, never a NaN result.
    assert!(ThermocoupleType::K.temperature_c(f64::NAN).is_err());
    assert!(ThermocoupleType::K.emf_mv(f64::NAN).is_err());
    assert!(ThermocoupleType::K.compensated_temperature_c(1.0, f64::NAN).is_err());
    let text = ThermocoupleType::K.emf_mv(-300.0).unwrap_err().to_string();
    assert!(text.contains("-300"), "{text}");
}

#[test]
fn f32_wrappers_round_once() {
    let t = ThermocoupleType::K.temperature_c_f32(4.096).unwrap();
    let t64 = ThermocoupleType::K.temperature_c(f64::from(4.096f32)).unwrap();
    assert_eq!(t, t64 as f32);
    let e = ThermocoupleType::T.emf_mv_f32(100.0).unwrap();
    assert!((e - 4.279).abs() < 5e-4);
}
