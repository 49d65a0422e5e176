//! TLE orbits through SGP4 (the `sgp4` crate, built `no_std` with `libm`).
//!
//! ## Model choices
//!
//! * **WGS-72 / AFSPC compatibility mode.** NORAD element sets are fitted with SGP4 on the WGS-72 constants, so
//!   [`TleOrbit`] uses `sgp4::Constants::from_elements_afspc_compatibility_mode` and
//!   `propagate_afspc_compatibility_mode`. That is also the mode in which the Vallado et al. (2006) verification
//!   vectors are reproduced (tested below).
//! * **Frame.** SGP4 positions are in TEME (true equator, mean equinox of date). The rest of the crate treats them
//!   as the planet's equatorial frame XYZ, while the dated Sun model is mean-of-date. The two frames differ by
//!   nutation and the equation of the equinoxes, a rotation of at most ~20″ (< 0.006°), below the accuracy of the
//!   method (stability studies vary the orbit by 0.05°–0.15°). Earth's rotation does not enter: the flux models
//!   treat the planet as a uniform sphere, so only the direction of r relative to S matters.
//! * **Altitude** is |r| − R with R the mean radius of Table 4.2 (6371 km), a spherical altitude, as the
//!   dissertation's θ₀ needs; it is not a geodetic height.
//! * **Elapsed time.** Minutes since the TLE epoch are SI minutes on the TT scale
//!   ([`UtcEpoch::seconds_since`]), so a leap second between the epochs is counted.
//! * **Axes.** n̂ is the component of the velocity perpendicular to r̂, normalised; b = n × r
//!   ([`frames::orbital_frame_from_axes`]).

use core::fmt::{self, Write as _};
use nalgebra::Vector3;
use sgp4::chrono::{Datelike, Timelike};

use super::{OrbitError, OrbitInput, OrbitState, TleElementsError, TleErrorKind, TleLine, TlePropagationError};
use crate::frames;
use crate::planet::Planet;
use crate::time::UtcEpoch;

/// The largest |time from the TLE epoch| accepted by [`TleOrbit::state_at_minutes_since_epoch`]: 300 years in
/// minutes, the span of [`UtcEpoch`]. It bounds SGP4's deep-space resonance integration, which steps through
/// the whole interval in 720-minute steps.
pub const MAX_MINUTES_FROM_EPOCH: f64 = 300.0 * 366.0 * 1440.0;

/// An SGP4 orbit from a two-line element set.
#[derive(Debug, Clone)]
pub struct TleOrbit {
    constants: sgp4::Constants,
    epoch: UtcEpoch,
    norad_id: u64,
    mean_radius_m: f64,
}

/// Removes trailing ASCII whitespace (a line read from a file may keep `\r`, `\n` or padding).
fn trim_end(line: &[u8]) -> &[u8] {
    let mut end = line.len();
    while end > 0 && line.get(end - 1).is_some_and(|c| c.is_ascii_whitespace()) {
        end -= 1;
    }
    line.get(..end).unwrap_or(line)
}

/// Length of a TLE line.
const TLE_LINE_LEN: usize = 69;

/// Rejects a checksum column (69) that is not a digit, before `sgp4` sees the lines: `sgp4` 2.4 computes
/// `content[68] - b'0'` in `u8`, which overflows (a panic with overflow checks on) for a character below `'0'`.
/// The error is the one `sgp4` reports for a wrong digit. Lines of the wrong length are left to `sgp4`.
/// (Found by the `ffi` fuzz target; regression test `fuzz_ffi_tle_checksum_below_zero_digit` in
/// `tests/fuzz_regressions.rs`.)
fn check_checksum_characters(line1: &[u8], line2: &[u8]) -> Result<(), OrbitError> {
    if line1.len() != TLE_LINE_LEN || line2.len() != TLE_LINE_LEN {
        return Ok(());
    }
    for (line, content) in [(TleLine::Line1, line1), (TleLine::Line2, line2)] {
        if !content.get(TLE_LINE_LEN - 1).is_some_and(u8::is_ascii_digit) {
            return Err(OrbitError::TleParse {
                kind: TleErrorKind::BadChecksum,
                line,
                start: TLE_LINE_LEN - 1,
                end: TLE_LINE_LEN,
            });
        }
    }
    Ok(())
}

