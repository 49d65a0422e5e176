//! Regression tests for the crashes the fuzz targets found (`crates/thermatt-fuzz`, `docs/RELIABILITY.md`), so
//! that the normal test suite catches them without fuzzing. Each test is named after its target and finding.

use thermatt::ihcp::{BeckConfig, IhcpError, PlateEstimator, Sample};
use thermatt::orbit::{OrbitError, TleErrorKind, TleLine, TleOrbit};
use thermatt::sensor::{drtp1, drtp2};

const L1: &str = "1 00005U 58002B   00179.78495062  .00000023  00000-0  28098-4 0  4753";
const L2: &str = "2 00005  34.2682 348.7242 1859667 331.7664  19.3264 10.82419157413667";

/// `ffi` target: a TLE whose checksum column held a character below `'0'` made sgp4 2.4 compute
/// `content[68] - b'0'` in `u8` and panic with "attempt to subtract with overflow" (builds with overflow checks,
/// e.g. `cargo test`). Any non-digit checksum is now a typed `BadChecksum` on its line.
#[test]
fn fuzz_ffi_tle_checksum_below_zero_digit() {
    assert!(TleOrbit::from_lines(L1.as_bytes(), L2.as_bytes()).is_ok());
    // A space there is trailing whitespace, which is trimmed (then the line is too short: BadLength).
    for c in [b'!', b'"', b'+', b'-', b'.', b'/', b':', b'A', 0x01, 0x7f, 0xff] {
        for line in [TleLine::Line1, TleLine::Line2] {
            let (mut a, mut b) = (L1.as_bytes().to_vec(), L2.as_bytes().to_vec());
            match line {
                TleLine::Line1 => a[68] = c,
                _ => b[68] = c,
            }
            let e = TleOrbit::from_lines(&a, &b).unwrap_err();
            assert_eq!(
                e,
                OrbitError::TleParse {
                    kind: TleErrorKind::BadChecksum,
                    line,
                    start: 68,
                    end: 69
                },
                "checksum byte {c:#04x} on {line:?}"
            );
        }
    }
}

/// `inverse` target: a thermocouple noise σ_T near `f64::MAX` passed the configuration check (it is finite),
/// and σ_q = κ σ_T of every flux estimate was +inf: an output marked valid with an infinite field. σ_T² must
/// now not overflow, and an estimate whose σ_q (or flux, or model state) is not finite re-initialises the
/// solver instead of being returned, which the f32 build reaches with any σ_T beyond f32's range.
#[test]
fn fuzz_inverse_huge_noise_sigma_gives_no_infinite_sigma_q() {
    for spec in [drtp1(), drtp2()] {
        let cfg = BeckConfig::new(&spec, 1.0, f64::MAX, 4);
        assert!(matches!(
            PlateEstimator::<f64>::new(&spec, cfg),
            Err(IhcpError::InvalidConfig { field: "sigma_t_k", .. })
        ));
        // Finite in f64, infinite once converted to f32 (> 3.4e38 K).
        let cfg = BeckConfig::new(&spec, 1.0, 1e39, 4);
        let mut est = PlateEstimator::<f32>::new(&spec, cfg).unwrap();
        let mut estimates = 0;
        for k in 0..60 {
            let t = f64::from(k);
            let out = est.push(Sample::new(t, 293.15 + 0.01 * k as f32));
            if let Some(q) = out.estimate {
                estimates += 1;
                assert!(q.sigma_w_m2.is_finite() && q.absorbed_flux_w_m2.is_finite(), "{q:?}");
            }
        }
        // The f64 build of the same stream does produce estimates (σ_q is finite there), so the loop above
        // exercised the update path.
        let mut est64 = PlateEstimator::<f64>::new(&spec, cfg).unwrap();
        let made = (0..60)
            .filter_map(|k| {
                est64
                    .push(Sample::new(f64::from(k), 293.15 + 0.01 * f64::from(k)))
                    .estimate
            })
            .inspect(|q| assert!(q.sigma_w_m2.is_finite()))
            .count();
        assert!(made > 0);
        assert_eq!(estimates, 0, "an f32 estimate with σ_T beyond f32's range");
    }
}

/// `attitude` target: with `faithful_steps` (take every finite vector step, as the dissertation does) a descent
/// at gimbal lock took a step of ≈ 1e30 rad in roll, and `Solution::attitude` came back with roll ≈ 2.25e15 rad,
/// outside the definition range: `wrap_pi` computed x − 2π·⌊(x + π)/2π⌋, whose rounding exceeds 2π once
/// |x| ≳ 1e16 (f64) or ≳ 3e7 (f32). Such angles now take the exact remainder.
#[test]
fn fuzz_attitude_huge_step_is_still_reduced() {
    use thermatt::frames::{wrap_pi, Attitude};
    let pi = core::f64::consts::PI;
    for x in [
        1e16,
        -1e16,
        2.251_799_813_685_241_8e15,
        3.5e30,
        -3.5e30,
        1e300,
        f64::MAX,
        -f64::MAX,
    ] {
        let r = wrap_pi(x);
        assert!(r <= pi && r > -pi, "wrap_pi({x}) = {r}");
        for a in [
            Attitude::new(0.3, -0.2, x),
            Attitude::new(x, x, x),
            Attitude::new(1e30, 0.0, x),
        ] {
            let a = a.unwrap().reduced();
            assert!(a.is_reduced(), "{a:?}");
        }
    }
    for x in [3.4e7f32, -1e10, 1e30, f32::MAX] {
        let r = wrap_pi(x);
        assert!(
            r <= core::f32::consts::PI && r > -core::f32::consts::PI,
            "wrap_pi({x}_f32) = {r}"
        );
        assert!(Attitude::new(0.1f32, x, x).unwrap().reduced().is_reduced());
    }
    // Angles that were already handled keep their exact values.
    assert_eq!(wrap_pi(7.0), 7.0 - 2.0 * pi);
    assert_eq!(wrap_pi(pi), pi);
    assert_eq!(wrap_pi(-pi), pi);
}
