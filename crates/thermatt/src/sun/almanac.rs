//! The dated Sun model for the Earth: Julian date (TT) → apparent Sun direction in the Earth's **mean equator
//! and mean equinox of date**, and the Sun–Earth distance.
//!
//! ## Method and sources
//!
//! * **\[M25\]** J. Meeus, "Astronomical Algorithms", 2nd ed. (Willmann-Bell, 1998), ch. 25 "Solar Coordinates",
//!   low-accuracy method, eqs. (25.1)–(25.5) and the aberration (25.10).
//! * **\[VSOP87\]** P. Bretagnon & G. Francou (1988), "Planetary theories in rectangular and spherical variables:
//!   VSOP87 solutions", A&A 202, 309; series VSOP87D (Earth, ecliptic and equinox of date), as truncated in
//!   Meeus, "Astronomical Algorithms", 2nd ed., Appendix III, and in I. Reda & A. Andreas (2004), "Solar position
//!   algorithm for solar radiation applications", Solar Energy 76, 577 (NREL/TP-560-34302), Table A4.2.
//! * **\[IERS10\]** IERS Conventions (2010), IERS TN 36, eq. (5.40): the IAU 2006 mean obliquity ε_A
//!   (Capitaine, Wallace & Chapront 2003, A&A 412, 567).
//!
//! The geometric longitude of \[M25\] (mean longitude + equation of the centre of a Keplerian orbit with secularly
//! varying elements) is referred to the mean equinox of date. On its own it is accurate to about 0.01° (it
//! omits the planetary and lunar perturbations; vs pyerfa we measured up to 34″). We add to it the largest
//! non-Keplerian periodic terms of VSOP87D's L0 series (19 terms, ≥ 2.4e-6 rad each: the Earth–Moon barycentre
//! offset and the Venus, Jupiter, Mars and Saturn perturbations) and to its radius the largest 12 of R0, and the
//! 5 terms of B0 for the Sun's latitude. Aberration is −20.4898″/R in longitude \[M25 (25.10)\]. The result is the
//! **apparent** direction (what an observer at the Earth's centre sees, i.e. what heats a plate), **without
//! nutation**: the frame is the mean equator and equinox of date.
//!
//! ```text
//! T  = (JD_TT − 2451545.0) / 36525,   τ = T/10                       [M25 25.1]
//! L₀ = 280.46646° + 36000.76983° T + 0.0003032° T²                   [M25 25.2]
//! M  = 357.52911° + 35999.05029° T − 0.0001537° T²                   [M25 25.3]
//! e  = 0.016708634 − 0.000042037 T − 0.0000001267 T²                 [M25 25.4]
//! C  = (1.914602° − 0.004817° T − 0.000014° T²) sin M
//!    + (0.019993° − 0.000101° T) sin 2M + 0.000289° sin 3M           [M25]
//! λ☉ = L₀ + C + Σ Aᵢ cos(Bᵢ + Cᵢ τ)                                  [M25] + [VSOP87 L0]
//! R  = 1.000001018 (1 − e²)/(1 + e cos(M + C)) + Σ Aᵢ cos(Bᵢ + Cᵢ τ)  [M25 25.5] + [VSOP87 R0]
//! β☉ = −Σ Aᵢ cos(Bᵢ + Cᵢ τ)                                          [VSOP87 B0]
//! λ  = λ☉ − 20.4898″ / R                                             [M25 25.10]
//! ε_A = 84381.406″ − 46.836769″ T − 0.0001831″ T² + 0.00200340″ T³
//!     − 0.000000576″ T⁴ − 0.0000000434″ T⁵                           [IERS10 5.40]
//! S  = R₁(−ε_A) (cos β cos λ, cos β sin λ, sin β)
//! ```
//!
//! The time argument is TT; TDB differs by < 2 ms, which moves the Sun by < 1e-4″.
//!
//! ## Accuracy
//!
//! Against pyerfa (`epv00` + light time + `ab` + `pmat06`, see `fixtures/sun/`), on the committed fixture: the
//! maximum angular error is **2.18″ (0.0006°) over 1950–2050 and 2.16″ over 2050–2100**, well inside the 0.01°
//! (36″) and 0.02° requirements, and the distance agrees to **5.7e-6 AU** (requirement 1e-4 AU). The
//! `sun_ephemeris` integration test asserts the requirements and a 3″ / 1.2e-5 AU regression guard.
//!
//! The series are accepted from 1800-01-01 to 2200-01-01 (TT) ([`DATE_MODEL_JD_TT_MIN`],
//! [`DATE_MODEL_JD_TT_MAX`]); only 1950–2100 is verified.