impl TleOrbit {
    /// Parses a TLE (the two 69-character lines; trailing whitespace is ignored) for an Earth orbit.
    pub fn from_lines(line1: &[u8], line2: &[u8]) -> Result<Self, OrbitError> {
        Self::from_lines_for_planet(line1, line2, Planet::Earth)
    }

    /// As [`TleOrbit::from_lines`], naming the planet: anything but [`Planet::Earth`] is rejected, since SGP4 is an
    /// Earth model.
    pub fn from_lines_for_planet(line1: &[u8], line2: &[u8], planet: Planet) -> Result<Self, OrbitError> {
        if planet != Planet::Earth {
            return Err(OrbitError::TleRequiresEarth { planet });
        }
        let (line1, line2) = (trim_end(line1), trim_end(line2));
        check_checksum_characters(line1, line2)?;
        let elements = sgp4::Elements::from_tle(line1, line2).map_err(|e| parse_error(&e))?;
        let constants = sgp4::Constants::from_elements_afspc_compatibility_mode(&elements).map_err(|e| {
            OrbitError::TleElements {
                error: elements_error(&e),
            }
        })?;
        let dt = &elements.datetime;
        let narrow = |x: u32| u8::try_from(x).unwrap_or(u8::MAX);
        let second = f64::from(dt.second()) + f64::from(dt.nanosecond()) * 1e-9;
        let epoch = UtcEpoch::from_calendar(
            dt.year(),
            narrow(dt.month()),
            narrow(dt.day()),
            narrow(dt.hour()),
            narrow(dt.minute()),
            second,
        )
        .map_err(|error| OrbitError::TleEpoch { error })?;
        Ok(TleOrbit {
            constants,
            epoch,
            norad_id: elements.norad_id,
            mean_radius_m: planet.constants().mean_radius_m,
        })
    }

    /// The TLE epoch (UTC).
    pub fn epoch(&self) -> UtcEpoch {
        self.epoch
    }

    /// The NORAD catalogue number.
    pub fn norad_id(&self) -> u64 {
        self.norad_id
    }

    /// The state at a UTC epoch.
    pub fn state_at(&self, epoch: &UtcEpoch) -> Result<OrbitState, OrbitError> {
        self.state_at_minutes_since_epoch(epoch.seconds_since(&self.epoch) / 60.0)
    }

    /// The state `minutes` (SI minutes, may be negative) after the TLE epoch.
    ///
    /// Errors: a non-finite time, or |minutes| > [`MAX_MINUTES_FROM_EPOCH`] (as a propagation error); an SGP4
    /// propagation failure; a position inside the planet; a non-finite or purely radial state.
    pub fn state_at_minutes_since_epoch(&self, minutes: f64) -> Result<OrbitState, OrbitError> {
        super::finite(OrbitInput::MinutesSinceEpoch, minutes)?;
        if !(libm::fabs(minutes) <= MAX_MINUTES_FROM_EPOCH) {
            return Err(OrbitError::TleTooFarFromEpoch {
                minutes_since_epoch: minutes,
                limit_minutes: MAX_MINUTES_FROM_EPOCH,
            });
        }
        let prediction = self
            .constants
            .propagate_afspc_compatibility_mode(sgp4::MinutesSinceEpoch(minutes))
            .map_err(|e| OrbitError::TlePropagation {
                error: propagation_error(&e),
                minutes_since_epoch: minutes,
            })?;
        let position = Vector3::from(prediction.position) * 1e3; // km → m
        let velocity = Vector3::from(prediction.velocity) * 1e3; // km/s → m/s
        let degenerate = OrbitError::TleDegenerateState {
            minutes_since_epoch: minutes,
        };
        if !(position.iter().chain(velocity.iter()).all(|x| x.is_finite())) {
            return Err(degenerate);
        }
        let radius = position.norm();
        if !(radius > self.mean_radius_m) {
            return Err(OrbitError::TleInsidePlanet {
                radius_m: radius,
                mean_radius_m: self.mean_radius_m,
                minutes_since_epoch: minutes,
            });
        }
        let radial = position / radius;
        // n̂ = normalise(v − (v·r̂) r̂): the transversal direction, toward the motion.
        let v_perp = velocity - radial * velocity.dot(&radial);
        let transversal = v_perp.try_normalize(f64::EPSILON * velocity.norm()).ok_or(degenerate)?;
        Ok(OrbitState {
            position_m: position,
            velocity_m_s: velocity,
            radius_m: radius,
            altitude_m: radius - self.mean_radius_m,
            radial_eq: radial,
            transversal_eq: transversal,
            b_matrix: frames::orbital_frame_from_axes(&transversal, &radial),
            arg_latitude_rad: None,
            true_anomaly_rad: None,
        })
    }
}

