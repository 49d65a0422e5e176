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
        let elements = sgp4::Elements::from_tle(trim_end(line1), trim_end(line2)).map_err(|e| parse_error(&e))?;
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
