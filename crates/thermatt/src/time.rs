//! UTC epochs without std: ISO-8601 parsing, calendar ↔ Julian date, and the TT scale.
//!
//! An epoch is stored as the UTC calendar day (as a Modified Julian Date, MJD = JD − 2400000.5) plus the seconds
//! of that day, so that differences keep full f64 precision. Supported years are [`MIN_YEAR`]..=[`MAX_YEAR`].
//!
//! ## Time scales
//!
//! * **UTC** is what the inputs are written in. A leap second `23:59:60` is accepted only on a day that ends with
//!   one (the [IERS table](https://hpiers.obspm.fr/iers/bul/bulc/Leap_Second.dat) below).
//! * **TT** (Terrestrial Time) is the uniform scale the ephemeris work needs:
//!   TT − UTC = 32.184 s + (TAI − UTC).
//!   * From 1972-01-01 TAI − UTC is the integer leap-second count of the IERS table, 10 s → 37 s (2017-01-01).
//!     **Dates after the last known leap second use 37 s**; a future leap second would make TT late by 1 s each.
//!   * Before 1972 UTC was kept close to UT (within 0.1 s from 1961, by "rubber seconds" and steps), so TT − UTC is
//!     taken as ΔT = TT − UT from the Espenak & Meeus (2006) polynomials
//!     (NASA "Polynomial expressions for Delta T", <https://eclipse.gsfc.nasa.gov/SEhelp/deltatpoly2004.html>),
//!     segments 1900–1920, 1920–1941, 1941–1961 and 1961–1986. Their fit error is a fraction of a second; at the
//!     1972 join they give 42.25 s against the table's 42.184 s (a 0.07 s step).
//!
//! ## Julian dates of leap-second days
//!
//! [`UtcEpoch::julian_date_utc`] follows the SOFA convention: on a day that ends with a leap second the day
//! fraction is seconds / 86401, so that the quasi-JD(UTC) stays monotonic and every epoch has one value.
//! Differences in physical (SI) seconds must go through TT: [`UtcEpoch::seconds_since`].

use core::fmt;
use core::str::FromStr;

/// The earliest supported calendar year.
pub const MIN_YEAR: i32 = 1900;
/// The latest supported calendar year.
pub const MAX_YEAR: i32 = 2199;

/// TT − TAI (s), exact by definition.
pub const TT_MINUS_TAI_S: f64 = 32.184;

/// Seconds per (non-leap-second) day.
const DAY_S: f64 = 86_400.0;
/// MJD of 2000-01-01 (00:00); J2000.0 is MJD 51544.5 TT.
const MJD_2000_JAN_1: i32 = 51_544;
/// JD − MJD.
const MJD_ZERO_JD: f64 = 2_400_000.5;

/// TAI − UTC (s) from the first day of the given month, IERS Bulletin C (Leap_Second.dat, through Bulletin C 70).
/// The first row is the start of integer-second UTC, not a leap second.
const LEAP_SECONDS: [(i32, u8, u8); 28] = [
    (1972, 1, 10),
    (1972, 7, 11),
    (1973, 1, 12),
    (1974, 1, 13),
    (1975, 1, 14),
    (1976, 1, 15),
    (1977, 1, 16),
    (1978, 1, 17),
    (1979, 1, 18),
    (1980, 1, 19),
    (1981, 7, 20),
    (1982, 7, 21),
    (1983, 7, 22),
    (1985, 7, 23),
    (1988, 1, 24),
    (1990, 1, 25),
    (1991, 1, 26),
    (1992, 7, 27),
    (1993, 7, 28),
    (1994, 7, 29),
    (1996, 1, 30),
    (1997, 7, 31),
    (1999, 1, 32),
    (2006, 1, 33),
    (2009, 1, 34),
    (2012, 7, 35),
    (2015, 7, 36),
    (2017, 1, 37),
];

/// A calendar field, named in [`TimeError`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimeField {
    /// The calendar year.
    Year,
    /// The month, 1–12.
    Month,
    /// The day of the month.
    Day,
    /// The hour, 0–23.
    Hour,
    /// The minute, 0–59.
    Minute,
    /// The second, [0, 60), or [60, 61) in a leap second.
    Second,
    /// The hours of a `±HH:MM` UTC offset.
    OffsetHour,
    /// The minutes of a `±HH:MM` UTC offset.
    OffsetMinute,
    /// The fractional day of the year of a TLE epoch, [1, days in year + 1).
    DayOfYear,
    /// A Julian date.
    JulianDate,
}

impl TimeField {
    fn name(self) -> &'static str {
        match self {
            TimeField::Year => "year",
            TimeField::Month => "month",
            TimeField::Day => "day",
            TimeField::Hour => "hour",
            TimeField::Minute => "minute",
            TimeField::Second => "second",
            TimeField::OffsetHour => "UTC offset hour",
            TimeField::OffsetMinute => "UTC offset minute",
            TimeField::DayOfYear => "day of year",
            TimeField::JulianDate => "Julian date",
        }
    }
}