fn propagation_error(e: &sgp4::Error) -> TlePropagationError {
    match *e {
        sgp4::Error::OutOfRangeEccentricity { eccentricity, .. } => {
            TlePropagationError::OutOfRangeEccentricity { eccentricity }
        }
        sgp4::Error::OutOfRangePerturbedEccentricity { eccentricity, .. } => {
            TlePropagationError::OutOfRangePerturbedEccentricity { eccentricity }
        }
        sgp4::Error::NegativeSemiLatusRectum { .. } => TlePropagationError::NegativeSemiLatusRectum,
    }
}

fn elements_error(e: &sgp4::ElementsError) -> TleElementsError {
    match e {
        sgp4::ElementsError::KozaiElementsError(sgp4::KozaiElementsError::NegativeKozaiMeanMotion) => {
            TleElementsError::NegativeKozaiMeanMotion
        }
        sgp4::ElementsError::KozaiElementsError(sgp4::KozaiElementsError::NegativeBrouwerMeanMotion) => {
            TleElementsError::NegativeBrouwerMeanMotion
        }
        sgp4::ElementsError::OutOfRangeEpochEccentricity(sgp4::OutOfRangeEpochEccentricity(eccentricity)) => {
            TleElementsError::OutOfRangeEpochEccentricity {
                eccentricity: *eccentricity,
            }
        }
    }
}

/// A fixed buffer that collects formatted text, silently truncating.
struct TextBuffer {
    bytes: [u8; 192],
    len: usize,
}

impl fmt::Write for TextBuffer {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        for &b in s.as_bytes() {
            if let Some(slot) = self.bytes.get_mut(self.len) {
                *slot = b;
                self.len += 1;
            }
        }
        Ok(())
    }
}

impl TextBuffer {
    fn text(&self) -> &[u8] {
        self.bytes.get(..self.len).unwrap_or(&[])
    }

    /// The token after `key` (e.g. `what: `): letters and digits up to the next other character.
    fn field(&self, key: &[u8]) -> &[u8] {
        let text = self.text();
        let Some(at) = text.windows(key.len()).position(|w| w == key) else {
            return &[];
        };
        let rest = text.get(at + key.len()..).unwrap_or(&[]);
        let len = rest.iter().take_while(|c| c.is_ascii_alphanumeric()).count();
        rest.get(..len).unwrap_or(&[])
    }
}

fn parse_usize(digits: &[u8]) -> usize {
    digits.iter().take_while(|c| c.is_ascii_digit()).fold(0usize, |v, &c| {
        v.saturating_mul(10).saturating_add(usize::from(c.wrapping_sub(b'0')))
    })
}

