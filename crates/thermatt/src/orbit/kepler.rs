//! Kepler's equation (1.33–1.37) and the dissertation's two-body orbit (§1.3).
//!
//! The orbit is built from the perigee and apogee altitudes above the planet's mean radius R, the right
//! ascension of the ascending node Ω, the inclination i and the argument of perigee ω:
//!
//! * r_p = R + H_π, r_a = R + H_a, a = (r_p + r_a)/2
//! * e = (r_a − r_p)/(r_a + r_p) — the printed (1.31) uses altitudes; see `docs/DEVIATIONS.orbit.md`
//! * p = a(1 − e²), r = p/(1 + e cos ν) — the printed (1.39) has sin ν
//! * u = ω + ν
//!
//! Time is counted from the ascending node (t₀ = 0 at ν₀ = −ω): t → M = M₀ + n t → E (Kepler) → ν → u.

use core::f64::consts::{PI, TAU};
use nalgebra::Vector3;

use super::{finite, wrap_two_pi, OrbitError, OrbitInput, OrbitState};
use crate::frames;
use crate::planet::PlanetConstants;

/// The iteration bound of [`eccentric_anomaly`]. Newton from the starter below needs at most 5 iterations for
/// e ≤ 0.7, 9 for e ≤ 0.99 and 12 for e = 0.999 (measured on a dense grid of M in the tests); the bound only
/// guards against a logic error.
pub const KEPLER_MAX_ITERATIONS: u32 = 64;

/// The mean anomaly M = E − e sin E (1.33) for eccentric anomaly E (rad) and eccentricity e.
pub fn mean_anomaly(eccentric_anomaly_rad: f64, eccentricity: f64) -> f64 {
    eccentric_anomaly_rad - eccentricity * libm::sin(eccentric_anomaly_rad)
}

fn check_eccentricity(eccentricity: f64) -> Result<(), OrbitError> {
    if (0.0..1.0).contains(&eccentricity) {
        Ok(())
    } else {
        Err(OrbitError::EccentricityOutOfRange { eccentricity })
    }
}

/// Solves Kepler's equation M = E − e sin E (1.33) for the eccentric anomaly E (rad), for 0 ≤ e < 1 and any
/// finite M.
///
/// E is returned in the same revolution as M: with M = 2πk + M′, M′ ∈ [−π, π], the result is 2πk + E′ with
/// E′ ∈ [−π, π] and E′ − e sin E′ = M′.
///
/// Method: M′ is reduced to x = |M′| ∈ [0, π], where E′ lies in the bracket [x, min(x + e, π)] (because
/// E − x = e sin E ∈ [0, e]) and f(E) = E − e sin E − x is increasing (f′ = 1 − e cos E ≥ 1 − e > 0) and convex.
/// Newton's method starts right of the root at E₀ = x + e sin(min(x + e, π)), from where it decreases
/// monotonically; any step that would leave the shrinking bracket is replaced by bisection, so the iteration
/// always converges. It stops when the step falls below the rounding floor of f,
/// 4 ε (1 + x)/f′, which leaves E accurate to a few ulp divided by f′ (≤ 1e-13 rad for e ≤ 0.99).
pub fn eccentric_anomaly(mean_anomaly_rad: f64, eccentricity: f64) -> Result<f64, OrbitError> {
    solve_kepler(mean_anomaly_rad, eccentricity).map(|(ecc, _)| ecc)
}

/// [`eccentric_anomaly`] together with the number of Newton/bisection iterations it took.
fn solve_kepler(mean_anomaly_rad: f64, eccentricity: f64) -> Result<(f64, u32), OrbitError> {
    let m = finite(OrbitInput::MeanAnomaly, mean_anomaly_rad)?;
    check_eccentricity(eccentricity)?;
    let e = eccentricity;
    // M = 2πk + M′ with M′ ∈ [−π, π].
    let k = libm::round(m / TAU);
    let m_red = m - TAU * k;
    let x = libm::fabs(m_red).min(PI);
    let sign = if m_red < 0.0 { -1.0 } else { 1.0 };
    if e == 0.0 || x == 0.0 || x == PI {
        // E = M exactly at e = 0, and at the apsides M = 0, π.
        return Ok((TAU * k + sign * x, 0));
    }
    let mut lo = x;
    let mut hi = (x + e).min(PI);
    // Starter: one fixed-point step E₀ = x + e sin(hi) from the upper bound. g(E) = x + e sin E is increasing on
    // [0, π] and g(E*) = E*, so E₀ = g(hi) ≥ E*: the start lies right of the root. f is convex there
    // (f″ = e sin E ≥ 0), so Newton from the right decreases monotonically onto the root and never leaves the
    // bracket; the bisection branch below is a guard only.
    // max/min, not `clamp`: the bracket is ordered (x ≤ π), and `clamp` would link a panic for an unordered one.
    let mut ecc = (x + e * libm::sin(hi)).max(lo).min(hi);
    for iteration in 1..=KEPLER_MAX_ITERATIONS {
        let (s, c) = libm::sincos(ecc);
        let f = ecc - e * s - x; // f(E) = E − e sin E − M
        let fp = 1.0 - e * c; // f′(E) = 1 − e cos E
        if f == 0.0 {
            return Ok((TAU * k + sign * ecc, iteration));
        }
        if f < 0.0 {
            lo = ecc;
        } else {
            hi = ecc;
        }
        let newton = ecc - f / fp;
        let next = if newton >= lo && newton <= hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        let step = libm::fabs(next - ecc);
        ecc = next;
        // Rounding floor of the Newton step: |δf| ≲ 4 ε (1 + x), divided by f′.
        if step <= 4.0 * f64::EPSILON * (1.0 + x) / fp || hi - lo <= 2.0 * f64::EPSILON * hi {
            return Ok((TAU * k + sign * ecc, iteration));
        }
    }
    Err(OrbitError::KeplerNotConverged {
        mean_anomaly_rad,
        eccentricity,
        iterations: KEPLER_MAX_ITERATIONS,
    })
}

