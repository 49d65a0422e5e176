//! The dissertation's Sun model (§1.4.1, (1.43)–(1.49)), in corrected form.
//!
//! The planet moves on a two-body heliocentric orbit in the ecliptic plane (the dissertation's assumption:
//! orbit inclination zero), with eccentricity e, longitude of perihelion ϖ = Ω_pl + ω_pl and semi-major axis a.
//! Time is counted in days Δt from the planet's vernal equinox D, where the Sun's apparent (planetocentric)
//! ecliptic longitude Φ is zero.
//!
//! ## Corrected equations
//!
//! The Sun seen from the planet lies opposite the planet seen from the Sun, so the Sun's ecliptic longitude is
//! the planet's heliocentric longitude plus 180°:
//!
//! ```text
//! Φ = ϖ + ν + π                                    (replaces 1.49)
//! ```
//!
//! At the vernal equinox Φ = 0, so the planet's true anomaly there is
//!
//! ```text
//! ν_D = π − ϖ                                      (replaces 1.45)
//! E_D = 2 atan2(√(1−e) sin(ν_D/2), √(1+e) cos(ν_D/2))   (1.46, quadrant-safe form)
//! M_D = E_D − e sin E_D                            (1.47, with t measured from D)
//! M   = M_D + n Δt,   n = 2π / T                   (replaces 1.48)
//! M   = E − e sin E                                (Kepler's equation, solved for E)
//! ν   = 2 atan2(√(1+e) sin(E/2), √(1−e) cos(E/2))
//! Φ   = ν − ν(E_D)   (mod 2π)                      (= ϖ + ν + π − 2π)
//! d   = a (1 − e cos E)                            (Sun–planet distance)
//! S   = (cos Φ, sin Φ cos ε_pl, sin Φ sin ε_pl)    (1.43)
//! ```
//!
//! The printed (1.45) puts the planet at ν_D = 2π − ϖ, i.e. at heliocentric longitude 0, where the Sun is at
//! Φ = 180° (the *autumnal* equinox), and the printed (1.49) Φ = π − (ϖ + ν) decreases with time. Both are
//! replaced as above; see `docs/DEVIATIONS.md`.
//!
//! ## The period T
//!
//! The model has fixed axes (no precession), so the anomalistic, sidereal and tropical years coincide in it.
//! We take T as the planet's **tropical** year for the Earth and the Moon, so that Φ returns to 0 at the next
//! real March equinox, and its sidereal orbital period for the other planets (their equinoxes precess by a
//! negligible amount per orbit). The dissertation's n = √(μ☉/a³) with Table 4.2's rounded L would give periods
//! off by up to 3 % (Mercury: L = 0.38 AU vs a = 0.387 AU), which is why the tabulated period is used instead.
//!
//! The semi-major axis a is Table 4.2's mean distance L, so the flux option [`FluxDistance::Mean`]
//! (S = S₀/L², (1.41)) and the orbit agree on what "mean" means.
//!
//! [`FluxDistance::Mean`]: super::FluxDistance::Mean

use core::f64::consts::{PI, TAU};

use super::{direction_from_longitude, wrap_two_pi, SunError, SunGeometry};
use crate::planet::Planet;

/// The mean tropical year at J2000.0 (days): 365.2421896698 d, Laskar (1986), A&A 157, 59 (the constant
/// term of his tropical-year polynomial).
pub const EARTH_TROPICAL_YEAR_DAYS: f64 = 365.242_189_669_8;

/// Sidereal orbital periods (days), NASA GSFC Planetary Fact Sheets (D. R. Williams), "sidereal orbit period".
const VENUS_SIDEREAL_PERIOD_DAYS: f64 = 224.701;
const MARS_SIDEREAL_PERIOD_DAYS: f64 = 686.980;
const MERCURY_SIDEREAL_PERIOD_DAYS: f64 = 87.969;

/// A planet's heliocentric two-body orbit, as the equinox model needs it.
///
/// [`EquinoxOrbit::for_planet`] fills it from [`crate::planet::PlanetConstants`]; [`EquinoxOrbit::new`] accepts
/// any valid orbit. The fields are public for inspection; [`EquinoxOrbit::sun`] re-validates them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EquinoxOrbit {
    /// Eccentricity e of the heliocentric orbit, in [0, 1).
    pub eccentricity: f64,
    /// Longitude of perihelion ϖ (rad), measured in the ecliptic from the vernal equinox.
    pub longitude_of_perihelion_rad: f64,
    /// Obliquity ε_pl of the planet's equator to its orbit (rad), used in (1.43).
    pub obliquity_rad: f64,
    /// Semi-major axis a (AU); Table 4.2's mean distance L.
    pub semi_major_axis_au: f64,
    /// Orbital period T (days) of the model: the tropical year for the Earth and the Moon, the sidereal period
    /// otherwise.
    pub period_days: f64,
}