/// Errors of the time module.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeError {
    /// The text is not of the form `YYYY-MM-DDTHH:MM:SS[.f…](Z|±HH:MM)`.
    Syntax {
        /// Byte index of the first unexpected character (the text length if it ended early).
        index: usize,
        /// What was expected there.
        expected: &'static str,
    },
    /// A field is outside its range (`min ≤ value ≤ max`; seconds and day of year are half-open at `max`).
    FieldOutOfRange {
        /// The field.
        field: TimeField,
        /// The value as given.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value (exclusive for seconds and the fractional day of year).
        max: f64,
    },
    /// A field is NaN or infinite.
    NonFinite {
        /// The field.
        field: TimeField,
        /// The value as given.
        value: f64,
    },
    /// Second 60 on a UTC day that does not end with a leap second.
    NotALeapSecond {
        /// UTC year.
        year: i32,
        /// UTC month.
        month: u8,
        /// UTC day.
        day: u8,
    },
}

impl fmt::Display for TimeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            TimeError::Syntax { index, expected } => {
                write!(f, "malformed UTC time at byte {index}: expected {expected}")
            }
            TimeError::FieldOutOfRange { field, value, min, max } => {
                write!(f, "{} {value} is out of range [{min}, {max}]", field.name())
            }
            TimeError::NonFinite { field, value } => write!(f, "{} is not finite ({value})", field.name()),
            TimeError::NotALeapSecond { year, month, day } => write!(
                f,
                "second 60 on {year:04}-{month:02}-{day:02}, which does not end with a leap second"
            ),
        }
    }
}

/// A broken-down UTC calendar time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalendarTime {
    /// Year (Gregorian, proleptic before 1582 — not reachable in the supported range).
    pub year: i32,
    /// Month, 1–12.
    pub month: u8,
    /// Day of the month, 1–31.
    pub day: u8,
    /// Hour, 0–23.
    pub hour: u8,
    /// Minute, 0–59.
    pub minute: u8,
    /// Second, [0, 60), or [60, 61) inside a leap second.
    pub second: f64,
}

/// A UTC epoch. Construct it with [`UtcEpoch::from_calendar`], [`UtcEpoch::parse_iso8601`] (or `str::parse`),
/// [`UtcEpoch::from_tle_epoch`] or [`UtcEpoch::from_julian_date_utc`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UtcEpoch {
    /// UTC calendar day as a Modified Julian Date.
    mjd: i32,
    /// Seconds since 00:00 UTC of that day, [0, 86400), or up to 86401 on a leap-second day.
    seconds_of_day: f64,
}

/// Days from 1970-01-01 to the Gregorian date (y, m, d); valid for any year (era arithmetic).
fn days_from_civil(year: i32, month: u8, day: u8) -> i32 {
    let m = i32::from(month);
    let y = if m <= 2 { year - 1 } else { year };
    let era = y.div_euclid(400);
    let yoe = y - era * 400; // [0, 399]
    let mp = (m + 9) % 12; // March = 0
    let doy = (153 * mp + 2) / 5 + i32::from(day) - 1; // [0, 365]
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy; // [0, 146096]
    era * 146_097 + doe - 719_468
}

/// The Gregorian date (y, m, d) of a day count from 1970-01-01; inverse of [`days_from_civil`].
fn civil_from_days(days: i32) -> (i32, u8, u8) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097; // [0, 146096]
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365; // [0, 399]
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100); // [0, 365]
    let mp = (5 * doy + 2) / 153; // [0, 11]
    let day = doy - (153 * mp + 2) / 5 + 1; // [1, 31]
    let month = if mp < 10 { mp + 3 } else { mp - 9 }; // [1, 12]
    let year = yoe + era * 400 + i32::from(month <= 2);
    // Both fit in u8 by the ranges noted above.
    (year, month as u8, day as u8)
}

/// MJD of 1970-01-01.
const MJD_UNIX_EPOCH: i32 = 40_587;

fn mjd_from_calendar(year: i32, month: u8, day: u8) -> i32 {
    days_from_civil(year, month, day) + MJD_UNIX_EPOCH
}

fn is_leap_year(year: i32) -> bool {
    (year % 4 == 0 && year % 100 != 0) || year % 400 == 0
}

fn days_in_month(year: i32, month: u8) -> u8 {
    match month {
        2 if is_leap_year(year) => 29,
        2 => 28,
        4 | 6 | 9 | 11 => 30,
        _ => 31,
    }
}

/// `true` if the UTC day `mjd` ends with an inserted leap second (23:59:60).
fn ends_with_leap_second(mjd: i32) -> bool {
    // Skip the first row: 1972-01-01 started integer-second UTC, it was not preceded by a 23:59:60.
    LEAP_SECONDS
        .iter()
        .skip(1)
        .any(|&(y, m, _)| mjd_from_calendar(y, m, 1) == mjd + 1)
}

/// TAI − UTC (s) on UTC day `mjd`, or `None` before 1972.
fn tai_minus_utc_s(mjd: i32) -> Option<f64> {
    LEAP_SECONDS
        .iter()
        .rev()
        .find(|&&(y, m, _)| mjd_from_calendar(y, m, 1) <= mjd)
        .map(|&(_, _, s)| f64::from(s))
}