/// Recovers the kind, line and columns of an `sgp4` TLE error.
///
/// `sgp4::TleError` (2.4) keeps these fields private and exposes them only through its derived `Debug` form
/// `Error { what: BadChecksum, line: Line1, start: 68, end: 69 }`, so that form is read back here. A test pins
/// the format; an unrecognised kind maps to [`TleErrorKind::Other`], never to a panic.
fn parse_error(e: &sgp4::TleError) -> OrbitError {
    let mut buf = TextBuffer {
        bytes: [0; 192],
        len: 0,
    };
    // Writing into TextBuffer cannot fail.
    let _ = write!(buf, "{e:?}");
    let kind = match buf.field(b"what: ") {
        b"BadChecksum" => TleErrorKind::BadChecksum,
        b"BadLength" => TleErrorKind::BadLength,
        b"BadFirstCharacter" => TleErrorKind::BadFirstCharacter,
        b"ExpectedFloat" => TleErrorKind::ExpectedFloat,
        b"ExpectedFloatWithAssumedDecimalPoint" => TleErrorKind::ExpectedFloatWithAssumedDecimalPoint,
        b"ExpectedInteger" => TleErrorKind::ExpectedInteger,
        b"ExpectedAlpha5" => TleErrorKind::ExpectedAlpha5,
        b"ExpectedSpace" => TleErrorKind::ExpectedSpace,
        b"ExpectedString" => TleErrorKind::ExpectedString,
        b"FloatWithAssumedDecimalPointTooLong" => TleErrorKind::FloatWithAssumedDecimalPointTooLong,
        b"NoradIdMismatch" => TleErrorKind::NoradIdMismatch,
        b"UnknownClassification" => TleErrorKind::UnknownClassification,
        b"FromYoOptFailed" => TleErrorKind::InvalidEpochDate,
        b"FromNumSecondsFromMidnightFailed" => TleErrorKind::InvalidEpochTime,
        _ => TleErrorKind::Other,
    };
    let line = match buf.field(b"line: ") {
        b"Line1" => TleLine::Line1,
        b"Line2" => TleLine::Line2,
        b"Both" => TleLine::Both,
        _ => TleLine::Unknown,
    };
    OrbitError::TleParse {
        kind,
        line,
        start: parse_usize(buf.field(b"start: ")),
        end: parse_usize(buf.field(b"end: ")),
    }
}