impl EquinoxOrbit {
    /// The orbit of `planet` from its constants (`orbit_eccentricity`, `longitude_of_perihelion_rad`,
    /// `obliquity_rad`, `mean_distance_au`) and its period (see the module docs). The Moon shares the Earth's
    /// heliocentric orbit, with its own equator's obliquity.
    pub fn for_planet(planet: Planet) -> EquinoxOrbit {
        let c = planet.constants();
        let period_days = match planet {
            Planet::Earth | Planet::Moon => EARTH_TROPICAL_YEAR_DAYS,
            Planet::Venus => VENUS_SIDEREAL_PERIOD_DAYS,
            Planet::Mars => MARS_SIDEREAL_PERIOD_DAYS,
            Planet::Mercury => MERCURY_SIDEREAL_PERIOD_DAYS,
        };
        EquinoxOrbit {
            eccentricity: c.orbit_eccentricity,
            longitude_of_perihelion_rad: c.longitude_of_perihelion_rad,
            obliquity_rad: c.obliquity_rad,
            semi_major_axis_au: c.mean_distance_au,
            period_days,
        }
    }

    /// A validated orbit.
    ///
    /// # Errors
    /// [`SunError::InvalidEccentricity`] unless 0 ≤ e < 1, [`SunError::InvalidSemiMajorAxis`] unless a > 0,
    /// [`SunError::InvalidPeriod`] unless T > 0, [`SunError::NonFinite`] for a non-finite angle.
    pub fn new(
        eccentricity: f64,
        longitude_of_perihelion_rad: f64,
        obliquity_rad: f64,
        semi_major_axis_au: f64,
        period_days: f64,
    ) -> Result<EquinoxOrbit, SunError> {
        let orbit = EquinoxOrbit {
            eccentricity,
            longitude_of_perihelion_rad,
            obliquity_rad,
            semi_major_axis_au,
            period_days,
        };
        orbit.validate()?;
        Ok(orbit)
    }

    fn validate(&self) -> Result<(), SunError> {
        let e = self.eccentricity;
        if !(0.0..1.0).contains(&e) {
            return Err(SunError::InvalidEccentricity { eccentricity: e });
        }
        if !(self.semi_major_axis_au > 0.0 && self.semi_major_axis_au.is_finite()) {
            return Err(SunError::InvalidSemiMajorAxis {
                semi_major_axis_au: self.semi_major_axis_au,
            });
        }
        if !(self.period_days > 0.0 && self.period_days.is_finite()) {
            return Err(SunError::InvalidPeriod {
                period_days: self.period_days,
            });
        }
        for (quantity, value) in [
            ("longitude_of_perihelion_rad", self.longitude_of_perihelion_rad),
            ("obliquity_rad", self.obliquity_rad),
        ] {
            if !value.is_finite() {
                return Err(SunError::NonFinite { quantity, value });
            }
        }
        Ok(())
    }

    /// Mean motion n = 2π/T (rad/day).
    pub fn mean_motion_rad_per_day(&self) -> f64 {
        TAU / self.period_days
    }

    /// The eccentric anomaly E_D (rad) of the planet at the vernal equinox, where ν_D = π − ϖ (corrected (1.45),
    /// (1.46)).
    fn eccentric_anomaly_at_equinox(&self) -> f64 {
        let nu_d = PI - self.longitude_of_perihelion_rad; // ν_D = π − ϖ
        eccentric_from_true(nu_d, self.eccentricity)
    }