/// ΔT = TT − UT (s) at decimal year `y` (1900 ≤ y < 1986), Espenak & Meeus (2006) polynomials.
fn delta_t_espenak_meeus_s(y: f64) -> f64 {
    if y < 1920.0 {
        let t = y - 1900.0;
        // ΔT = −2.79 + 1.494119 t − 0.0598939 t² + 0.0061966 t³ − 0.000197 t⁴
        -2.79 + t * (1.494_119 + t * (-0.059_893_9 + t * (0.006_196_6 - 0.000_197 * t)))
    } else if y < 1941.0 {
        let t = y - 1920.0;
        // ΔT = 21.20 + 0.84493 t − 0.076100 t² + 0.0020936 t³
        21.20 + t * (0.844_93 + t * (-0.076_100 + 0.002_093_6 * t))
    } else if y < 1961.0 {
        let t = y - 1950.0;
        // ΔT = 29.07 + 0.407 t − t²/233 + t³/2547
        29.07 + 0.407 * t - t * t / 233.0 + t * t * t / 2547.0
    } else {
        let t = y - 1975.0;
        // ΔT = 45.45 + 1.067 t − t²/260 − t³/718
        45.45 + 1.067 * t - t * t / 260.0 - t * t * t / 718.0
    }
}

fn check_finite(field: TimeField, value: f64) -> Result<(), TimeError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(TimeError::NonFinite { field, value })
    }
}

fn check_range(field: TimeField, value: i64, min: i64, max: i64) -> Result<(), TimeError> {
    if (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(TimeError::FieldOutOfRange {
            field,
            value: value as f64,
            min: min as f64,
            max: max as f64,
        })
    }
}

impl UtcEpoch {
    /// Builds an epoch from a UTC calendar date and time of day.
    ///
    /// `second` may be fractional; it must lie in [0, 60), or in [60, 61) on a day that ends with a leap second
    /// and only at 23:59.
    pub fn from_calendar(year: i32, month: u8, day: u8, hour: u8, minute: u8, second: f64) -> Result<Self, TimeError> {
        check_range(
            TimeField::Year,
            i64::from(year),
            i64::from(MIN_YEAR),
            i64::from(MAX_YEAR),
        )?;
        check_range(TimeField::Month, i64::from(month), 1, 12)?;
        check_range(TimeField::Day, i64::from(day), 1, i64::from(days_in_month(year, month)))?;
        check_range(TimeField::Hour, i64::from(hour), 0, 23)?;
        check_range(TimeField::Minute, i64::from(minute), 0, 59)?;
        check_finite(TimeField::Second, second)?;
        if !(0.0..61.0).contains(&second) {
            return Err(TimeError::FieldOutOfRange {
                field: TimeField::Second,
                value: second,
                min: 0.0,
                max: 60.0,
            });
        }
        let mjd = mjd_from_calendar(year, month, day);
        if second >= 60.0 && !(hour == 23 && minute == 59 && ends_with_leap_second(mjd)) {
            return Err(TimeError::NotALeapSecond { year, month, day });
        }
        Ok(UtcEpoch {
            mjd,
            seconds_of_day: f64::from(hour) * 3600.0 + f64::from(minute) * 60.0 + second,
        })
    }