impl crate::integrity::Visit for TleOrbit {
    fn visit<V: crate::integrity::Visitor>(&mut self, v: &mut V) {
        let TleOrbit {
            constants,
            epoch,
            norad_id,
            mean_radius_m,
        } = self;
        // The SGP4 constants are a foreign type without public fields: they are checksummed through their Debug
        // text (every float prints its shortest round-trip form, so any bit change shows) and never flipped.
        v.debug(constants);
        crate::integrity::Visit::visit(epoch, v);
        v.tag(*norad_id);
        v.f64(mean_radius_m);
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use proptest::prelude::*;
    use std::string::String;

    // Vallado, Crawford, Hujsak & Kelso (2006), "Revisiting Spacetrack Report #3", AIAA 2006-6753, verification
    // set (SGP4-VER.TLE / tcppver.out), satellite 00005 ("TEME example"); the same vectors are in the sgp4 crate's
    // tests/test_cases.toml. Position km, velocity km/s, TEME.
    const L1_00005: &str = "1 00005U 58002B   00179.78495062  .00000023  00000-0  28098-4 0  4753";
    const L2_00005: &str = "2 00005  34.2682 348.7242 1859667 331.7664  19.3264 10.82419157413667";
    const VALLADO_00005: [(f64, [f64; 3], [f64; 3]); 3] = [
        (
            0.0,
            [7022.46529266, -1400.08296755, 0.03995155],
            [1.893841015, 6.405893759, 4.534807250],
        ),
        (
            360.0,
            [-7154.03120202, -3783.17682504, -3536.19412294],
            [4.741887409, -4.151817765, -2.093935425],
        ),
        (
            1440.0,
            [-938.55923943, -6268.18748831, -4294.02924751],
            [7.536105209, -0.427127707, 0.989878080],
        ),
    ];

    fn orbit_00005() -> TleOrbit {
        TleOrbit::from_lines(L1_00005.as_bytes(), L2_00005.as_bytes()).unwrap()
    }

    /// Replaces the checksum digit (column 69) with the correct one, so that a deliberately edited field is what
    /// the parser trips on.
    fn with_checksum(line: &str) -> String {
        let body = &line[..68];
        let sum: u32 = body
            .bytes()
            .map(|c| match c {
                b'-' => 1,
                b'0'..=b'9' => u32::from(c - b'0'),
                _ => 0,
            })
            .sum();
        std::format!("{body}{}", sum % 10)
    }

    fn assert_frame(s: &OrbitState) {
        let b = s.b_matrix;
        // Rows n, r, b orthonormal to rounding (~1e-16 per element).
        assert!((b * b.transpose() - nalgebra::Matrix3::identity()).norm() < 1e-14);
        assert!((b.determinant() - 1.0).abs() < 1e-14);
        assert_eq!(b.row(1).transpose(), s.radial_eq);
        assert_eq!(b.row(0).transpose(), s.transversal_eq);
        assert!((s.radial_eq - s.position_m / s.position_m.norm()).norm() < 1e-15);
        // Motion toward +n̂; b = n × r is minus the angular momentum direction.
        assert!(s.velocity_m_s.dot(&s.transversal_eq) > 0.0);
        let h = s.position_m.cross(&s.velocity_m_s).normalize();
        assert!((b.row(2).transpose() + h).norm() < 1e-14);
    }

    #[test]
    fn reproduces_the_vallado_verification_vectors() {
        let orbit = orbit_00005();
        assert_eq!(orbit.norad_id(), 5);
        for (minutes, r_km, v_km_s) in VALLADO_00005 {
            let s = orbit.state_at_minutes_since_epoch(minutes).unwrap();
            for (k, (r, v)) in r_km.iter().zip(v_km_s.iter()).enumerate() {
                // Tolerances: the 1e-6 km / 1e-9 km/s that the sgp4 crate's own test suite holds these vectors to.
                assert!((s.position_m[k] - r * 1e3).abs() < 1e-3, "t {minutes} r[{k}]");
                assert!((s.velocity_m_s[k] - v * 1e3).abs() < 1e-6, "t {minutes} v[{k}]");
            }
            let r = (r_km[0] * r_km[0] + r_km[1] * r_km[1] + r_km[2] * r_km[2]).sqrt() * 1e3;
            assert!((s.radius_m - r).abs() < 1e-3);
            assert!((s.altitude_m - (r - 6_371e3)).abs() < 1e-3);
            assert_frame(&s);
        }
    }

    #[test]
    fn epoch_and_utc_lookup() {
        let orbit = orbit_00005();
        // The epoch field 00179.78495062 read independently by the time module.
        let epoch = UtcEpoch::from_tle_epoch(0, 179.784_950_62).unwrap();
        // Tolerance: sgp4 rounds the epoch to the nanosecond.
        assert!(orbit.epoch().seconds_since(&epoch).abs() < 1e-8);
        // 360 min later by UTC date, as printed in the verification output (to the µs).
        let later: UtcEpoch = "2000-06-28T00:50:19.733568Z".parse().unwrap();
        let s = orbit.state_at(&later).unwrap();
        let (_, r_km, _) = VALLADO_00005[1];
        for (k, r) in r_km.iter().enumerate() {
            // Tolerance: the µs rounding of the date times ~7.6 km/s is < 1 cm; add f64 epoch rounding.
            assert!((s.position_m[k] - r * 1e3).abs() < 0.05, "r[{k}]");
        }
    }

    #[test]
    fn trailing_whitespace_is_ignored_and_other_planets_rejected() {
        let l1 = std::format!("{L1_00005}\r\n");
        let l2 = std::format!("{L2_00005}   ");
        assert!(TleOrbit::from_lines(l1.as_bytes(), l2.as_bytes()).is_ok());
        assert_eq!(
            TleOrbit::from_lines_for_planet(L1_00005.as_bytes(), L2_00005.as_bytes(), Planet::Mars).unwrap_err(),
            OrbitError::TleRequiresEarth { planet: Planet::Mars }
        );
    }

    #[test]
    fn parse_errors_keep_kind_line_and_columns() {
        let parse_bytes = |l1: &[u8], l2: &[u8]| TleOrbit::from_lines(l1, l2).unwrap_err();
        let parse = |l1: &str, l2: &str| parse_bytes(l1.as_bytes(), l2.as_bytes());
        // Wrong checksum digit on line 1 (4753 → 4754).
        let bad = L1_00005.replace("4753", "4754");
        assert_eq!(
            parse(&bad, L2_00005),
            OrbitError::TleParse {
                kind: TleErrorKind::BadChecksum,
                line: TleLine::Line1,
                start: 68,
                end: 69
            }
        );
        // Garbled inclination on line 2, checksum made consistent.
        let garbled = with_checksum(&L2_00005.replace(" 34.2682", " 34.2x82"));
        assert_eq!(
            parse(L1_00005, &garbled),
            OrbitError::TleParse {
                kind: TleErrorKind::ExpectedFloat,
                line: TleLine::Line2,
                start: 8,
                end: 16
            }
        );
        // Truncated line.
        assert_eq!(
            parse(&L1_00005[..60], L2_00005),
            OrbitError::TleParse {
                kind: TleErrorKind::BadLength,
                line: TleLine::Line1,
                start: 0,
                end: 60
            }
        );
        // Lines swapped.
        assert!(matches!(
            parse(L2_00005, L1_00005),
            OrbitError::TleParse {
                kind: TleErrorKind::BadFirstCharacter,
                line: TleLine::Line1,
                ..
            }
        ));
        // Catalogue numbers disagree.
        let other = with_checksum(&L2_00005.replacen("00005", "00006", 1));
        assert!(matches!(
            parse(L1_00005, &other),
            OrbitError::TleParse {
                kind: TleErrorKind::NoradIdMismatch,
                line: TleLine::Both,
                ..
            }
        ));
        // Non-ASCII / empty input never panics.
        assert!(matches!(parse("", ""), OrbitError::TleParse { .. }));
        let utf8 = "é".repeat(35);
        assert!(matches!(
            parse_bytes(&utf8.as_bytes()[..69], L2_00005.as_bytes()),
            OrbitError::TleParse { .. }
        ));
        let mut binary = [0xffu8; 69];
        binary[0] = b'1';
        assert!(matches!(
            parse_bytes(&binary, L2_00005.as_bytes()),
            OrbitError::TleParse { .. }
        ));
    }

    #[test]
    fn propagation_failures_are_typed() {
        // Vallado verification set, 33333 (e = 0.995): "propagation should fail 25 minutes after epoch" with
        // "negative semi-latus rectum" (sgp4 crate's test data), while 20 min still propagates.
        let decayed = TleOrbit::from_lines(
            b"1 33333U 05037B   05333.02012661  .25992681  00000-0  24476-3 0  1532",
            b"2 33333  96.4736 157.9986 9950000 244.0492 110.6523  4.00004038 10700",
        )
        .unwrap();
        assert!(decayed.state_at_minutes_since_epoch(20.0).is_ok());
        assert_eq!(
            decayed.state_at_minutes_since_epoch(25.0).unwrap_err(),
            OrbitError::TlePropagation {
                error: TlePropagationError::NegativeSemiLatusRectum,
                minutes_since_epoch: 25.0
            }
        );
        // Vallado verification set, 33334: fails at epoch ("diverging perturbed eccentricity").
        let diverging = TleOrbit::from_lines(
            b"1 33334U 78066F   06174.85818871  .00000620  00000-0  10000-3 0  6806",
            b"2 33334  68.4714 236.1303 5602877 123.7484 302.5767  0.00001000 67521",
        )
        .unwrap();
        assert!(matches!(
            diverging.state_at_minutes_since_epoch(0.0).unwrap_err(),
            OrbitError::TlePropagation {
                error: TlePropagationError::OutOfRangePerturbedEccentricity { .. },
                ..
            }
        ));
        let orbit = orbit_00005();
        assert!(matches!(
            orbit.state_at_minutes_since_epoch(f64::NAN),
            Err(OrbitError::NonFinite {
                input: OrbitInput::MinutesSinceEpoch,
                ..
            })
        ));
        assert!(matches!(
            orbit.state_at_minutes_since_epoch(1e12),
            Err(OrbitError::TleTooFarFromEpoch { .. })
        ));
    }

    #[test]
    fn decades_past_epoch_is_a_typed_error_or_a_sane_state() {
        // ISS element set from the sgp4 crate's documentation (epoch 2020-07-12). Decades out, SGP4's drag model
        // is meaningless; what matters is that every answer is a typed error or a finite state above the surface.
        let iss = TleOrbit::from_lines(
            b"1 25544U 98067A   20194.88612269 -.00002218  00000-0 -31515-4 0  9992",
            b"2 25544  51.6461 221.2784 0001413  89.1723 280.4612 15.49507896236008",
        )
        .unwrap();
        let mut errors = 0;
        for years in [1.0, 5.0, 10.0, 20.0, 30.0, 50.0, 100.0, -30.0] {
            match iss.state_at_minutes_since_epoch(years * 365.25 * 1440.0) {
                Ok(s) => {
                    std::println!("ISS {years} y: altitude {:.0} km", s.altitude_m / 1e3);
                    assert!(s.altitude_m > 0.0 && s.radius_m.is_finite(), "{years} y");
                    assert_frame(&s);
                }
                Err(e) => {
                    std::println!("ISS {years} y: {e}");
                    errors += 1;
                    assert!(
                        matches!(
                            e,
                            OrbitError::TlePropagation { .. }
                                | OrbitError::TleInsidePlanet { .. }
                                | OrbitError::TleDegenerateState { .. }
                        ),
                        "{years} y: {e:?}"
                    );
                }
            }
        }
        std::println!("ISS TLE: {errors} of 8 far-future/past propagations failed with a typed error");
        // Vallado 28872 (perigee −51 km, "lost about 50 minutes from epoch"). SGP4 has no decay detection: at
        // 60 min its position is inside the Earth, which we reject; at 120 min it is above the surface again and
        // is returned as it stands (only positions inside the planet are rejected, not doomed orbits).
        let lost = TleOrbit::from_lines(
            b"1 28872U 05037B   05333.02012661  .25992681  00000-0  24476-3 0  1534",
            b"2 28872  96.4736 157.9986 0303955 244.0492 110.6523 16.46015938 10708",
        )
        .unwrap();
        assert!(matches!(
            lost.state_at_minutes_since_epoch(60.0),
            Err(OrbitError::TleInsidePlanet { minutes_since_epoch, .. }) if minutes_since_epoch == 60.0
        ));
        let s = lost.state_at_minutes_since_epoch(120.0).unwrap();
        assert!(s.altitude_m > 0.0);
        assert_frame(&s);
        // By UTC date too: 2199 is the last supported year.
        let far: UtcEpoch = "2199-12-31T00:00:00Z".parse().unwrap();
        // Whatever SGP4 makes of 180 years, the answer is a value (state or typed error), not a panic or a hang.
        let _ = iss.state_at(&far);
    }

    proptest! {
        #[test]
        fn frame_is_orthonormal_along_the_orbit(minutes in -3_000.0f64..3_000.0) {
            let s = orbit_00005().state_at_minutes_since_epoch(minutes).unwrap();
            assert_frame(&s);
            // 00005: perigee ≈ 7.0e3 km·(1 − 0.186) above 6371 km, so always at least ~300 km up.
            prop_assert!(s.altitude_m > 200e3);
        }
    }
}