/// β = e/(1 + √(1 − e²)), the half-angle factor of the anomaly conversions below.
fn beta(eccentricity: f64) -> f64 {
    eccentricity / (1.0 + libm::sqrt(1.0 - eccentricity * eccentricity))
}

/// True anomaly ν (rad) from eccentric anomaly E, in the same revolution as E.
///
/// Equivalent to tan(ν/2) = √((1+e)/(1−e)) tan(E/2) (1.37), written as ν = E + 2 atan2(β sin E, 1 − β cos E)
/// with β = e/(1 + √(1−e²)) so that it is continuous in E (no quadrant jumps at E = ±π).
pub fn true_from_eccentric(eccentric_anomaly_rad: f64, eccentricity: f64) -> f64 {
    let b = beta(eccentricity);
    let (s, c) = libm::sincos(eccentric_anomaly_rad);
    eccentric_anomaly_rad + 2.0 * libm::atan2(b * s, 1.0 - b * c)
}

/// Eccentric anomaly E (rad) from true anomaly ν, in the same revolution as ν: the inverse of
/// [`true_from_eccentric`], tan(E/2) = √((1−e)/(1+e)) tan(ν/2) (1.37).
pub fn eccentric_from_true(true_anomaly_rad: f64, eccentricity: f64) -> f64 {
    let b = beta(eccentricity);
    let (s, c) = libm::sincos(true_anomaly_rad);
    true_anomaly_rad - 2.0 * libm::atan2(b * s, 1.0 + b * c)
}

/// The dissertation's orbit inputs (§1.3). Lengths in metres above the planet's mean radius, angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitElements {
    /// Perigee altitude H_π (m).
    pub perigee_altitude_m: f64,
    /// Apogee altitude H_a (m).
    pub apogee_altitude_m: f64,
    /// Right ascension of the ascending node Ω (rad).
    pub raan_rad: f64,
    /// Inclination i (rad), [0, π].
    pub inclination_rad: f64,
    /// Argument of perigee ω (rad).
    pub arg_perigee_rad: f64,
}

impl OrbitElements {
    /// The elements from altitudes in km and angles in degrees, as the dissertation's tables give them.
    pub fn from_km_deg(
        perigee_altitude_km: f64,
        apogee_altitude_km: f64,
        raan_deg: f64,
        inclination_deg: f64,
        arg_perigee_deg: f64,
    ) -> Self {
        OrbitElements {
            perigee_altitude_m: perigee_altitude_km * 1e3,
            apogee_altitude_m: apogee_altitude_km * 1e3,
            raan_rad: raan_deg.to_radians(),
            inclination_rad: inclination_deg.to_radians(),
            arg_perigee_rad: arg_perigee_deg.to_radians(),
        }
    }

    /// A circular orbit at `altitude_m`; ω = 0, so u = ν.
    pub fn circular(altitude_m: f64, raan_rad: f64, inclination_rad: f64) -> Self {
        OrbitElements {
            perigee_altitude_m: altitude_m,
            apogee_altitude_m: altitude_m,
            raan_rad,
            inclination_rad,
            arg_perigee_rad: 0.0,
        }
    }
}

/// A two-body orbit built from the dissertation's inputs (§1.3), validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeplerOrbit {
    elements: OrbitElements,
    mu_m3_s2: f64,
    mean_radius_m: f64,
    perigee_radius_m: f64,
    apogee_radius_m: f64,
    semi_major_axis_m: f64,
    eccentricity: f64,
    semi_latus_rectum_m: f64,
    mean_motion_rad_s: f64,
    /// M₀, the mean anomaly at the ascending node (ν₀ = −ω).
    mean_anomaly_at_node_rad: f64,
    /// √(μ/p), the velocity scale (m/s).
    velocity_scale_m_s: f64,
}