    /// Parses an ISO-8601 / RFC 3339 UTC time: `YYYY-MM-DDTHH:MM:SS[.fraction]` followed by `Z` or a `±HH:MM`
    /// offset (e.g. `2026-06-21T12:00:00Z`, `2026-06-21T12:00:00.25+00:00`). `t`, `z` and a space in place of `T`
    /// are accepted too. A non-zero offset is converted to UTC.
    pub fn parse_iso8601(text: &str) -> Result<Self, TimeError> {
        let mut p = Cursor {
            bytes: text.as_bytes(),
            index: 0,
        };
        let year = p.digits(4)?;
        p.expect(b"-", "'-'")?;
        let month = p.digits(2)?;
        p.expect(b"-", "'-'")?;
        let day = p.digits(2)?;
        p.expect(b"Tt ", "'T'")?;
        let hour = p.digits(2)?;
        p.expect(b":", "':'")?;
        let minute = p.digits(2)?;
        p.expect(b":", "':'")?;
        let seconds_start = p.index;
        p.digits(2)?;
        if p.peek() == Some(b'.') {
            p.index += 1;
            let first = p.index;
            while p.peek().is_some_and(|c| c.is_ascii_digit()) {
                p.index += 1;
            }
            if p.index == first {
                return Err(p.error("a digit after '.'"));
            }
        }
        let second = text
            .get(seconds_start..p.index)
            .and_then(|s| s.parse::<f64>().ok())
            .ok_or(TimeError::Syntax {
                index: seconds_start,
                expected: "seconds",
            })?;
        let offset_minutes: i32 = match p.peek() {
            Some(b'Z' | b'z') => {
                p.index += 1;
                0
            }
            Some(sign @ (b'+' | b'-')) => {
                p.index += 1;
                let oh = p.digits(2)?;
                p.expect(b":", "':'")?;
                let om = p.digits(2)?;
                check_range(TimeField::OffsetHour, i64::from(oh), 0, 23)?;
                check_range(TimeField::OffsetMinute, i64::from(om), 0, 59)?;
                let m = oh * 60 + om;
                if sign == b'-' {
                    -m
                } else {
                    m
                }
            }
            _ => return Err(p.error("'Z' or a ±HH:MM offset")),
        };
        if p.index != p.bytes.len() {
            return Err(p.error("end of text"));
        }
        // Every field has at most 4 digits, so these narrowings cannot truncate.
        let (month, day, hour, minute) = (month as u8, day as u8, hour as u8, minute as u8);
        if offset_minutes == 0 {
            return Self::from_calendar(year, month, day, hour, minute, second);
        }
        // Local time = UTC + offset. Validate the local fields, then shift; a leap second is checked on the UTC side
        // by shifting 59.x and adding the 60th second back.
        let leap = second >= 60.0;
        let local = Self::from_calendar_unchecked_leap(year, month, day, hour, minute, second, leap)?;
        let shifted = local.shift_within_utc_days(-f64::from(offset_minutes) * 60.0);
        if leap {
            let c = shifted.calendar();
            if !(c.hour == 23 && c.minute == 59 && ends_with_leap_second(shifted.mjd)) {
                return Err(TimeError::NotALeapSecond {
                    year: c.year,
                    month: c.month,
                    day: c.day,
                });
            }
            return Ok(UtcEpoch {
                mjd: shifted.mjd,
                seconds_of_day: shifted.seconds_of_day + 1.0,
            });
        }
        // The shift may cross the supported range.
        check_range(
            TimeField::Year,
            i64::from(shifted.calendar().year),
            i64::from(MIN_YEAR),
            i64::from(MAX_YEAR),
        )?;
        Ok(shifted)
    }

    /// Validates the local fields of an offset time; with `leap` the second is taken as `second − 1`.
    fn from_calendar_unchecked_leap(
        year: i32,
        month: u8,
        day: u8,
        hour: u8,
        minute: u8,
        second: f64,
        leap: bool,
    ) -> Result<Self, TimeError> {
        if leap {
            if !(second < 61.0) {
                return Err(TimeError::FieldOutOfRange {
                    field: TimeField::Second,
                    value: second,
                    min: 0.0,
                    max: 60.0,
                });
            }
            Self::from_calendar(year, month, day, hour, minute, second - 1.0)
        } else {
            Self::from_calendar(year, month, day, hour, minute, second)
        }
    }

    /// Adds `dt_s` to the seconds of day and renormalises over plain 86 400 s days (no leap second counted).
    /// Only used for |dt| < 1 day on an epoch that is not inside a leap second.
    fn shift_within_utc_days(self, dt_s: f64) -> Self {
        let mut mjd = self.mjd;
        let mut s = self.seconds_of_day + dt_s;
        if s < 0.0 {
            s += DAY_S;
            mjd -= 1;
        } else if s >= DAY_S {
            s -= DAY_S;
            mjd += 1;
        }
        UtcEpoch { mjd, seconds_of_day: s }
    }

    /// Builds the epoch of a TLE: two-digit year (57–99 → 19yy, 00–56 → 20yy, the NORAD convention) and
    /// fractional day of the year, where 1.0 is January 1, 00:00 UTC.
    pub fn from_tle_epoch(two_digit_year: u8, day_of_year: f64) -> Result<Self, TimeError> {
        check_range(TimeField::Year, i64::from(two_digit_year), 0, 99)?;
        let year = if two_digit_year < 57 {
            2000 + i32::from(two_digit_year)
        } else {
            1900 + i32::from(two_digit_year)
        };
        check_finite(TimeField::DayOfYear, day_of_year)?;
        let days_in_year = if is_leap_year(year) { 366.0 } else { 365.0 };
        if !(1.0..days_in_year + 1.0).contains(&day_of_year) {
            return Err(TimeError::FieldOutOfRange {
                field: TimeField::DayOfYear,
                value: day_of_year,
                min: 1.0,
                max: days_in_year + 1.0,
            });
        }
        let whole = libm::floor(day_of_year);
        // whole ∈ [1, 366] by the check above.
        let mjd = mjd_from_calendar(year, 1, 1) + (whole as i32) - 1;
        Ok(UtcEpoch {
            mjd,
            seconds_of_day: (day_of_year - whole) * DAY_S,
        })
    }