    /// The Sun seen from the planet, `days_since_vernal_equinox` days (Δt) after the vernal equinox.
    ///
    /// Returns Φ in [0, 2π), S (1.43) in the planet's equatorial frame, the distance d = a(1 − e cos E) and the
    /// mean distance L = a. Φ(0) is exactly 0.
    ///
    /// # Errors
    /// [`SunError::NonFinite`] for a non-finite Δt, the validation errors of [`EquinoxOrbit::new`], and
    /// [`SunError::KeplerNoConvergence`] (not expected for a valid orbit).
    pub fn sun(&self, days_since_vernal_equinox: f64) -> Result<SunGeometry, SunError> {
        let dt = days_since_vernal_equinox;
        if !dt.is_finite() {
            return Err(SunError::NonFinite {
                quantity: "days_since_vernal_equinox",
                value: dt,
            });
        }
        self.validate()?;
        let e = self.eccentricity;
        let e_d = self.eccentric_anomaly_at_equinox(); // E_D (1.46)
        let ecc_anomaly = if dt == 0.0 {
            // M = M_D, whose solution of Kepler's equation is E_D by construction (1.47).
            e_d
        } else {
            // M_D = E_D − e sin E_D (1.47)
            let m_d = e_d - e * libm::sin(e_d);
            // n Δt, reduced by whole periods first so that a large Δt keeps its precision.
            let revolutions = dt / self.period_days;
            let frac = revolutions - libm::floor(revolutions);
            let m = m_d + TAU * frac; // M = M_D + n Δt
            solve_kepler(m, e)?
        };
        let nu = true_from_eccentric(ecc_anomaly, e);
        let nu_d = true_from_eccentric(e_d, e);
        let phi = wrap_two_pi(nu - nu_d); // Φ = ϖ + ν + π (mod 2π) = ν − ν_D
        let distance_au = self.semi_major_axis_au * (1.0 - e * libm::cos(ecc_anomaly)); // d = a(1 − e cos E)
        Ok(SunGeometry {
            direction_eq: direction_from_longitude(phi, self.obliquity_rad),
            ecliptic_longitude_rad: phi,
            obliquity_rad: self.obliquity_rad,
            distance_au,
            mean_distance_au: self.semi_major_axis_au,
        })
    }
}

// The anomaly conversions (1.36)–(1.37) are the orbit module's; the planet's heliocentric orbit is a Kepler orbit
// like the spacecraft's.
use crate::orbit::kepler::{eccentric_from_true, true_from_eccentric};