impl KeplerOrbit {
    /// Validates the elements against the planet and derives the orbit's shape.
    ///
    /// Errors: a non-finite input; H_π ≤ 0 (perigee at or below the mean radius); H_a < H_π; i ∉ [0, π]; a planet
    /// with non-positive μ or R; e ∉ [0, 1) (only reachable through overflow).
    pub fn new(elements: OrbitElements, planet: &PlanetConstants) -> Result<Self, OrbitError> {
        let h_p = finite(OrbitInput::PerigeeAltitude, elements.perigee_altitude_m)?;
        let h_a = finite(OrbitInput::ApogeeAltitude, elements.apogee_altitude_m)?;
        finite(OrbitInput::Raan, elements.raan_rad)?;
        let inc = finite(OrbitInput::Inclination, elements.inclination_rad)?;
        let omega = finite(OrbitInput::ArgPerigee, elements.arg_perigee_rad)?;
        let mu = planet.mu_m3_s2;
        let radius = planet.mean_radius_m;
        if !(mu.is_finite() && mu > 0.0 && radius.is_finite() && radius > 0.0) {
            return Err(OrbitError::InvalidPlanet {
                mu_m3_s2: mu,
                mean_radius_m: radius,
            });
        }
        if !(h_p > 0.0) {
            return Err(OrbitError::PerigeeBelowSurface {
                perigee_altitude_m: h_p,
                mean_radius_m: radius,
            });
        }
        if h_a < h_p {
            return Err(OrbitError::ApogeeBelowPerigee {
                apogee_altitude_m: h_a,
                perigee_altitude_m: h_p,
            });
        }
        if !(0.0..=PI).contains(&inc) {
            return Err(OrbitError::InclinationOutOfRange { inclination_rad: inc });
        }
        let r_p = radius + h_p; // r_p = R + H_π
        let r_a = radius + h_a; // r_a = R + H_a
        let a = 0.5 * r_p + 0.5 * r_a; // a = (r_p + r_a)/2, halved first so that it cannot overflow
        let e = (r_a - r_p) / (r_a + r_p); // e = (r_a − r_p)/(r_a + r_p)  (1.31, corrected)
        check_eccentricity(e)?;
        let p = a * (1.0 - e) * (1.0 + e); // p = a(1 − e²)
        let n = libm::sqrt(mu / a) / a; // n = √(μ/a³), factored so that a³ cannot overflow
        if !(p > 0.0 && p.is_finite() && n > 0.0 && n.is_finite()) {
            return Err(OrbitError::EccentricityOutOfRange { eccentricity: e });
        }
        // t₀ at the ascending node: ν₀ = −ω → E₀ (1.37) → M₀ = E₀ − e sin E₀ (1.33).
        let nu0 = -omega;
        let m0 = mean_anomaly(eccentric_from_true(nu0, e), e);
        Ok(KeplerOrbit {
            elements,
            mu_m3_s2: mu,
            mean_radius_m: radius,
            perigee_radius_m: r_p,
            apogee_radius_m: r_a,
            semi_major_axis_m: a,
            eccentricity: e,
            semi_latus_rectum_m: p,
            mean_motion_rad_s: n,
            mean_anomaly_at_node_rad: m0,
            velocity_scale_m_s: libm::sqrt(mu / p),
        })
    }

    /// The elements the orbit was built from.
    pub fn elements(&self) -> &OrbitElements {
        &self.elements
    }

    /// Perigee radius r_p = R + H_π (m).
    pub fn perigee_radius_m(&self) -> f64 {
        self.perigee_radius_m
    }

    /// Apogee radius r_a = R + H_a (m).
    pub fn apogee_radius_m(&self) -> f64 {
        self.apogee_radius_m
    }

    /// Semi-major axis a (m).
    pub fn semi_major_axis_m(&self) -> f64 {
        self.semi_major_axis_m
    }

    /// Eccentricity e = (r_a − r_p)/(r_a + r_p).
    pub fn eccentricity(&self) -> f64 {
        self.eccentricity
    }

    /// Semi-latus rectum p = a(1 − e²) (m).
    pub fn semi_latus_rectum_m(&self) -> f64 {
        self.semi_latus_rectum_m
    }

    /// Mean motion n = √(μ/a³) (rad/s).
    pub fn mean_motion_rad_s(&self) -> f64 {
        self.mean_motion_rad_s
    }

    /// Orbital period T = 2π/n (s).
    pub fn period_s(&self) -> f64 {
        TAU / self.mean_motion_rad_s
    }

    /// Orbit radius r = p/(1 + e cos ν) (m) at true anomaly ν (rad)  (1.39, corrected).
    pub fn radius_at_true_anomaly_m(&self, true_anomaly_rad: f64) -> f64 {
        self.semi_latus_rectum_m / (1.0 + self.eccentricity * libm::cos(true_anomaly_rad))
    }

    /// True anomaly ν (rad, [0, 2π)) at `time_since_node_s` seconds after the ascending node.
    ///
    /// M = M₀ + n t (1.34), E from Kepler's equation (1.33), ν from (1.37). The f64 resolution of M degrades as
    /// ε · n t, i.e. about 1e-12 rad after 10⁴ revolutions.
    pub fn true_anomaly_at_time_since_node(&self, time_since_node_s: f64) -> Result<f64, OrbitError> {
        let t = finite(OrbitInput::TimeSinceNode, time_since_node_s)?;
        // Reduce M₀ + n t into [0, 2π) before solving, so that huge t never reach the solver as huge M.
        let m = wrap_two_pi(self.mean_anomaly_at_node_rad + self.mean_motion_rad_s * t);
        let ecc = eccentric_anomaly(m, self.eccentricity)?;
        Ok(wrap_two_pi(true_from_eccentric(ecc, self.eccentricity)))
    }

    /// Argument of latitude u = ω + ν (rad, [0, 2π)) at `time_since_node_s` seconds after the ascending node.
    pub fn arg_latitude_at_time_since_node(&self, time_since_node_s: f64) -> Result<f64, OrbitError> {
        let nu = self.true_anomaly_at_time_since_node(time_since_node_s)?;
        Ok(wrap_two_pi(self.elements.arg_perigee_rad + nu))
    }

