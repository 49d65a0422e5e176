//! Planet constants (the dissertation's Table 4.2) and the solar flux at the planet (1.41).
//!
//! Sources, cited per field below:
//! * **\[T4.2\]** the dissertation's Table 4.2 (mean distance L, mean radius R, reflecting radius R̄, albedo A_α,
//!   IR model type).
//! * **\[IAU15\]** IAU 2015 Resolution B3 / IERS Conventions 2010, Table 1.1: GM of the Earth (3.986004418e14 m³/s²).
//! * **\[DE440\]** Park et al. (2021), "The JPL Planetary and Lunar Ephemerides DE440 and DE441", AJ 161:105,
//!   Table 8: GM of the Moon, Venus, Mars (system), Mercury.
//! * **\[Sim94\]** Simon et al. (1994), "Numerical expressions for precession formulae and mean elements for the
//!   Moon and the planets", A&A 282, 663: J2000 mean orbital eccentricity and longitude of perihelion ϖ.
//! * **\[IAU18\]** Archinal et al. (2018), "Report of the IAU Working Group on Cartographic Coordinates and
//!   Rotational Elements: 2015", Celest. Mech. Dyn. Astr. 130:22: obliquity of each body's equator to its orbit.
//!
//! The Moon is treated as the dissertation does: a "planet" on the Earth's heliocentric orbit (L = 1 AU), with the
//! obliquity of its equator to the ecliptic (1.543°, Cassini's laws).

use core::fmt;
use core::str::FromStr;

/// Which planet-IR model (1.80–1.82) a planet uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IrModel {
    /// Type 1 (Earth, Venus): uniformly emitting sphere, q_e = (1 − A_α)/4 · S · φ₁ (1.80).
    Uniform,
    /// Type 2 (Moon, Mercury): emission follows local insolation, q_e = (1 − A_α) · S · φ₂ (1.81).
    Insolation,
    /// Type 3 (Mars): a night-side floor plus an insolation-following part, q_e = C₁ φ₁ + C₂ φ₂ (1.82).
    Mixed,
}

/// The planets of the dissertation's Table 4.2.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Planet {
    /// Earth.
    Earth,
    /// The Moon.
    Moon,
    /// Venus.
    Venus,
    /// Mars.
    Mars,
    /// Mercury.
    Mercury,
}

/// Physical constants of one planet. Lengths in metres, angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanetConstants {
    /// Gravitational parameter μ = GM (m³/s²). \[IAU15\]/\[DE440\]
    pub mu_m3_s2: f64,
    /// Mean radius R (m), used for orbit altitudes. \[T4.2\]
    pub mean_radius_m: f64,
    /// Radius R̄ of the effectively reflecting surface (m), used in θ₀ and b₀. \[T4.2\]
    pub reflecting_radius_m: f64,
    /// Spherical (Bond) albedo A_α used by default (dimensionless). \[T4.2\]; Earth: the lower end of its range.
    pub albedo: f64,
    /// Mean Sun–planet distance L (AU). \[T4.2\]
    pub mean_distance_au: f64,
    /// Eccentricity of the planet's heliocentric orbit. \[Sim94\]
    pub orbit_eccentricity: f64,
    /// Longitude of perihelion ϖ, measured in the ecliptic from the vernal equinox (rad). \[Sim94\]
    pub longitude_of_perihelion_rad: f64,
    /// Obliquity ε_pl of the planet's equator to its orbit plane (rad). \[IAU18\]
    pub obliquity_rad: f64,
    /// The planet-IR model type (1.80–1.82). \[T4.2\]
    pub ir_model: IrModel,
}

const DEG: f64 = core::f64::consts::PI / 180.0;

impl Planet {
    /// All planets, in table order.
    pub const ALL: [Planet; 5] = [
        Planet::Earth,
        Planet::Moon,
        Planet::Venus,
        Planet::Mars,
        Planet::Mercury,
    ];

    /// The lower-case name used in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Planet::Earth => "earth",
            Planet::Moon => "moon",
            Planet::Venus => "venus",
            Planet::Mars => "mars",
            Planet::Mercury => "mercury",
        }
    }

    /// The planet's constants.
    pub fn constants(self) -> PlanetConstants {
        match self {
            Planet::Earth => PlanetConstants {
                mu_m3_s2: 3.986_004_418e14,
                mean_radius_m: 6_371e3,
                reflecting_radius_m: 6_377e3,
                albedo: 0.35,
                mean_distance_au: 1.0,
                orbit_eccentricity: 0.016_709,
                longitude_of_perihelion_rad: 102.937_35 * DEG,
                obliquity_rad: 23.439_28 * DEG,
                ir_model: IrModel::Uniform,
            },
            Planet::Moon => PlanetConstants {
                mu_m3_s2: 4.902_800_118e12,
                mean_radius_m: 1_736e3,
                reflecting_radius_m: 1_736e3,
                albedo: 0.073,
                mean_distance_au: 1.0,
                orbit_eccentricity: 0.016_709,
                longitude_of_perihelion_rad: 102.937_35 * DEG,
                obliquity_rad: 1.543 * DEG,
                ir_model: IrModel::Insolation,
            },
            Planet::Venus => PlanetConstants {
                mu_m3_s2: 3.248_585_92e14,
                mean_radius_m: 6_051e3,
                reflecting_radius_m: 6_120e3,
                albedo: 0.77,
                mean_distance_au: 0.72,
                orbit_eccentricity: 0.006_773,
                longitude_of_perihelion_rad: 131.563_71 * DEG,
                // Venus rotates retrograde (obliquity 177.36°); its IAU north pole is the one on the ecliptic
                // north side, which gives the equivalent 2.64° tilt with a retrograde spin.
                obliquity_rad: 2.64 * DEG,
                ir_model: IrModel::Uniform,
            },
            Planet::Mars => PlanetConstants {
                mu_m3_s2: 4.282_837_362e13,
                mean_radius_m: 3_400e3,
                reflecting_radius_m: 3_400e3,
                albedo: 0.2,
                mean_distance_au: 1.52,
                orbit_eccentricity: 0.093_401,
                longitude_of_perihelion_rad: 336.060_23 * DEG,
                obliquity_rad: 25.19 * DEG,
                ir_model: IrModel::Mixed,
            },
            Planet::Mercury => PlanetConstants {
                mu_m3_s2: 2.203_186_855e13,
                mean_radius_m: 2_430e3,
                reflecting_radius_m: 2_430e3,
                albedo: 0.07,
                mean_distance_au: 0.38,
                orbit_eccentricity: 0.205_632,
                longitude_of_perihelion_rad: 77.457_80 * DEG,
                obliquity_rad: 0.034 * DEG,
                ir_model: IrModel::Insolation,
            },
        }
    }
}