    /// Builds an epoch from a quasi-Julian date in UTC (the inverse of [`UtcEpoch::julian_date_utc`], including its
    /// 86 401 s day fraction on leap-second days).
    ///
    /// The f64 resolution of a JD near 2.45e6 is about 40 µs.
    pub fn from_julian_date_utc(jd_utc: f64) -> Result<Self, TimeError> {
        check_finite(TimeField::JulianDate, jd_utc)?;
        let min = f64::from(mjd_from_calendar(MIN_YEAR, 1, 1)) + MJD_ZERO_JD;
        let max = f64::from(mjd_from_calendar(MAX_YEAR + 1, 1, 1)) + MJD_ZERO_JD;
        if !(min..max).contains(&jd_utc) {
            return Err(TimeError::FieldOutOfRange {
                field: TimeField::JulianDate,
                value: jd_utc,
                min,
                max,
            });
        }
        // Split before subtracting, to keep the fraction exact: JD = (jd_int + 0.5) + f.
        let shifted = jd_utc - MJD_ZERO_JD;
        let whole = libm::floor(shifted);
        let frac = shifted - whole;
        // whole lies in the MJD range checked above, well inside i32.
        let mjd = whole as i32;
        let mut s = frac * Self::day_length_s(mjd);
        // Rounding can give exactly a full day.
        if s >= Self::day_length_s(mjd) {
            s = 0.0;
            return Ok(UtcEpoch {
                mjd: mjd + 1,
                seconds_of_day: s,
            });
        }
        Ok(UtcEpoch { mjd, seconds_of_day: s })
    }

    /// Length of UTC day `mjd` in SI seconds: 86 401 if it ends with a leap second, else 86 400.
    fn day_length_s(mjd: i32) -> f64 {
        if ends_with_leap_second(mjd) {
            DAY_S + 1.0
        } else {
            DAY_S
        }
    }

    /// The broken-down UTC calendar time.
    pub fn calendar(&self) -> CalendarTime {
        let (year, month, day) = civil_from_days(self.mjd - MJD_UNIX_EPOCH);
        let s = self.seconds_of_day;
        // Inside a leap second the time of day is 23:59:60.x.
        let (hour, minute, second) = if s >= DAY_S {
            (23, 59, s - 86_340.0)
        } else {
            let h = libm::floor(s / 3600.0);
            let rem = s - h * 3600.0;
            let m = libm::floor(rem / 60.0);
            // h ∈ [0, 23], m ∈ [0, 59] because s ∈ [0, 86400).
            (h as u8, m as u8, rem - m * 60.0)
        };
        CalendarTime {
            year,
            month,
            day,
            hour,
            minute,
            second,
        }
    }

    /// The UTC calendar day as a Modified Julian Date (integer).
    pub fn mjd_day_utc(&self) -> i32 {
        self.mjd
    }

    /// Seconds since 00:00 UTC of the calendar day, [0, 86400) (up to 86401 inside a leap second).
    pub fn seconds_of_day_utc(&self) -> f64 {
        self.seconds_of_day
    }

    /// The quasi-Julian date in UTC: JD = 2400000.5 + MJD + seconds / (length of the day in seconds).
    pub fn julian_date_utc(&self) -> f64 {
        MJD_ZERO_JD + f64::from(self.mjd) + self.seconds_of_day / Self::day_length_s(self.mjd)
    }

    /// TT − UTC (s) at this epoch: 32.184 s + leap seconds from 1972 (37 s after 2017-01-01); ΔT before 1972.
    pub fn tt_minus_utc_s(&self) -> f64 {
        match tai_minus_utc_s(self.mjd) {
            Some(tai_utc) => TT_MINUS_TAI_S + tai_utc,
            None => {
                // Decimal year from the MJD (365.25-day years from 2000.0 are plenty for a ΔT fit).
                let days = f64::from(self.mjd - MJD_2000_JAN_1) + self.seconds_of_day / DAY_S;
                delta_t_espenak_meeus_s(2000.0 + days / 365.25)
            }
        }
    }

    /// Days since J2000.0 (2000-01-01T12:00:00 TT = JD 2451545.0 TT), in TT.
    pub fn days_since_j2000_tt(&self) -> f64 {
        // d = (MJD − 51544) + (s + (TT − UTC) − 43200)/86400, grouped so that both parts stay small.
        f64::from(self.mjd - MJD_2000_JAN_1) + (self.seconds_of_day + self.tt_minus_utc_s() - 43_200.0) / DAY_S
    }

    /// The Julian date in TT.
    pub fn julian_date_tt(&self) -> f64 {
        2_451_545.0 + self.days_since_j2000_tt()
    }

    /// Elapsed SI seconds from `earlier` to `self` (negative if `self` is earlier), computed on the TT scale, so
    /// leap seconds in between are counted.
    pub fn seconds_since(&self, earlier: &UtcEpoch) -> f64 {
        let days = f64::from(self.mjd - earlier.mjd) * DAY_S;
        days + (self.seconds_of_day + self.tt_minus_utc_s()) - (earlier.seconds_of_day + earlier.tt_minus_utc_s())
    }
}

impl FromStr for UtcEpoch {
    type Err = TimeError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        UtcEpoch::parse_iso8601(s)
    }
}

/// Formats as `YYYY-MM-DDTHH:MM:SS.ffffffZ` (microseconds, truncated).
impl fmt::Display for UtcEpoch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = self.calendar();
        // second ∈ [0, 61), so the microsecond count fits easily in u64; truncation keeps it below 61e6.
        let micro = libm::floor(c.second * 1e6) as u64;
        write!(
            f,
            "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.{:06}Z",
            c.year,
            c.month,
            c.day,
            c.hour,
            c.minute,
            micro / 1_000_000,
            micro % 1_000_000
        )
    }
}