    /// Time since the ascending node (s, [0, T)) at which the spacecraft reaches argument of latitude `u`.
    pub fn time_since_node_at_arg_latitude(&self, arg_latitude_rad: f64) -> Result<f64, OrbitError> {
        let u = finite(OrbitInput::ArgLatitude, arg_latitude_rad)?;
        let nu = u - self.elements.arg_perigee_rad; // ν = u − ω
        let m = mean_anomaly(eccentric_from_true(nu, self.eccentricity), self.eccentricity);
        let t = wrap_two_pi(m - self.mean_anomaly_at_node_rad) / self.mean_motion_rad_s;
        Ok(t)
    }

    /// The state at argument of latitude `u` (rad).
    pub fn state_at_arg_latitude(&self, arg_latitude_rad: f64) -> Result<OrbitState, OrbitError> {
        let u = finite(OrbitInput::ArgLatitude, arg_latitude_rad)?;
        Ok(self.state_at_true_anomaly_unchecked(u - self.elements.arg_perigee_rad))
    }

    /// The state at true anomaly `ν` (rad).
    pub fn state_at_true_anomaly(&self, true_anomaly_rad: f64) -> Result<OrbitState, OrbitError> {
        let nu = finite(OrbitInput::TrueAnomaly, true_anomaly_rad)?;
        Ok(self.state_at_true_anomaly_unchecked(nu))
    }

    /// The state `time_since_node_s` seconds after the ascending node.
    pub fn state_at_time_since_node(&self, time_since_node_s: f64) -> Result<OrbitState, OrbitError> {
        let nu = self.true_anomaly_at_time_since_node(time_since_node_s)?;
        Ok(self.state_at_true_anomaly_unchecked(nu))
    }

    /// The state at a finite true anomaly ν.
    ///
    /// Position and velocity come from the perifocal unit vectors P (toward perigee) and Q (90° ahead in the orbit
    /// plane), which use Ω, i, ω separately; B comes from (1.20) with u = ω + ν. The two routes agree (tested), so
    /// `radial_eq` equals row 1 of B.
    fn state_at_true_anomaly_unchecked(&self, nu: f64) -> OrbitState {
        let el = &self.elements;
        let e = self.eccentricity;
        let (so, co) = libm::sincos(el.raan_rad);
        let (si, ci) = libm::sincos(el.inclination_rad);
        let (sw, cw) = libm::sincos(el.arg_perigee_rad);
        let (sn, cn) = libm::sincos(nu);
        // P = R₃(−Ω) R₁(−i) R₃(−ω) x̂,  Q = R₃(−Ω) R₁(−i) R₃(−ω) ŷ
        let p_hat = Vector3::new(co * cw - so * sw * ci, so * cw + co * sw * ci, sw * si);
        let q_hat = Vector3::new(-co * sw - so * cw * ci, -so * sw + co * cw * ci, cw * si);
        let radial = p_hat * cn + q_hat * sn; // r̂ = cos ν P + sin ν Q
        let transversal = q_hat * cn - p_hat * sn; // n̂ = −sin ν P + cos ν Q = dr̂/dν
        let r = self.semi_latus_rectum_m / (1.0 + e * cn); // r = p/(1 + e cos ν)  (1.39, corrected)
                                                           // v = √(μ/p) (−sin ν P + (e + cos ν) Q)
        let velocity = (q_hat * (e + cn) - p_hat * sn) * self.velocity_scale_m_s;
        let u = wrap_two_pi(el.arg_perigee_rad + nu); // u = ω + ν
        OrbitState {
            position_m: radial * r,
            velocity_m_s: velocity,
            radius_m: r,
            altitude_m: r - self.mean_radius_m,
            radial_eq: radial,
            transversal_eq: transversal,
            b_matrix: frames::equatorial_to_orbital(el.raan_rad, el.inclination_rad, u),
            arg_latitude_rad: Some(u),
            true_anomaly_rad: Some(wrap_two_pi(nu)),
        }
    }

    /// μ of the planet the orbit was built for (m³/s²).
    pub fn mu_m3_s2(&self) -> f64 {
        self.mu_m3_s2
    }
}

impl crate::integrity::Visit for OrbitElements {
    fn visit<V: crate::integrity::Visitor>(&mut self, v: &mut V) {
        let OrbitElements {
            perigee_altitude_m,
            apogee_altitude_m,
            raan_rad,
            inclination_rad,
            arg_perigee_rad,
        } = self;
        for x in [
            perigee_altitude_m,
            apogee_altitude_m,
            raan_rad,
            inclination_rad,
            arg_perigee_rad,
        ] {
            v.f64(x);
        }
    }
}