use core::f64::consts::PI;

use super::{wrap_two_pi, SunError, SunGeometry};
use nalgebra::Vector3;

/// The Julian date (TT) of the epoch J2000.0, 2000-01-01 12:00 TT.
pub const J2000_JD_TT: f64 = 2_451_545.0;
/// The earliest Julian date (TT) the almanac model accepts: 1800-01-01 00:00 TT.
pub const DATE_MODEL_JD_TT_MIN: f64 = 2_378_496.5;
/// The latest Julian date (TT) the almanac model accepts: 2200-01-01 00:00 TT.
pub const DATE_MODEL_JD_TT_MAX: f64 = 2_524_593.5;

const DEG: f64 = PI / 180.0;
const ARCSEC: f64 = PI / (180.0 * 3600.0);
/// Days per Julian century.
const JULIAN_CENTURY_DAYS: f64 = 36_525.0;

/// VSOP87D periodic terms: (A [1e-8 rad or 1e-8 AU], B [rad], C [rad per Julian millennium]), term = A cos(B + C τ).
type Term = (f64, f64, f64);

/// The non-Keplerian terms of VSOP87D L0 with A ≥ 243 (the Keplerian ones, at multiples of 6283.07585, are in
/// \[M25\]'s L₀ and C). \[VSOP87\]
#[rustfmt::skip]
const LONGITUDE_TERMS: [Term; 19] = [
    (3497.0, 2.7441, 5753.3849),
    (3418.0, 2.8289, 3.5231),
    (3136.0, 3.6277, 77713.7715), // Earth about the Earth–Moon barycentre (lunar elongation D)
    (2676.0, 4.4181, 7860.4194),
    (2343.0, 6.1352, 3930.2097),
    (1324.0, 0.7425, 11506.7698),
    (1273.0, 2.0371, 529.6910),
    (1199.0, 1.1096, 1577.3435),
    (990.0, 5.233, 5884.927),
    (902.0, 2.045, 26.298),
    (857.0, 3.508, 398.149),
    (780.0, 1.179, 5223.694),
    (753.0, 2.533, 5507.553),
    (492.0, 4.205, 775.523),
    (357.0, 2.920, 0.067),
    (317.0, 5.849, 11790.629),
    (284.0, 1.899, 796.298),
    (271.0, 0.315, 10977.079),
    (243.0, 0.345, 5486.778),
];

/// The largest non-Keplerian terms of VSOP87D R0 (A ≥ 186e-8 AU). \[VSOP87\]
#[rustfmt::skip]
const RADIUS_TERMS: [Term; 12] = [
    (3084.0, 5.1985, 77713.7715),
    (1628.0, 1.1739, 5753.3849),
    (1576.0, 2.8469, 7860.4194),
    (925.0, 5.453, 11506.770),
    (542.0, 4.564, 3930.210),
    (472.0, 3.661, 5884.927),
    (346.0, 0.964, 5507.553),
    (329.0, 5.900, 5223.694),
    (307.0, 0.299, 5573.143),
    (243.0, 4.273, 11790.629),
    (212.0, 5.847, 1577.344),
    (186.0, 5.022, 10977.079),
];

/// The terms of VSOP87D B0 as truncated in \[VSOP87\]'s Meeus/Reda–Andreas tables: the Earth's heliocentric latitude.
#[rustfmt::skip]
const LATITUDE_TERMS: [Term; 5] = [
    (280.0, 3.199, 84334.662),
    (102.0, 5.422, 5507.553),
    (80.0, 3.88, 5223.69),
    (44.0, 3.70, 2352.87),
    (32.0, 4.00, 1577.34),
];

/// Σ A cos(B + C τ) × 1e-8.
fn series(terms: &[Term], tau: f64) -> f64 {
    terms.iter().map(|&(a, b, c)| a * libm::cos(b + c * tau)).sum::<f64>() * 1e-8
}

/// The IAU 2006 mean obliquity of the ecliptic ε_A (rad) at `t` Julian centuries of TT from J2000.0.
/// \[IERS10 eq. 5.40\]
pub fn mean_obliquity_rad(t: f64) -> f64 {
    // ε_A = 84381.406″ − 46.836769″ T − 0.0001831″ T² + 0.00200340″ T³ − 0.000000576″ T⁴ − 0.0000000434″ T⁵
    let arcsec = 84_381.406
        + t * (-46.836_769 + t * (-0.000_183_1 + t * (0.002_003_40 + t * (-0.000_000_576 + t * -0.000_000_043_4))));
    arcsec * ARCSEC
}

