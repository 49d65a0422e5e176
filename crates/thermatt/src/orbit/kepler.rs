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

/// The iteration bound of [`eccentric_anomaly`]. Safeguarded Newton from the starter below needs at most
/// about 6 iterations for any M and e ≤ 0.999 (see the tests); the bound only guards against a logic error.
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
/// E − x = e sin E ∈ [0, e]) and f(E) = E − e sin E − x is increasing (f′ = 1 − e cos E ≥ 1 − e > 0). Newton's
/// method starts from Danby's E₀ = x + 0.85 e; any step that would leave the shrinking bracket is replaced by
/// bisection, so the iteration always converges. It stops when the step falls below the rounding floor of f,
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
    // Danby's starter E₀ = M + 0.85 e, clamped into the bracket.
    let mut ecc = (x + 0.85 * e).clamp(lo, hi);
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
        let next = if newton > lo && newton < hi {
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