impl crate::integrity::Visit for KeplerOrbit {
    fn visit<V: crate::integrity::Visitor>(&mut self, v: &mut V) {
        let KeplerOrbit {
            elements,
            mu_m3_s2,
            mean_radius_m,
            perigee_radius_m,
            apogee_radius_m,
            semi_major_axis_m,
            eccentricity,
            semi_latus_rectum_m,
            mean_motion_rad_s,
            mean_anomaly_at_node_rad,
            velocity_scale_m_s,
        } = self;
        crate::integrity::Visit::visit(elements, v);
        for x in [
            mu_m3_s2,
            mean_radius_m,
            perigee_radius_m,
            apogee_radius_m,
            semi_major_axis_m,
            eccentricity,
            semi_latus_rectum_m,
            mean_motion_rad_s,
            mean_anomaly_at_node_rad,
            velocity_scale_m_s,
        ] {
            v.f64(x);
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::planet::Planet;
    use proptest::prelude::*;
    use std::println;

    const ECCENTRICITIES: [f64; 12] = [0.0, 1e-12, 1e-6, 1e-3, 0.1, 0.3, 0.5, 0.7, 0.9, 0.95, 0.99, 0.999];

    /// Worst |E − E(M(E))| over a dense grid of E ∈ [−π, π] (step 1e-4 rad, plus the endpoints), and the most
    /// iterations used.
    fn round_trip_worst(e: f64) -> (f64, u32) {
        let steps = 62_832;
        let mut worst = 0.0f64;
        let mut most = 0;
        for k in 0..=steps {
            let ecc = -PI + TAU * f64::from(k) / f64::from(steps);
            let (back, it) = solve_kepler(mean_anomaly(ecc, e), e).unwrap();
            worst = worst.max((back - ecc).abs());
            most = most.max(it);
        }
        (worst, most)
    }

    #[test]
    fn round_trip_on_a_dense_grid() {
        for e in ECCENTRICITIES {
            let (worst, most) = round_trip_worst(e);
            println!("e = {e}: worst |ΔE| = {worst:e} rad, max iterations {most}");
            // The requirement: ≤ 1e-12 rad (measured: ≤ 2.1e-15 for e ≤ 0.99, 5.6e-15 at e = 0.999).
            assert!(worst <= 1e-12, "e = {e}: {worst:e}");
            // KEPLER_MAX_ITERATIONS is a guard, not a working limit (measured: ≤ 12 iterations).
            assert!(most <= 16, "e = {e}: {most} iterations");
        }
    }

    #[test]
    fn textbook_values() {
        // Meeus, Astronomical Algorithms (2nd ed.), example 30.a: e = 0.1, M = 5° → E = 5.554589°
        // (6 decimals printed, so the tolerance is 1e-6°).
        let ecc = eccentric_anomaly(5f64.to_radians(), 0.1).unwrap().to_degrees();
        assert!((ecc - 5.554_589).abs() < 1e-6, "{ecc}");
        // Curtis, Orbital Mechanics for Engineering Students, example 3.2: e = 0.37255, M = 3.6029 rad
        // → E = 3.4794 rad (4 decimals printed).
        let ecc = eccentric_anomaly(3.6029, 0.37255).unwrap();
        assert!((ecc - 3.4794).abs() < 1e-4, "{ecc}");
    }

    #[test]
    fn revolutions_and_symmetry() {
        // E keeps M's revolution: M + 2πk ↦ E + 2πk, and M ↦ −M gives −E.
        let e = 0.6;
        let base = eccentric_anomaly(1.0, e).unwrap();
        for k in [-3.0, -1.0, 1.0, 5.0] {
            let shifted = eccentric_anomaly(1.0 + TAU * k, e).unwrap();
            // Tolerance: M + 2πk carries an absolute rounding of ε·|2πk| ≈ 7e-15 for |k| = 5.
            assert!((shifted - (base + TAU * k)).abs() < 1e-13, "k = {k}");
        }
        assert_eq!(eccentric_anomaly(-1.0, e).unwrap(), -base);
        assert_eq!(eccentric_anomaly(0.0, e).unwrap(), 0.0);
        assert_eq!(eccentric_anomaly(PI, e).unwrap(), PI);
    }

    #[test]
    fn invalid_inputs_are_typed_errors() {
        assert_eq!(
            eccentric_anomaly(1.0, 1.0),
            Err(OrbitError::EccentricityOutOfRange { eccentricity: 1.0 })
        );
        assert!(matches!(
            eccentric_anomaly(1.0, -0.1),
            Err(OrbitError::EccentricityOutOfRange { .. })
        ));
        assert!(matches!(
            eccentric_anomaly(1.0, f64::NAN),
            Err(OrbitError::EccentricityOutOfRange { .. })
        ));
        assert!(matches!(
            eccentric_anomaly(f64::INFINITY, 0.1),
            Err(OrbitError::NonFinite {
                input: OrbitInput::MeanAnomaly,
                ..
            })
        ));
    }

    #[test]
    fn anomaly_conversions_match_the_half_angle_form() {
        // (1.37): tan(E/2) = √((1−e)/(1+e)) tan(ν/2), away from ν = ±π where tan blows up.
        for e in [0.0, 0.2, 0.9] {
            for k in -17..=17 {
                let nu = f64::from(k) * 10f64.to_radians();
                let ecc = eccentric_from_true(nu, e);
                let half = ((1.0 - e) / (1.0 + e)).sqrt() * (nu / 2.0).tan();
                // Tolerance: a few ulp of tan(E/2) ≤ tan(85°) ≈ 11.4.
                assert!(((ecc / 2.0).tan() - half).abs() < 1e-12, "e {e}, ν {nu}");
                assert!((true_from_eccentric(ecc, e) - nu).abs() < 1e-14);
            }
        }
        // Continuity through apoapsis and into the next revolution.
        let e = 0.5;
        assert!((true_from_eccentric(PI, e) - PI).abs() < 1e-15);
        assert!((true_from_eccentric(3.0 * PI, e) - 3.0 * PI).abs() < 1e-14);
    }

    proptest! {
        #[test]
        fn round_trip_near_the_apsides(e in prop_oneof![0.0f64..0.99, 0.98f64..0.999], ecc in prop_oneof![
            -1e-6f64..1e-6,
            (PI - 1e-6)..PI,
            -PI..(-PI + 1e-6),
            -PI..PI,
        ]) {
            let back = eccentric_anomaly(mean_anomaly(ecc, e), e).unwrap();
            // The requirement.
            prop_assert!((back - ecc).abs() <= 1e-12, "e {} E {} back {}", e, ecc, back);
        }

        #[test]
        fn residual_is_at_rounding_level(e in 0.0f64..0.999, m in -100.0f64..100.0) {
            let ecc = eccentric_anomaly(m, e).unwrap();
            // |E − e sin E − M| is bounded by the rounding of M and E (|M| ≤ 100 → ulp 1.4e-14) times a few.
            prop_assert!((mean_anomaly(ecc, e) - m).abs() <= 1e-13, "e {} M {}", e, m);
        }

        #[test]
        fn radial_unit_vector_is_row_1_of_b(
            hp in 150.0f64..2000.0,
            dh in 0.0f64..40_000.0,
            raan in -400.0f64..400.0,
            inc in 0.0f64..180.0,
            argp in -400.0f64..400.0,
            u in -720.0f64..720.0,
        ) {
            let orbit = KeplerOrbit::new(
                OrbitElements::from_km_deg(hp, hp + dh, raan, inc, argp),
                &Planet::Earth.constants(),
            ).unwrap();
            let s = orbit.state_at_arg_latitude(u.to_radians()).unwrap();
            let b = s.b_matrix;
            // Two routes (perifocal P, Q with ω and ν separately vs. (1.20) with u) agree to rounding (~1e-15).
            prop_assert!((s.radial_eq - b.row(1).transpose()).norm() < 1e-14);
            prop_assert!((s.transversal_eq - b.row(0).transpose()).norm() < 1e-14);
            prop_assert!((b * b.transpose() - nalgebra::Matrix3::identity()).norm() < 1e-14);
            // b = n × r is minus the angular momentum direction (SPEC §2).
            let h = s.position_m.cross(&s.velocity_m_s).normalize();
            prop_assert!((b.row(2).transpose() + h).norm() < 1e-12);
            prop_assert!(s.radius_m >= orbit.perigee_radius_m() * (1.0 - 1e-15));
            prop_assert!(s.radius_m <= orbit.apogee_radius_m() * (1.0 + 1e-15));
        }

        #[test]
        fn time_and_argument_of_latitude_round_trip(e_apogee in 400.0f64..30_000.0, argp in 0.0f64..360.0,
                                                    u in 0.0f64..360.0) {
            let orbit = KeplerOrbit::new(
                OrbitElements::from_km_deg(400.0, e_apogee, 10.0, 45.0, argp),
                &Planet::Earth.constants(),
            ).unwrap();
            let t = orbit.time_since_node_at_arg_latitude(u.to_radians()).unwrap();
            prop_assert!((0.0..orbit.period_s()).contains(&t));
            let back = orbit.arg_latitude_at_time_since_node(t).unwrap();
            let d = crate::frames::wrap_pi(back - u.to_radians());
            // Tolerance: t ≈ 1e4 s carries ~1e-12 s rounding; dν/dt ≤ n(1+e)²/(1−e²)^1.5 magnifies it to ≪ 1e-11.
            prop_assert!(d.abs() < 1e-11, "{}", d);
        }
    }

    fn case_2() -> KeplerOrbit {
        // SPEC §7 case 2: H_π = 400 km, H_a = 600 km, Ω = 40°, i = 50°, ω = 60°.
        KeplerOrbit::new(
            OrbitElements::from_km_deg(400.0, 600.0, 40.0, 50.0, 60.0),
            &Planet::Earth.constants(),
        )
        .unwrap()
    }

    #[test]
    fn case_2_shape_and_radii() {
        let orbit = case_2();
        // r_p = 6371 + 400, r_a = 6371 + 600, e = 200/13742 (Table 4.2 mean radius).
        assert_eq!(orbit.perigee_radius_m(), 6_771e3);
        assert_eq!(orbit.apogee_radius_m(), 6_971e3);
        assert!((orbit.eccentricity() - 200.0 / 13_742.0).abs() < 1e-17);
        for u_deg in [81.0f64, 147.0, 218.0] {
            let s = orbit.state_at_arg_latitude(u_deg.to_radians()).unwrap();
            let nu = (u_deg - 60.0).to_radians();
            // Independent form of the radius: r = a(1 − e cos E) with E from (1.37).
            let e = orbit.eccentricity();
            let ecc = eccentric_from_true(nu, e);
            let r_e = orbit.semi_major_axis_m() * (1.0 - e * ecc.cos());
            // Tolerance: 1 µm on 7e6 m, a few ulp.
            assert!((s.radius_m - r_e).abs() < 1e-6, "u = {u_deg}: {} vs {r_e}", s.radius_m);
            assert!((400e3..=600e3).contains(&s.altitude_m), "u = {u_deg}: {}", s.altitude_m);
            assert!((s.arg_latitude_rad.unwrap() - u_deg.to_radians()).abs() < 1e-15);
            assert!((s.true_anomaly_rad.unwrap() - nu).abs() < 1e-15);
        }
        // ν = 21°, 87°, 158°: the radius grows monotonically from perigee toward apogee.
        let r: [f64; 3] =
            [81.0f64, 147.0, 218.0].map(|u| orbit.state_at_arg_latitude(u.to_radians()).unwrap().radius_m);
        assert!(r[0] < r[1] && r[1] < r[2], "{r:?}");
        // Plausible values: 6777.46, 6864.32, 6963.51 km, evaluated independently in Python from p/(1 + e cos ν)
        // and rounded to 10 m, hence the 10 m tolerance.
        for (got, want) in r.iter().zip([6_777.46e3, 6_864.32e3, 6_963.51e3]) {
            assert!((got - want).abs() < 10.0, "{got} vs {want}");
        }
    }

    #[test]
    fn printed_eccentricity_1_31_would_put_case_2_below_the_surface() {
        // The printed (1.31): e = (H_a − H_π)/(H_a + H_π) = 200/1000 = 0.2.
        let (h_p, h_a, radius) = (400e3, 600e3, Planet::Earth.constants().mean_radius_m);
        let e_printed = (h_a - h_p) / (h_a + h_p);
        assert_eq!(e_printed, 0.2);
        let a = radius + 0.5 * (h_p + h_a); // a = (r_p + r_a)/2 = 6871 km
        let perigee_printed = a * (1.0 - e_printed);
        // 6871 × 0.8 = 5496.8 km: 874 km below the 6371 km surface.
        assert!(perigee_printed < radius, "{perigee_printed}");
        assert!((radius - perigee_printed - 874.2e3).abs() < 1.0);
        // The corrected form reproduces the given perigee exactly.
        let orbit = case_2();
        assert!((orbit.semi_major_axis_m() * (1.0 - orbit.eccentricity()) - (radius + h_p)).abs() < 1e-8);
    }

    #[test]
    fn radius_uses_cos_nu_1_39() {
        // Case 3: H_π = 350, H_a = 850 km, ω = 90°, so u = 90° is perigee and u = 270° apogee (SPEC §7).
        let orbit = KeplerOrbit::new(
            OrbitElements::from_km_deg(350.0, 850.0, 0.0, 70.0, 90.0),
            &Planet::Earth.constants(),
        )
        .unwrap();
        let at = |u: f64| orbit.state_at_arg_latitude(u.to_radians()).unwrap();
        // Tolerance: rounding of p/(1 ± e), < 1e-8 m.
        assert!((at(90.0).altitude_m - 350e3).abs() < 1e-8);
        assert!((at(270.0).altitude_m - 850e3).abs() < 1e-8);
        // The printed sin ν would give r = p ≈ 6962 km (591 km altitude) at perigee instead of 6721 km; with
        // cos ν, r = p holds at ν = 90° (u = 180°) instead.
        let p = orbit.semi_latus_rectum_m();
        assert!((at(90.0).radius_m - p).abs() > 200e3);
        assert!((at(180.0).radius_m - p).abs() < 1e-8);
    }

    #[test]
    fn circular_case_1() {
        // Case 1: circular, H = 500 km, Ω = 30°, i = 20°.
        let orbit = KeplerOrbit::new(
            OrbitElements::circular(500e3, 30f64.to_radians(), 20f64.to_radians()),
            &Planet::Earth.constants(),
        )
        .unwrap();
        assert_eq!(orbit.eccentricity(), 0.0);
        let s = orbit.state_at_arg_latitude(0.0).unwrap();
        assert_eq!(s.radius_m, 6_871e3);
        assert_eq!(s.altitude_m, 500e3);
        // At u = 0 the spacecraft is at the ascending node: r̂ = (cos Ω, sin Ω, 0).
        let expect = Vector3::new(30f64.to_radians().cos(), 30f64.to_radians().sin(), 0.0);
        assert!((s.radial_eq - expect).norm() < 1e-15);
        // Kepler's third law T = 2π√(a³/μ), written out directly: 5668.14 s for a = 6871 km. Tolerance: the
        // factored n = √(μ/a)/a differs from √(μ/a³) by rounding only (~1e-15 relative).
        let a: f64 = 6_871e3;
        let t = TAU * (a * a * a / Planet::Earth.constants().mu_m3_s2).sqrt();
        assert!((orbit.period_s() - t).abs() < 1e-9 * t, "{}", orbit.period_s());
        assert!((orbit.period_s() - 5_668.14).abs() < 0.01);
    }

    #[test]
    fn velocity_from_finite_differences() {
        let orbit = KeplerOrbit::new(
            OrbitElements::from_km_deg(350.0, 5_000.0, 25.0, 63.0, 200.0),
            &Planet::Earth.constants(),
        )
        .unwrap();
        let h = 0.5;
        for k in 0..40 {
            let t = orbit.period_s() * f64::from(k) / 40.0 + 17.0;
            let s = orbit.state_at_time_since_node(t).unwrap();
            let fwd = orbit.state_at_time_since_node(t + h).unwrap().position_m;
            let back = orbit.state_at_time_since_node(t - h).unwrap().position_m;
            let v_fd = (fwd - back) / (2.0 * h);
            // Central differences: error h²/6 |d³r/dt³| ≲ 0.04 · n³ a ≈ 1e-3 m/s on ~7 km/s; 1e-6 relative.
            assert!((v_fd - s.velocity_m_s).norm() < 1e-6 * s.velocity_m_s.norm(), "t = {t}");
            // n̂ ⊥ r̂, in the orbit plane, and the motion has a positive n̂ component.
            let plane_normal = s.position_m.cross(&s.velocity_m_s).normalize();
            assert!(s.transversal_eq.dot(&s.radial_eq).abs() < 1e-15);
            assert!(s.transversal_eq.dot(&plane_normal).abs() < 1e-12);
            assert!(v_fd.dot(&s.transversal_eq) > 0.0);
            // The velocity is tilted from n̂ toward r̂ by the flight-path angle tan γ = e sin ν/(1 + e cos ν).
            let nu = s.true_anomaly_rad.unwrap();
            let e = orbit.eccentricity();
            let gamma = (e * nu.sin()).atan2(1.0 + e * nu.cos());
            let tilt = v_fd.dot(&s.radial_eq).atan2(v_fd.dot(&s.transversal_eq));
            // Tolerance: the 1e-6 relative velocity error above, as an angle.
            assert!((tilt - gamma).abs() < 2e-6, "t = {t}: {tilt} vs {gamma}");
        }
        // At t = 0 the spacecraft crosses the equator northward (the ascending node).
        let s0 = orbit.state_at_time_since_node(0.0).unwrap();
        assert!(s0.position_m.z.abs() < 1e-6 && s0.velocity_m_s.z > 0.0);
        assert!(s0.arg_latitude_rad.unwrap() < 1e-12 || s0.arg_latitude_rad.unwrap() > TAU - 1e-12);
        // One period later the state repeats (to the rounding of n·T ≈ 2π).
        let s1 = orbit.state_at_time_since_node(orbit.period_s()).unwrap();
        assert!((s1.position_m - s0.position_m).norm() < 1e-6);
    }

    #[test]
    fn orbit_input_errors() {
        let earth = Planet::Earth.constants();
        let make =
            |hp: f64, ha: f64, inc: f64| KeplerOrbit::new(OrbitElements::from_km_deg(hp, ha, 0.0, inc, 0.0), &earth);
        assert_eq!(
            make(-1.0, 600.0, 50.0),
            Err(OrbitError::PerigeeBelowSurface {
                perigee_altitude_m: -1e3,
                mean_radius_m: 6_371e3
            })
        );
        assert!(matches!(
            make(0.0, 600.0, 50.0),
            Err(OrbitError::PerigeeBelowSurface { .. })
        ));
        assert_eq!(
            make(600.0, 400.0, 50.0),
            Err(OrbitError::ApogeeBelowPerigee {
                apogee_altitude_m: 400e3,
                perigee_altitude_m: 600e3
            })
        );
        assert!(matches!(
            make(400.0, 600.0, 181.0),
            Err(OrbitError::InclinationOutOfRange { .. })
        ));
        assert!(matches!(
            make(400.0, 600.0, -1.0),
            Err(OrbitError::InclinationOutOfRange { .. })
        ));
        assert!(matches!(
            make(f64::NAN, 600.0, 50.0),
            Err(OrbitError::NonFinite {
                input: OrbitInput::PerigeeAltitude,
                ..
            })
        ));
        assert!(matches!(
            make(400.0, f64::INFINITY, 50.0),
            Err(OrbitError::NonFinite {
                input: OrbitInput::ApogeeAltitude,
                ..
            })
        ));
        // An apogee so far out that e rounds to 1.
        assert!(matches!(
            make(400.0, 1e305, 50.0),
            Err(OrbitError::EccentricityOutOfRange { .. })
        ));
        let mut bad = earth;
        bad.mu_m3_s2 = 0.0;
        assert!(matches!(
            KeplerOrbit::new(OrbitElements::from_km_deg(400.0, 600.0, 0.0, 0.0, 0.0), &bad),
            Err(OrbitError::InvalidPlanet { .. })
        ));
        let orbit = case_2();
        assert!(matches!(
            orbit.state_at_arg_latitude(f64::NAN),
            Err(OrbitError::NonFinite {
                input: OrbitInput::ArgLatitude,
                ..
            })
        ));
        assert!(matches!(
            orbit.state_at_time_since_node(f64::INFINITY),
            Err(OrbitError::NonFinite {
                input: OrbitInput::TimeSinceNode,
                ..
            })
        ));
        // Display carries the values.
        use std::string::ToString;
        let msg = make(-1.0, 600.0, 50.0).unwrap_err().to_string();
        assert!(msg.contains("-1000") && msg.contains("6371000"), "{msg}");
    }

    #[test]
    fn absurd_times_give_finite_states() {
        // Meaningless but finite: no NaN leaks out for any finite time.
        let orbit = case_2();
        for t in [1e9, -1e9, 1e200, -1e300, f64::MAX] {
            let s = orbit.state_at_time_since_node(t).unwrap();
            let u = s.arg_latitude_rad.unwrap();
            assert!((0.0..TAU).contains(&u), "t {t}: u {u}");
            assert!(
                s.radius_m.is_finite() && s.b_matrix.iter().all(|x| x.is_finite()),
                "t {t}"
            );
        }
    }

    #[test]
    fn every_planet_builds_a_low_orbit() {
        for p in Planet::ALL {
            let orbit = KeplerOrbit::new(
                OrbitElements::from_km_deg(300.0, 800.0, 0.0, 45.0, 30.0),
                &p.constants(),
            )
            .unwrap();
            let s = orbit.state_at_time_since_node(1_000.0).unwrap();
            assert!((300e3..=800e3).contains(&s.altitude_m), "{p:?}");
        }
    }
}