/// A byte cursor for the ISO-8601 parser.
struct Cursor<'a> {
    bytes: &'a [u8],
    index: usize,
}

impl Cursor<'_> {
    fn peek(&self) -> Option<u8> {
        self.bytes.get(self.index).copied()
    }

    fn error(&self, expected: &'static str) -> TimeError {
        TimeError::Syntax {
            index: self.index,
            expected,
        }
    }

    fn digits(&mut self, count: usize) -> Result<i32, TimeError> {
        let mut v = 0i32;
        for _ in 0..count {
            match self.peek() {
                Some(c) if c.is_ascii_digit() => {
                    v = v * 10 + i32::from(c - b'0');
                    self.index += 1;
                }
                _ => return Err(self.error("a digit")),
            }
        }
        Ok(v)
    }

    fn expect(&mut self, any_of: &[u8], expected: &'static str) -> Result<(), TimeError> {
        match self.peek() {
            Some(c) if any_of.contains(&c) => {
                self.index += 1;
                Ok(())
            }
            _ => Err(self.error(expected)),
        }
    }
}

impl crate::integrity::Visit for UtcEpoch {
    fn visit<V: crate::integrity::Visitor>(&mut self, v: &mut V) {
        let UtcEpoch { mjd, seconds_of_day } = self;
        // The day number is never flipped (an i32 out of the calendar's range is caught by the CRC).
        v.tag(u64::from(mjd.unsigned_abs()) | (u64::from(*mjd < 0) << 32));
        v.f64(seconds_of_day);
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use proptest::prelude::*;
    use std::string::ToString;

    fn utc(s: &str) -> UtcEpoch {
        s.parse().unwrap()
    }

    #[test]
    fn known_julian_dates() {
        // Meeus, Astronomical Algorithms (2nd ed.), ch. 7: J2000 noon, 1999 Jan 1.0, 1957 Oct 4.81 (Sputnik).
        // JD values with a finite decimal expansion are exact in f64 here; the tolerance is the ~1e-9 d f64
        // resolution of a JD near 2.4e6 (ulp 4.7e-10 d).
        assert_eq!(utc("2000-01-01T12:00:00Z").julian_date_utc(), 2_451_545.0);
        assert_eq!(utc("1999-01-01T00:00:00Z").julian_date_utc(), 2_451_179.5);
        assert_eq!(utc("1970-01-01T00:00:00Z").julian_date_utc(), 2_440_587.5);
        // 19:28:34 = 70114 s = 0.811 504 630 d of 1957-10-04 (JD 2436115.5 at 0h).
        let sputnik = utc("1957-10-04T19:28:34Z").julian_date_utc();
        assert!(
            (sputnik - (2_436_115.5 + 70_114.0 / 86_400.0)).abs() < 1e-9,
            "{sputnik}"
        );
        // IERS: 2017-01-01 is MJD 57754.
        assert_eq!(utc("2017-01-01T00:00:00Z").mjd_day_utc(), 57_754);
    }

    #[test]
    fn j2000_is_day_zero_in_tt() {
        // J2000.0 = 2000-01-01T12:00:00 TT = 11:58:55.816 UTC (TT − UTC = 32.184 + 32 = 64.184 s).
        let e = utc("2000-01-01T11:58:55.816Z");
        assert_eq!(e.tt_minus_utc_s(), 64.184);
        // Tolerance: 0.816 has no exact binary form; the error is a few ulp of 43 135.816 s ≈ 1e-11 s ≈ 1e-16 d.
        assert!(e.days_since_j2000_tt().abs() < 1e-15, "{}", e.days_since_j2000_tt());
        assert!((e.julian_date_tt() - 2_451_545.0).abs() < 1e-9);
        // Noon UTC is 64.184 s past J2000.0 in TT.
        let noon = utc("2000-01-01T12:00:00Z");
        assert!((noon.days_since_j2000_tt() * 86_400.0 - 64.184).abs() < 1e-9);
    }

    #[test]
    fn leap_seconds() {
        // IERS Bulletin C 52: TAI − UTC = 37 s from 2017-01-01; 36 s before.
        assert_eq!(utc("2016-12-31T23:59:59Z").tt_minus_utc_s(), 32.184 + 36.0);
        assert_eq!(utc("2017-01-01T00:00:00Z").tt_minus_utc_s(), 32.184 + 37.0);
        assert_eq!(utc("2026-06-21T12:00:00Z").tt_minus_utc_s(), 32.184 + 37.0);
        assert_eq!(utc("1972-01-01T00:00:00Z").tt_minus_utc_s(), 32.184 + 10.0);
        // The leap second itself is accepted and counted: 23:59:59 → 00:00:00 spans 2 SI seconds.
        let leap = utc("2016-12-31T23:59:60.5Z");
        assert_eq!(leap.calendar().second, 60.5);
        let d = utc("2017-01-01T00:00:00Z").seconds_since(&utc("2016-12-31T23:59:59Z"));
        assert_eq!(d, 2.0);
        assert_eq!(leap.seconds_since(&utc("2016-12-31T23:59:59Z")), 1.5);
        // ... but not on an ordinary day or at another minute.
        assert_eq!(
            "2016-12-30T23:59:60Z".parse::<UtcEpoch>(),
            Err(TimeError::NotALeapSecond {
                year: 2016,
                month: 12,
                day: 30
            })
        );
        assert!(matches!(
            "2016-12-31T23:58:60Z".parse::<UtcEpoch>(),
            Err(TimeError::NotALeapSecond { .. })
        ));
        // JD(UTC) stays monotonic across it (86 401 s day).
        let a = utc("2016-12-31T23:59:59.9Z").julian_date_utc();
        let b = leap.julian_date_utc();
        let c = utc("2017-01-01T00:00:00Z").julian_date_utc();
        assert!(a < b && b < c);
        let back = UtcEpoch::from_julian_date_utc(b).unwrap().calendar();
        // Tolerance: JD resolution ≈ 40 µs at 2.46e6 days.
        assert!((back.second - 60.5).abs() < 1e-4 && back.hour == 23 && back.minute == 59);
    }

    #[test]
    fn delta_t_before_1972() {
        // ΔT (TT − UT) from the NASA/Espenak table of observed values: 1930 24.02 s, 1950 29.15 s,
        // 1960 33.15 s, 1970 40.18 s. Tolerance 0.6 s: the polynomial fit error quoted by Espenak & Meeus.
        for (date, table) in [
            ("1930-01-01T00:00:00Z", 24.02),
            ("1950-01-01T00:00:00Z", 29.15),
            ("1960-01-01T00:00:00Z", 33.15),
            ("1970-01-01T00:00:00Z", 40.18),
        ] {
            let dt = utc(date).tt_minus_utc_s();
            assert!((dt - table).abs() < 0.6, "{date}: {dt} vs {table}");
        }
        // Continuity at the 1972 join: the polynomial is within 0.1 s of the table's 42.184 s.
        let before = utc("1971-12-31T23:59:59Z").tt_minus_utc_s();
        assert!((before - 42.184).abs() < 0.1, "{before}");
    }

    #[test]
    fn parse_forms_and_offsets() {
        let z = utc("2026-06-21T12:00:00Z");
        assert_eq!(utc("2026-06-21T12:00:00+00:00"), z);
        assert_eq!(utc("2026-06-21t12:00:00z"), z);
        assert_eq!(utc("2026-06-21 12:00:00Z"), z);
        assert_eq!(utc("2026-06-21T15:30:00+03:30"), z);
        assert_eq!(utc("2026-06-21T07:00:00-05:00"), z);
        // The offset can move the date.
        assert_eq!(utc("2026-06-22T01:00:00+13:00"), z);
        let f = utc("2026-06-21T12:00:00.125Z");
        assert_eq!(f.seconds_since(&z), 0.125);
        // A leap second written in local time.
        let leap = utc("2017-01-01T02:59:60.25+03:00");
        assert_eq!(leap, utc("2016-12-31T23:59:60.25Z"));
        assert_eq!(
            UtcEpoch::from_calendar(2026, 6, 21, 12, 0, 0.0).unwrap().to_string(),
            "2026-06-21T12:00:00.000000Z"
        );
    }

    #[test]
    fn parse_errors_name_the_field() {
        use TimeError::*;
        let e = |s: &str| s.parse::<UtcEpoch>().unwrap_err();
        assert_eq!(
            e("2026-13-01T00:00:00Z"),
            FieldOutOfRange {
                field: TimeField::Month,
                value: 13.0,
                min: 1.0,
                max: 12.0
            }
        );
        assert_eq!(
            e("2025-02-29T00:00:00Z"),
            FieldOutOfRange {
                field: TimeField::Day,
                value: 29.0,
                min: 1.0,
                max: 28.0
            }
        );
        assert!(utc("2024-02-29T00:00:00Z").mjd_day_utc() > 0);
        assert!(matches!(
            e("2026-06-21T24:00:00Z"),
            FieldOutOfRange {
                field: TimeField::Hour,
                ..
            }
        ));
        assert!(matches!(
            e("2026-06-21T12:60:00Z"),
            FieldOutOfRange {
                field: TimeField::Minute,
                ..
            }
        ));
        assert!(matches!(
            e("2026-06-21T12:00:61Z"),
            FieldOutOfRange {
                field: TimeField::Second,
                ..
            }
        ));
        assert!(matches!(
            e("1899-12-31T12:00:00Z"),
            FieldOutOfRange {
                field: TimeField::Year,
                ..
            }
        ));
        assert_eq!(
            e("2026-06-21T12:00:00"),
            Syntax {
                index: 19,
                expected: "'Z' or a ±HH:MM offset"
            }
        );
        assert_eq!(
            e("2026-06-21X12:00:00Z"),
            Syntax {
                index: 10,
                expected: "'T'"
            }
        );
        assert!(matches!(e("2026-06-21T12:00:00.Z"), Syntax { index: 20, .. }));
        assert!(matches!(e("2026-06-21T12:00:00Zjunk"), Syntax { index: 20, .. }));
        assert!(matches!(e("2026-6-21T12:00:00Z"), Syntax { index: 6, .. }));
        assert!(matches!(e(""), Syntax { index: 0, .. }));
        assert!(matches!(
            e("2026-06-21T12:00:00+24:00"),
            FieldOutOfRange {
                field: TimeField::OffsetHour,
                ..
            }
        ));
        assert!(matches!(
            UtcEpoch::from_calendar(2026, 1, 1, 0, 0, f64::NAN),
            Err(NonFinite {
                field: TimeField::Second,
                ..
            })
        ));
        // The message carries the value.
        let msg = e("2026-13-01T00:00:00Z").to_string();
        assert!(msg.contains("month") && msg.contains("13"), "{msg}");
    }

    #[test]
    fn tle_epoch() {
        // Vallado et al. (2006) SGP4 verification TLE 00005: epoch 00179.78495062 = 2000-06-27T18:50:19.733568Z
        // (day 179 of the leap year 2000 is June 27; 0.78495062 d = 67 819.733 568 s).
        let e = UtcEpoch::from_tle_epoch(0, 179.784_950_62).unwrap();
        let c = e.calendar();
        assert_eq!((c.year, c.month, c.day, c.hour, c.minute), (2000, 6, 27, 18, 50));
        // Tolerance: f64 resolution of 179.78495062 d is ~3e-14 d ≈ 3 ns.
        assert!((c.second - 19.733_568).abs() < 1e-6, "{}", c.second);
        assert_eq!(UtcEpoch::from_tle_epoch(57, 1.0).unwrap(), utc("1957-01-01T00:00:00Z"));
        assert_eq!(UtcEpoch::from_tle_epoch(56, 1.5).unwrap(), utc("2056-01-01T12:00:00Z"));
        assert!(matches!(
            UtcEpoch::from_tle_epoch(25, 366.0),
            Err(TimeError::FieldOutOfRange {
                field: TimeField::DayOfYear,
                ..
            })
        ));
        assert!(UtcEpoch::from_tle_epoch(24, 366.5).is_ok());
        assert!(UtcEpoch::from_tle_epoch(24, 0.5).is_err());
        assert!(UtcEpoch::from_tle_epoch(100, 1.0).is_err());
        assert!(matches!(
            UtcEpoch::from_tle_epoch(24, f64::INFINITY),
            Err(TimeError::NonFinite { .. })
        ));
    }

    #[test]
    fn every_day_round_trips_through_the_calendar() {
        let first = mjd_from_calendar(MIN_YEAR, 1, 1);
        let last = mjd_from_calendar(MAX_YEAR, 12, 31);
        let mut expected = (MIN_YEAR, 1u8, 1u8);
        for mjd in first..=last {
            let (y, m, d) = civil_from_days(mjd - MJD_UNIX_EPOCH);
            assert_eq!((y, m, d), expected, "MJD {mjd}");
            assert_eq!(mjd_from_calendar(y, m, d), mjd);
            // Next calendar day, counted independently.
            expected = if d < days_in_month(y, m) {
                (y, m, d + 1)
            } else if m < 12 {
                (y, m + 1, 1)
            } else {
                (y + 1, 1, 1)
            };
        }
    }

    proptest! {
        #[test]
        fn calendar_julian_date_round_trip(
            year in MIN_YEAR..=MAX_YEAR,
            month in 1u8..=12,
            day in 1u8..=31,
            hour in 0u8..=23,
            minute in 0u8..=59,
            second in 0.0f64..60.0,
        ) {
            let day = day.min(days_in_month(year, month));
            let e = UtcEpoch::from_calendar(year, month, day, hour, minute, second).unwrap();
            let back = UtcEpoch::from_julian_date_utc(e.julian_date_utc()).unwrap();
            // Tolerance: one ulp of a JD near 2.4e6–2.6e6 is 4.7e-10 d = 40 µs; allow two.
            let err = back.seconds_since(&e).abs();
            prop_assert!(err < 1e-4, "{} → {} ({} s)", e, back, err);
            let c = e.calendar();
            prop_assert_eq!((c.year, c.month, c.day, c.hour, c.minute), (year, month, day, hour, minute));
            // Breaking seconds of day into h/m/s and back is exact to a few ulp of 86 400 s.
            prop_assert!((c.second - second).abs() < 1e-10);
        }

        #[test]
        fn iso_text_round_trips(secs in 0u64..(300 * 366 * 86_400)) {
            // Any instant 1900–2199, formatted and parsed back.
            let base = utc("1900-01-01T00:00:00Z");
            let mjd = base.mjd + (secs / 86_400) as i32;
            let e = UtcEpoch { mjd, seconds_of_day: (secs % 86_400) as f64 + 0.25 };
            prop_assume!(e.calendar().year <= MAX_YEAR);
            let text = e.to_string();
            prop_assert_eq!(utc(&text), e);
        }
    }
}