/// The apparent Sun seen from the Earth's centre at Julian date `jd_tt` (TT), in the Earth's mean equator and
/// mean equinox of date (see the module docs for the method, sources and accuracy).
///
/// The result's `ecliptic_longitude_rad` is the apparent longitude λ of date (aberration included, nutation
/// not), `obliquity_rad` the mean obliquity ε_A, `distance_au` the geometric Sun–Earth distance R and
/// `mean_distance_au` the Earth's Table 4.2 value L = 1 AU.
///
/// # Errors
/// [`SunError::NonFinite`] for a non-finite date, [`SunError::DateOutOfRange`] outside
/// [[`DATE_MODEL_JD_TT_MIN`], [`DATE_MODEL_JD_TT_MAX`]].
pub fn sun_of_date(jd_tt: f64) -> Result<SunGeometry, SunError> {
    if !jd_tt.is_finite() {
        return Err(SunError::NonFinite {
            quantity: "jd_tt",
            value: jd_tt,
        });
    }
    if !(DATE_MODEL_JD_TT_MIN..=DATE_MODEL_JD_TT_MAX).contains(&jd_tt) {
        return Err(SunError::DateOutOfRange {
            jd_tt,
            min_jd_tt: DATE_MODEL_JD_TT_MIN,
            max_jd_tt: DATE_MODEL_JD_TT_MAX,
        });
    }
    let t = (jd_tt - J2000_JD_TT) / JULIAN_CENTURY_DAYS; // T (25.1)
    let tau = 0.1 * t; // τ, Julian millennia
    let l0 = (280.466_46 + 36_000.769_83 * t + 0.000_303_2 * t * t) * DEG; // L₀ (25.2)
    let m = (357.529_11 + 35_999.050_29 * t - 0.000_153_7 * t * t) * DEG; // M (25.3)
    let e = 0.016_708_634 - 0.000_042_037 * t - 0.000_000_126_7 * t * t; // e (25.4)
                                                                         // C = (1.914602° − 0.004817° T − 0.000014° T²) sin M + (0.019993° − 0.000101° T) sin 2M + 0.000289° sin 3M
    let c = ((1.914_602 - 0.004_817 * t - 0.000_014 * t * t) * libm::sin(m)
        + (0.019_993 - 0.000_101 * t) * libm::sin(2.0 * m)
        + 0.000_289 * libm::sin(3.0 * m))
        * DEG;
    let true_longitude = l0 + c + series(&LONGITUDE_TERMS, tau); // λ☉, geometric, mean equinox of date
    let nu = m + c; // ν = M + C
                    // R = 1.000001018 (1 − e²)/(1 + e cos ν) (25.5), plus the perturbations
    let r = 1.000_001_018 * (1.0 - e * e) / (1.0 + e * libm::cos(nu)) + series(&RADIUS_TERMS, tau);
    let beta = -series(&LATITUDE_TERMS, tau); // β☉ = −B (geocentric Sun opposite the heliocentric Earth)
    let lambda = wrap_two_pi(true_longitude - 20.489_8 * ARCSEC / r); // λ = λ☉ − 20.4898″/R (25.10)
    let eps = mean_obliquity_rad(t); // ε_A
                                     // Ecliptic (cos β cos λ, cos β sin λ, sin β) rotated by −ε_A about X into the mean equator of date.
    let (sl, cl) = (libm::sin(lambda), libm::cos(lambda));
    let (sb, cb) = (libm::sin(beta), libm::cos(beta));
    let (se, ce) = (libm::sin(eps), libm::cos(eps));
    let ecl_y = cb * sl;
    let direction = Vector3::new(cb * cl, ecl_y * ce - sb * se, ecl_y * se + sb * ce);
    Ok(SunGeometry {
        direction_eq: direction,
        ecliptic_longitude_rad: lambda,
        obliquity_rad: eps,
        distance_au: r,
        mean_distance_au: crate::planet::Planet::Earth.constants().mean_distance_au,
    })
}

/// Newton iterations allowed when solving λ(t) = 0 for the March equinox; from a guess within ±2 d the error
/// falls below 1e-8 d in 3 iterations.
const EQUINOX_MAX_ITERATIONS: u32 = 12;