/// The solar constant S₀ at 1 AU (W/m²) used by the dissertation (after (1.41)). Used by default for the replay.
pub const SOLAR_CONSTANT_DISSERTATION_W_M2: f64 = 1398.0;

/// The modern total solar irradiance at 1 AU (W/m²): IAU 2015 Resolution B3 nominal value 1361 W/m².
pub const SOLAR_CONSTANT_IAU2015_W_M2: f64 = 1361.0;

/// Solar flux at distance `distance_au` from the Sun, S = S₀ / L² (1.41).
///
/// Returns `None` for a non-positive or non-finite distance or a negative or non-finite S₀.
pub fn solar_flux_w_m2(solar_constant_w_m2: f64, distance_au: f64) -> Option<f64> {
    if !(distance_au.is_finite() && distance_au > 0.0 && solar_constant_w_m2.is_finite() && solar_constant_w_m2 >= 0.0)
    {
        return None;
    }
    Some(solar_constant_w_m2 / (distance_au * distance_au))
}

/// A planet name that is not in Table 4.2.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnknownPlanet<'a> {
    /// The name as given.
    pub name: &'a str,
}

impl fmt::Display for UnknownPlanet<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown planet \"{}\" (expected earth, moon, venus, mars or mercury)",
            self.name
        )
    }
}

impl Planet {
    /// Parses a planet name, case-insensitively.
    pub fn parse(name: &str) -> Result<Planet, UnknownPlanet<'_>> {
        Planet::ALL
            .iter()
            .copied()
            .find(|p| p.name().eq_ignore_ascii_case(name.trim()))
            .ok_or(UnknownPlanet { name })
    }
}

/// `FromStr` for configuration parsers; the error is the owned-free marker [`UnknownPlanetName`].
impl FromStr for Planet {
    type Err = UnknownPlanetName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Planet::parse(s).map_err(|_| UnknownPlanetName)
    }
}

/// The error of [`Planet::from_str`]; use [`Planet::parse`] to keep the offending name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnknownPlanetName;

impl fmt::Display for UnknownPlanetName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("unknown planet (expected earth, moon, venus, mars or mercury)")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_names() {
        assert_eq!(Planet::parse("Earth"), Ok(Planet::Earth));
        assert_eq!(Planet::parse(" mars "), Ok(Planet::Mars));
        assert_eq!(Planet::parse("pluto"), Err(UnknownPlanet { name: "pluto" }));
        assert!("jupiter".parse::<Planet>().is_err());
    }

    #[test]
    fn table_4_2_values() {
        let e = Planet::Earth.constants();
        assert_eq!(e.mean_radius_m, 6_371e3);
        assert_eq!(e.reflecting_radius_m, 6_377e3);
        assert_eq!(Planet::Venus.constants().reflecting_radius_m, 6_120e3);
        assert_eq!(Planet::Mars.constants().ir_model, IrModel::Mixed);
        assert_eq!(Planet::Moon.constants().ir_model, IrModel::Insolation);
        for p in Planet::ALL {
            let c = p.constants();
            assert!(c.reflecting_radius_m >= c.mean_radius_m);
            assert!((0.0..1.0).contains(&c.albedo));
            assert!((0.0..1.0).contains(&c.orbit_eccentricity));
        }
    }

    #[test]
    fn solar_flux_scales_inverse_square() {
        // Table 4.2 gives Venus 2660–2730 W/m² and Mars 500–740 W/m²; S₀/L² with S₀ = 1398 lands in range.
        let venus = solar_flux_w_m2(SOLAR_CONSTANT_DISSERTATION_W_M2, 0.72).unwrap();
        assert!((2660.0..=2730.0).contains(&venus), "{venus}");
        let mars = solar_flux_w_m2(SOLAR_CONSTANT_DISSERTATION_W_M2, 1.52).unwrap();
        assert!((500.0..=740.0).contains(&mars), "{mars}");
        assert_eq!(solar_flux_w_m2(1398.0, 0.0), None);
        assert_eq!(solar_flux_w_m2(f64::NAN, 1.0), None);
    }
}