/// Solves Kepler's equation M = E − e sin E for E (rad) with the orbit module's bounded solver, after reducing M
/// to (−π, π]; the result is the E of that reduced M.
fn solve_kepler(mean_anomaly_rad: f64, e: f64) -> Result<f64, SunError> {
    let mut m = wrap_two_pi(mean_anomaly_rad);
    if m > PI {
        m -= TAU;
    }
    crate::orbit::kepler::eccentric_anomaly(m, e).map_err(|_| SunError::KeplerNoConvergence {
        mean_anomaly_rad: m,
        eccentricity: e,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames::wrap_pi;

    const DEG: f64 = PI / 180.0;

    fn earth() -> EquinoxOrbit {
        EquinoxOrbit::for_planet(Planet::Earth)
    }

    #[test]
    fn kepler_solves_to_rounding_for_all_e() {
        // Residual |E − e sin E − M| at the f64 rounding level of |E| ≤ π (a few ulp of π ≈ 4.4e-16 each).
        for ie in 0..100 {
            let e = f64::from(ie) * 0.01;
            for im in -180..=180 {
                let m = f64::from(im) * DEG;
                let ecc = solve_kepler(m, e).unwrap();
                // The solver works on M reduced to (−π, π]; compare modulo 2π.
                let r = wrap_pi(ecc - e * ecc.sin() - m);
                assert!(r.abs() < 2e-15, "e={e} M={m} residual {r}");
            }
        }
    }

    #[test]
    fn anomaly_conversions_round_trip() {
        for e in [0.0, 0.0167, 0.2056, 0.9] {
            for k in -17..=17 {
                let nu = f64::from(k) * 10.0 * DEG;
                let back = true_from_eccentric(eccentric_from_true(nu, e), e);
                assert!(wrap_pi(back - nu).abs() < 1e-13, "e={e} ν={nu} back={back}");
            }
        }
    }

    #[test]
    fn phi_is_zero_at_the_vernal_equinox_for_every_planet() {
        for p in Planet::ALL {
            let g = EquinoxOrbit::for_planet(p).sun(0.0).unwrap();
            assert_eq!(g.ecliptic_longitude_rad, 0.0, "{p:?}");
            assert_eq!(g.direction_eq, nalgebra::Vector3::x(), "{p:?}");
        }
    }

    #[test]
    fn phi_increases_monotonically_through_a_year_for_every_planet() {
        for p in Planet::ALL {
            let orbit = EquinoxOrbit::for_planet(p);
            let steps = 2000;
            let mut unwrapped_prev = 0.0;
            let mut prev = 0.0;
            for k in 1..=steps {
                let dt = orbit.period_days * f64::from(k) / f64::from(steps);
                let phi = orbit.sun(dt).unwrap().ecliptic_longitude_rad;
                let mut dphi = phi - prev;
                if dphi < -PI {
                    dphi += TAU;
                }
                // Strictly increasing: the smallest rate is at aphelion, n (1−e)²/√(1−e²)³ > 0.
                assert!(dphi > 0.0, "{p:?} Φ decreased at Δt={dt}: {prev} → {phi}");
                unwrapped_prev += dphi;
                prev = phi;
            }
            // One full period adds exactly one revolution.
            assert!((unwrapped_prev - TAU).abs() < 1e-9, "{p:?} {unwrapped_prev}");
        }
    }

    #[test]
    fn phi_returns_to_zero_after_one_period() {
        for p in Planet::ALL {
            let orbit = EquinoxOrbit::for_planet(p);
            for k in [1.0, 2.0, -1.0, 100.0] {
                let phi = orbit.sun(k * orbit.period_days).unwrap().ecliptic_longitude_rad;
                // Only rounding in M_D + 2π·frac and in Kepler's solution: ≤ 1e-12 rad.
                assert!(wrap_pi(phi).abs() < 1e-12, "{p:?} k={k} Φ={phi}");
            }
        }
        // The Earth's model year is the tropical year.
        let g = earth().sun(EARTH_TROPICAL_YEAR_DAYS).unwrap();
        assert!(wrap_pi(g.ecliptic_longitude_rad).abs() < 1e-12);
    }

    #[test]
    fn earth_seasons_have_the_right_lengths() {
        // Real season lengths around 2000 (Meeus, "Astronomical Algorithms", 2nd ed., ch. 27, table of season lengths) are spring
        // 92.76 d, summer 93.65 d, autumn 89.84 d, winter 88.99 d. The model has the J2000 ϖ and e, so
        // each solstice/equinox should fall within ~0.1 d of those; we find each crossing by bisection and allow
        // 0.2 d (0.2° of Φ), far less than the 1-degree tolerance the brief allows at the solstice.
        let orbit = earth();
        let crossing = |target: f64, lo0: f64, hi0: f64| {
            let (mut lo, mut hi) = (lo0, hi0);
            for _ in 0..80 {
                let mid = 0.5 * (lo + hi);
                let phi = orbit.sun(mid).unwrap().ecliptic_longitude_rad;
                if phi < target {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            0.5 * (lo + hi)
        };
        let summer = crossing(90.0 * DEG, 80.0, 100.0);
        let autumn = crossing(180.0 * DEG, 175.0, 195.0);
        let winter = crossing(270.0 * DEG, 260.0, 280.0);
        assert!((summer - 92.76).abs() < 0.2, "summer solstice at Δt={summer}");
        assert!(
            (autumn - summer - 93.65).abs() < 0.2,
            "summer length {}",
            autumn - summer
        );
        assert!(
            (winter - autumn - 89.84).abs() < 0.2,
            "autumn length {}",
            winter - autumn
        );
        assert!(
            (EARTH_TROPICAL_YEAR_DAYS - winter - 88.99).abs() < 0.2,
            "winter length {}",
            EARTH_TROPICAL_YEAR_DAYS - winter
        );
        // The brief's check: Φ(93 d) ≈ 90° within a degree.
        let phi93 = orbit.sun(93.0).unwrap().ecliptic_longitude_rad / DEG;
        assert!((phi93 - 90.0).abs() < 1.0, "Φ(93 d) = {phi93}°");
        // At the summer solstice the Sun is at the northernmost point: S = (0, cos ε, sin ε).
        let s = orbit.sun(summer).unwrap().direction_eq;
        let eps = Planet::Earth.constants().obliquity_rad;
        assert!((s - nalgebra::Vector3::new(0.0, eps.cos(), eps.sin())).norm() < 1e-9);
    }

    #[test]
    fn earth_perihelion_and_aphelion() {
        // Perihelion: Φ = ϖ + 180° = 282.94°, about Jan 3, i.e. Δt ≈ −77 d (or +288 d); d = a(1 − e) = 0.98329 AU.
        let orbit = earth();
        let mut best = (f64::INFINITY, 0.0);
        let mut worst = (0.0, 0.0);
        for k in 0..=36_525 {
            let dt = f64::from(k) * 0.01;
            let d = orbit.sun(dt).unwrap().distance_au;
            if d < best.0 {
                best = (d, dt);
            }
            if d > worst.0 {
                worst = (d, dt);
            }
        }
        let e = Planet::Earth.constants().orbit_eccentricity;
        // Sampling at 0.01 d near the extremum changes d by < 1e-9 AU (d″ ≈ e n² ≈ 5e-6 AU/d²).
        assert!((best.0 - (1.0 - e)).abs() < 1e-8, "perihelion distance {}", best.0);
        assert!((best.0 - 0.9833).abs() < 1e-4);
        assert!((best.1 - 288.0).abs() < 2.0, "perihelion at Δt = {}", best.1);
        let before = orbit.sun(best.1 - EARTH_TROPICAL_YEAR_DAYS).unwrap();
        assert!((before.distance_au - best.0).abs() < 1e-12);
        assert!((worst.0 - (1.0 + e)).abs() < 1e-8, "aphelion distance {}", worst.0);
        // Aphelion about Jul 4: Δt ≈ 106 d.
        assert!((worst.1 - 106.0).abs() < 2.0, "aphelion at Δt = {}", worst.1);
        // Φ at perihelion is ϖ + 180°.
        let phi = orbit.sun(best.1).unwrap().ecliptic_longitude_rad;
        let varpi = Planet::Earth.constants().longitude_of_perihelion_rad;
        assert!(wrap_pi(phi - varpi - PI).abs() < 0.01 * DEG);
    }

    /// The regime of one SPEC §7 reference case under a given Sun vector: (in shadow, specular γ_S > 60°).
    fn regime(
        hp_km: f64,
        ha_km: f64,
        raan_deg: f64,
        inc_deg: f64,
        argp_deg: f64,
        u_deg: f64,
        sun: &nalgebra::Vector3<f64>,
    ) -> (bool, bool) {
        let c = Planet::Earth.constants();
        let (rp, ra) = (c.mean_radius_m + hp_km * 1e3, c.mean_radius_m + ha_km * 1e3);
        let (a, e) = (0.5 * (rp + ra), (ra - rp) / (ra + rp)); // corrected (1.31)
        let radius = a * (1.0 - e * e) / (1.0 + e * ((u_deg - argp_deg) * DEG).cos()); // corrected (1.39)
        let b = crate::frames::equatorial_to_orbital(raan_deg * DEG, inc_deg * DEG, u_deg * DEG);
        let r_hat: nalgebra::Vector3<f64> = b.row(1).transpose();
        let gamma_s = crate::shadow::sun_zenith_angle(&r_hat, sun).unwrap();
        let theta0 = crate::shadow::angular_radius(c.reflecting_radius_m, radius).unwrap();
        (crate::shadow::in_shadow(gamma_s, theta0), gamma_s > 60.0 * DEG)
    }

    #[test]
    fn corrected_sun_reproduces_the_reference_case_regimes() {
        // SPEC §7 / issue 2: 2.2 is in shadow, all others lit; γ_S ≤ 60° in 1.x and 3.2; γ_S > 60° in 2.1, 2.3,
        // 3.1, 3.3. The corrected model gives exactly this; the printed (1.45)+(1.49) — Δt from the autumnal
        // equinox and Φ = π − (ϖ + ν), i.e. Φ_printed(Δt) = −Φ(Δt + Δt_autumn) — does not (it puts case 1 in
        // shadow), which is the evidence for the correction.
        let orbit = earth();
        // Δt of the autumnal equinox (Φ = π), by bisection.
        let (mut lo, mut hi) = (170.0, 200.0);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if orbit.sun(mid).unwrap().ecliptic_longitude_rad < PI {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let autumn = 0.5 * (lo + hi);
        let eps = Planet::Earth.constants().obliquity_rad;
        let corrected = |dt: f64| orbit.sun(dt).unwrap().direction_eq;
        let printed = |dt: f64| {
            let phi = orbit.sun(dt + autumn).unwrap().ecliptic_longitude_rad;
            super::super::direction_from_longitude(-phi, eps)
        };
        // (H_π, H_a, Ω, i, ω, u, Δt) and the expected (shadow, specular).
        #[rustfmt::skip]
        let cases: [(&str, [f64; 7], (bool, bool)); 7] = [
            ("1.x", [500.0, 500.0, 30.0, 20.0, 0.0, 0.0, 0.0], (false, false)),
            ("2.1", [400.0, 600.0, 40.0, 50.0, 60.0, 81.0, 0.0], (false, true)),
            ("2.2", [400.0, 600.0, 40.0, 50.0, 60.0, 147.0, 0.0], (true, true)),
            ("2.3", [400.0, 600.0, 40.0, 50.0, 60.0, 218.0, 0.0], (false, true)),
            ("3.1", [350.0, 850.0, 0.0, 70.0, 90.0, 90.0, 150.0], (false, true)),
            ("3.2", [350.0, 850.0, 0.0, 70.0, 90.0, 180.0, 150.0], (false, false)),
            ("3.3", [350.0, 850.0, 0.0, 70.0, 90.0, 270.0, 150.0], (false, true)),
        ];
        let mut printed_mismatches = 0;
        for (name, [hp, ha, raan, inc, argp, u, dt], expected) in cases {
            let got = regime(hp, ha, raan, inc, argp, u, &corrected(dt));
            assert_eq!(got, expected, "case {name}");
            if regime(hp, ha, raan, inc, argp, u, &printed(dt)) != expected {
                printed_mismatches += 1;
            }
        }
        extern crate std;
        std::println!("printed (1.45)+(1.49) contradicts {printed_mismatches} of 7 stated regimes");
        assert!(
            printed_mismatches >= 1,
            "the printed form should contradict at least one stated regime"
        );
    }

    #[test]
    fn circular_orbit_is_uniform() {
        let orbit = EquinoxOrbit::new(0.0, 1.0, 0.4, 1.0, 360.0).unwrap();
        for k in 0..36 {
            let g = orbit.sun(f64::from(k) * 10.0).unwrap();
            assert!((g.ecliptic_longitude_rad - f64::from(k) * 10.0 * DEG).abs() < 1e-13);
            assert!((g.distance_au - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn mean_distance_is_table_4_2() {
        for p in Planet::ALL {
            let g = EquinoxOrbit::for_planet(p).sun(10.0).unwrap();
            assert_eq!(g.mean_distance_au, p.constants().mean_distance_au);
            let e = p.constants().orbit_eccentricity;
            assert!(g.distance_au >= g.mean_distance_au * (1.0 - e) - 1e-15);
            assert!(g.distance_au <= g.mean_distance_au * (1.0 + e) + 1e-15);
            assert!((g.direction_eq.norm() - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn bad_input_gets_typed_errors() {
        let orbit = earth();
        assert!(matches!(
            orbit.sun(f64::NAN),
            Err(SunError::NonFinite {
                quantity: "days_since_vernal_equinox",
                ..
            })
        ));
        assert!(matches!(orbit.sun(f64::INFINITY), Err(SunError::NonFinite { .. })));
        assert_eq!(
            EquinoxOrbit::new(1.0, 0.0, 0.0, 1.0, 365.0),
            Err(SunError::InvalidEccentricity { eccentricity: 1.0 })
        );
        assert!(matches!(
            EquinoxOrbit::new(f64::NAN, 0.0, 0.0, 1.0, 365.0),
            Err(SunError::InvalidEccentricity { .. })
        ));
        assert_eq!(
            EquinoxOrbit::new(0.1, 0.0, 0.0, -1.0, 365.0),
            Err(SunError::InvalidSemiMajorAxis {
                semi_major_axis_au: -1.0
            })
        );
        assert_eq!(
            EquinoxOrbit::new(0.1, 0.0, 0.0, 1.0, 0.0),
            Err(SunError::InvalidPeriod { period_days: 0.0 })
        );
        let mut bad = orbit;
        bad.obliquity_rad = f64::NAN;
        assert!(matches!(
            bad.sun(1.0),
            Err(SunError::NonFinite {
                quantity: "obliquity_rad",
                ..
            })
        ));
    }

    #[test]
    fn huge_delta_t_keeps_precision() {
        let orbit = earth();
        let a = orbit.sun(10.0).unwrap().ecliptic_longitude_rad;
        let b = orbit
            .sun(10.0 + 1000.0 * EARTH_TROPICAL_YEAR_DAYS)
            .unwrap()
            .ecliptic_longitude_rad;
        // 1000 years: Δt ≈ 3.65e5 d carries ~6e-11 d of rounding, ~1e-12 rad of Φ.
        assert!(wrap_pi(a - b).abs() < 1e-9, "{a} vs {b}");
    }
}