/// The instant (Julian date, TT) of the March equinox of `year` under this model: the root of the apparent
/// longitude of date λ(t) = 0 (mean equinox of date, aberration included).
///
/// This is the crossing of the **mean** equinox, consistent with this module's frame. Published equinox times
/// (almanacs, Meeus ch. 27) are crossings of the *true* equinox, nutation included; they differ from this by
/// Δψ / (dλ/dt), up to ±7 min (e.g. 2000: 358 s later).
///
/// Against pyerfa's equinox instants for 1950–2099 (`fixtures/sun/`) this agrees within 65 s (λ moves 0.0411″/s,
/// and the model's longitude error there is ≤ 2.7″).
///
/// # Errors
/// [`SunError::DateOutOfRange`] if an iterate falls outside the model's accepted range (years 1800–2199 are
/// inside); a failure to converge (not expected) is reported as [`SunError::NonFinite`] carrying the last iterate.
pub fn march_equinox_jd_tt(year: i32) -> Result<f64, SunError> {
    // First guess: 2000 Mar 20 07:35 TT (JD 2451623.816) advanced by whole tropical years.
    let mut jd = 2_451_623.816 + super::equinox::EARTH_TROPICAL_YEAR_DAYS * f64::from(year - 2000);
    // dλ/dt ≈ 360°/365.2422 d at the equinox (±3 % from the eccentricity; Newton tolerates it).
    let rate = core::f64::consts::TAU / super::equinox::EARTH_TROPICAL_YEAR_DAYS;
    for _ in 0..EQUINOX_MAX_ITERATIONS {
        let lambda = sun_of_date(jd)?.ecliptic_longitude_rad;
        let signed = if lambda > PI {
            lambda - core::f64::consts::TAU
        } else {
            lambda
        };
        let step = signed / rate;
        jd -= step;
        if libm::fabs(step) < 1e-8 {
            return Ok(jd);
        }
    }
    Err(SunError::NonFinite {
        quantity: "march_equinox_jd_tt",
        value: jd,
    })
}

/// Days Δt since the most recent March equinox at or before `jd_tt` — the time argument of the dissertation's
/// equinox model ([`super::SunModel::Equinox`]) for a real date. Δt ∈ [0, ~365.25).
///
/// # Errors
/// [`SunError::NonFinite`] for a non-finite date, [`SunError::DateOutOfRange`] outside the model's range (the
/// equinox before the date must also be in range, so dates before 1800 March 20 are rejected).
pub fn days_since_march_equinox(jd_tt: f64) -> Result<f64, SunError> {
    if !jd_tt.is_finite() {
        return Err(SunError::NonFinite {
            quantity: "jd_tt",
            value: jd_tt,
        });
    }
    if !(DATE_MODEL_JD_TT_MIN..=DATE_MODEL_JD_TT_MAX).contains(&jd_tt) {
        return Err(SunError::DateOutOfRange {
            jd_tt,
            min_jd_tt: DATE_MODEL_JD_TT_MIN,
            max_jd_tt: DATE_MODEL_JD_TT_MAX,
        });
    }
    // The year whose March equinox most recently passed, to ±1: equinoxes recur every tropical year from
    // 2000 Mar 20.316 TT. The cast is in range (the date is within 1800–2200).
    let approx_year = 2000.0 + libm::floor((jd_tt - 2_451_623.816) / super::equinox::EARTH_TROPICAL_YEAR_DAYS);
    let year = approx_year as i32;
    let mut equinox = march_equinox_jd_tt(year)?;
    if equinox > jd_tt {
        equinox = march_equinox_jd_tt(year - 1)?;
    } else if jd_tt - equinox > 365.0 {
        // Within a day of the next equinox, which may already have passed.
        if let Ok(next) = march_equinox_jd_tt(year + 1) {
            if next <= jd_tt {
                equinox = next;
            }
        }
    }
    Ok(jd_tt - equinox)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meeus_example_25a() {
        // Meeus example 25.a: 1992 Oct 13.0 TD = JD 2448908.5. The VSOP87 answer of example 25.b is
        // apparent λ = 199°54′21.818″ *with* nutation Δψ = +15.908″ and R = 0.99760775 AU; without nutation the
        // apparent longitude of date is 199°54′05.910″. Our truncated series should match to a few arcseconds
        // (the error budget of the fixture test); allow 5″.
        let g = sun_of_date(2_448_908.5).unwrap();
        let expected = (199.0 + 54.0 / 60.0 + 5.910 / 3600.0) * DEG;
        let err_arcsec = (g.ecliptic_longitude_rad - expected) / ARCSEC;
        assert!(err_arcsec.abs() < 5.0, "λ error {err_arcsec}″");
        assert!((g.distance_au - 0.997_607_75).abs() < 2e-5, "R = {}", g.distance_au);
        // Mean obliquity of date there: 23°26′24.83″ (IAU 1976 in Meeus); IAU 2006 differs by < 0.1″.
        let eps_expected = (23.0 + 26.0 / 60.0 + 24.83 / 3600.0) * DEG;
        assert!(((g.obliquity_rad - eps_expected) / ARCSEC).abs() < 0.1);
    }

    #[test]
    fn direction_is_unit() {
        for k in 0..200 {
            let jd = DATE_MODEL_JD_TT_MIN + f64::from(k) * 730.0;
            let g = sun_of_date(jd).unwrap();
            assert!((g.direction_eq.norm() - 1.0).abs() < 1e-15);
            // Perihelion/aphelion distances a(1 ∓ e) with e = 0.01671–0.01679 over 1800–2200 and perturbations
            // of ≤ 1e-4 AU.
            assert!(
                g.distance_au > 0.9831 && g.distance_au < 1.0169,
                "R = {}",
                g.distance_au
            );
        }
    }

    #[test]
    fn obliquity_at_j2000() {
        // ε_A(J2000) = 84381.406″ exactly (IAU 2006).
        assert_eq!(mean_obliquity_rad(0.0), 84_381.406 * ARCSEC);
    }

    #[test]
    fn bad_dates_get_typed_errors() {
        assert!(matches!(
            sun_of_date(f64::NAN),
            Err(SunError::NonFinite { quantity: "jd_tt", .. })
        ));
        assert!(matches!(
            sun_of_date(DATE_MODEL_JD_TT_MAX + 1.0),
            Err(SunError::DateOutOfRange { .. })
        ));
        assert!(matches!(sun_of_date(0.0), Err(SunError::DateOutOfRange { .. })));
        assert!(sun_of_date(DATE_MODEL_JD_TT_MIN).is_ok());
    }

    #[test]
    fn march_equinox_2000_and_range_edges() {
        // The published 2000 March equinox is 07:35 UT (TT = UT + 64 s). That is the *true*-equinox crossing
        // (nutation included); this model's crossing is the *mean* equinox's. Nutation in longitude then was
        // Δψ = −14.72″ (IAU 2000A), so the mean crossing comes 14.72″ / 0.04107″ s⁻¹ = 358 s earlier. Tolerance:
        // the published minute's rounding (±30 s) plus the model's ≤ 66 s, i.e. 1.6 min.
        let jd = march_equinox_jd_tt(2000).unwrap();
        let expected = 2_451_623.5 + (7.0 * 3600.0 + 35.0 * 60.0 + 64.0 - 358.0) / 86_400.0;
        assert!((jd - expected).abs() * 1440.0 < 1.6, "{jd} vs {expected}");
        assert!(march_equinox_jd_tt(1800).is_ok());
        assert!(march_equinox_jd_tt(2199).is_ok());
        assert!(matches!(
            march_equinox_jd_tt(1700),
            Err(SunError::DateOutOfRange { .. })
        ));
        assert!(matches!(
            march_equinox_jd_tt(2300),
            Err(SunError::DateOutOfRange { .. })
        ));
    }

    #[test]
    fn days_since_march_equinox_wraps_at_the_equinox() {
        let eq = march_equinox_jd_tt(2026).unwrap();
        let just_after = days_since_march_equinox(eq + 1e-3).unwrap();
        assert!((just_after - 1e-3).abs() < 1e-6, "{just_after}");
        let just_before = days_since_march_equinox(eq - 1e-3).unwrap();
        // The previous equinox was one tropical year earlier, to within the ±~15 min year-to-year scatter.
        assert!(
            (just_before - (EARTH_TROPICAL_YEAR - 1e-3)).abs() < 0.02,
            "{just_before}"
        );
        // Before 1800 March 20 the previous equinox is outside the model's range.
        assert!(matches!(
            days_since_march_equinox(DATE_MODEL_JD_TT_MIN + 10.0),
            Err(SunError::DateOutOfRange { .. })
        ));
        assert!(days_since_march_equinox(DATE_MODEL_JD_TT_MAX).is_ok());
        assert!(matches!(
            days_since_march_equinox(f64::NAN),
            Err(SunError::NonFinite { .. })
        ));
    }

    const EARTH_TROPICAL_YEAR: f64 = super::super::equinox::EARTH_TROPICAL_YEAR_DAYS;
}
