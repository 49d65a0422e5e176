//! The scenario TOML format (see the README's "Scenario files" section).
//!
//! A scenario describes one epoch: the planet, the orbit (Keplerian elements or a TLE), the Sun (the
//! dissertation's days since the vernal equinox, or a UTC date), and optionally the attitude, the sensors and a
//! measurement. Parsing is strict: unknown keys are errors, so that a typo never silently falls back to a default.

use serde::Deserialize;
use std::path::Path;

/// A whole scenario file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Planet name (`earth`, `moon`, `venus`, `mars`, `mercury`); default `earth`.
    pub planet: Option<String>,
    /// Solar constant S₀ at 1 AU (W/m²); default 1398 W/m² (the dissertation's value).
    pub solar_constant_w_m2: Option<f64>,
    /// The orbit.
    pub orbit: OrbitSpec,
    /// The Sun model and epoch.
    pub sun: SunSpec,
    /// The attitude (true attitude for simulations).
    pub attitude: Option<AttitudeSpec>,
    /// A sensor preset, e.g. `"cubesat-6"`.
    pub sensors: Option<String>,
    /// Explicit sensors, in order.
    #[serde(default)]
    pub sensor: Vec<SensorSpec>,
    /// Measured absorbed fluxes.
    pub measurement: Option<MeasurementSpec>,
    /// Expected results of a reference case (used by tests; ignored by commands).
    pub expected: Option<toml::Table>,
}

/// The `[orbit]` table.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrbitSpec {
    /// Perigee altitude H_π (km above the mean radius).
    pub perigee_altitude_km: Option<f64>,
    /// Apogee altitude H_a (km above the mean radius).
    pub apogee_altitude_km: Option<f64>,
    /// Right ascension of the ascending node Ω (deg).
    pub raan_deg: Option<f64>,
    /// Inclination i (deg).
    pub inclination_deg: Option<f64>,
    /// Argument of perigee ω (deg); may be omitted for a circular orbit.
    pub arg_perigee_deg: Option<f64>,
    /// Argument of latitude u (deg).
    pub arg_latitude_deg: Option<f64>,
    /// Time since the ascending node (s), instead of `arg_latitude_deg`.
    pub seconds_since_ascending_node: Option<f64>,
    /// Two-line element set, instead of the elements above (needs `[sun] utc`).
    pub tle: Option<[String; 2]>,
}

/// The `[sun]` table.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SunSpec {
    /// Days since the vernal equinox Δt (the dissertation's model).
    pub days_since_vernal_equinox: Option<f64>,
    /// A UTC epoch, ISO 8601 (the dated almanac model).
    pub utc: Option<String>,
}

/// The `[attitude]` table.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AttitudeSpec {
    /// Pitch ϑ (deg).
    pub pitch_deg: f64,
    /// Yaw ψ (deg).
    pub yaw_deg: f64,
    /// Roll γ (deg).
    pub roll_deg: f64,
}

/// One `[[sensor]]` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// A label, e.g. `"+X"`.
    pub name: Option<String>,
    /// Direction angles (α_N, β_N, γ_N) of the normal in the body frame (deg) (1.13).
    pub direction_angles_deg: Option<[f64; 3]>,
    /// The normal as a body-frame vector (need not be unit), instead of direction angles.
    pub normal: Option<[f64; 3]>,
    /// Solar absorptivity A_S.
    pub absorptivity: f64,
    /// IR emissivity ε.
    pub emissivity: f64,
}

/// The `[measurement]` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementSpec {
    /// Measured absorbed flux per sensor (W/m²), in sensor order.
    pub absorbed_flux_w_m2: Vec<f64>,
}

/// Errors reading a scenario.
#[derive(Debug)]
pub enum ScenarioError {
    /// The file could not be read.
    Io {
        /// The path.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// The TOML is malformed or has unknown or mistyped keys.
    Parse {
        /// The path.
        path: String,
        /// The parser's message (with line and column).
        message: String,
    },
    /// The scenario is well-formed TOML but inconsistent.
    Invalid {
        /// What is wrong, naming the key and value.
        message: String,
    },
}

impl std::fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ScenarioError::Io { path, source } => write!(f, "cannot read {path}: {source}"),
            ScenarioError::Parse { path, message } => write!(f, "{path}: {message}"),
            ScenarioError::Invalid { message } => f.write_str(message),
        }
    }
}

impl std::error::Error for ScenarioError {}

impl Scenario {
    /// Reads and parses a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::parse(&text).map_err(|e| match e {
            ScenarioError::Parse { message, .. } => ScenarioError::Parse {
                path: path.display().to_string(),
                message,
            },
            other => other,
        })
    }

    /// Parses scenario text.
    pub fn parse(text: &str) -> Result<Self, ScenarioError> {
        toml::from_str(text).map_err(|e| ScenarioError::Parse {
            path: "<scenario>".into(),
            message: e.to_string(),
        })
    }
}

/// The epoch of a scenario, resolved into core types.
#[derive(Debug, Clone, Copy)]
pub struct ResolvedEpoch {
    /// The planet.
    pub planet: thermatt::planet::Planet,
    /// The orbit state at the epoch.
    pub orbit: thermatt::orbit::OrbitState,
    /// The Sun geometry at the epoch.
    pub sun: thermatt::sun::SunGeometry,
    /// The joined epoch geometry.
    pub geometry: thermatt::epoch::EpochGeometry,
    /// The UTC epoch, when the scenario gives one.
    pub utc: Option<thermatt::time::UtcEpoch>,
}

fn invalid(message: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        message: message.into(),
    }
}

fn required(value: Option<f64>, key: &str) -> Result<f64, ScenarioError> {
    value.ok_or_else(|| invalid(format!("[orbit] {key} is required for Keplerian elements")))
}

impl Scenario {
    /// The planet (default Earth).
    pub fn planet(&self) -> Result<thermatt::planet::Planet, ScenarioError> {
        match &self.planet {
            None => Ok(thermatt::planet::Planet::Earth),
            Some(name) => thermatt::planet::Planet::parse(name).map_err(|e| invalid(e.to_string())),
        }
    }

    /// The solar constant S₀ (W/m²), default 1398 W/m².
    pub fn solar_constant_w_m2(&self) -> Result<f64, ScenarioError> {
        let s0 = self
            .solar_constant_w_m2
            .unwrap_or(thermatt::planet::SOLAR_CONSTANT_DISSERTATION_W_M2);
        if !(s0.is_finite() && s0 > 0.0) {
            return Err(invalid(format!(
                "solar_constant_w_m2 = {s0} must be positive and finite"
            )));
        }
        Ok(s0)
    }

    /// Resolves the orbit, the Sun and the epoch geometry.
    ///
    /// The dissertation's Sun model (`days_since_vernal_equinox`) uses the mean distance for S = S₀/L² (1.41); a
    /// UTC date uses the instantaneous Sun–Earth distance.
    pub fn resolve_epoch(&self) -> Result<ResolvedEpoch, ScenarioError> {
        use thermatt::orbit::{KeplerOrbit, OrbitElements, TleOrbit};
        use thermatt::sun::{FluxDistance, SunModel};
        let planet = self.planet()?;
        let constants = planet.constants();
        let utc = match &self.sun.utc {
            Some(text) => Some(
                thermatt::time::UtcEpoch::parse_iso8601(text)
                    .map_err(|e| invalid(format!("[sun] utc = \"{text}\": {e}")))?,
            ),
            None => None,
        };
        let (sun_model, flux_distance) = match (self.sun.days_since_vernal_equinox, utc) {
            (Some(_), Some(_)) => {
                return Err(invalid("[sun] give either days_since_vernal_equinox or utc, not both"));
            }
            (Some(dt), None) => (
                SunModel::Equinox {
                    days_since_vernal_equinox: dt,
                },
                FluxDistance::Mean,
            ),
            (None, Some(epoch)) => (
                SunModel::Dated {
                    jd_tt: epoch.julian_date_tt(),
                },
                FluxDistance::Instantaneous,
            ),
            (None, None) => return Err(invalid("[sun] needs days_since_vernal_equinox or utc")),
        };
        let sun = sun_model.geometry(planet).map_err(|e| invalid(format!("[sun]: {e}")))?;

        let o = &self.orbit;
        let orbit = if let Some([line1, line2]) = &o.tle {
            let keplerian = [
                o.perigee_altitude_km,
                o.apogee_altitude_km,
                o.raan_deg,
                o.inclination_deg,
            ];
            if keplerian.iter().any(Option::is_some) || o.arg_latitude_deg.is_some() {
                return Err(invalid("[orbit] give either tle or Keplerian elements, not both"));
            }
            let Some(epoch) = utc else {
                return Err(invalid("[orbit] tle needs [sun] utc = \"...\" to fix the epoch"));
            };
            let tle = TleOrbit::from_lines_for_planet(line1.as_bytes(), line2.as_bytes(), planet)
                .map_err(|e| invalid(format!("[orbit] tle: {e}")))?;
            tle.state_at(&epoch)
                .map_err(|e| invalid(format!("[orbit] tle at {epoch}: {e}")))?
        } else {
            let hp = required(o.perigee_altitude_km, "perigee_altitude_km")?;
            let ha = required(o.apogee_altitude_km, "apogee_altitude_km")?;
            let raan = required(o.raan_deg, "raan_deg")?;
            let inc = required(o.inclination_deg, "inclination_deg")?;
            let argp = if hp == ha {
                o.arg_perigee_deg.unwrap_or(0.0)
            } else {
                required(o.arg_perigee_deg, "arg_perigee_deg")?
            };
            let kepler = KeplerOrbit::new(OrbitElements::from_km_deg(hp, ha, raan, inc, argp), &constants)
                .map_err(|e| invalid(format!("[orbit]: {e}")))?;
            match (o.arg_latitude_deg, o.seconds_since_ascending_node) {
                (Some(u), None) => kepler.state_at_arg_latitude(u.to_radians()),
                (None, Some(t)) => kepler.state_at_time_since_node(t),
                (Some(_), Some(_)) => {
                    return Err(invalid(
                        "[orbit] give either arg_latitude_deg or seconds_since_ascending_node",
                    ))
                }
                (None, None) => {
                    return Err(invalid(
                        "[orbit] needs arg_latitude_deg or seconds_since_ascending_node",
                    ))
                }
            }
            .map_err(|e| invalid(format!("[orbit]: {e}")))?
        };
        let geometry =
            thermatt::epoch::EpochGeometry::new(planet, &orbit, &sun, self.solar_constant_w_m2()?, flux_distance)
                .map_err(|e| invalid(e.to_string()))?;
        Ok(ResolvedEpoch {
            planet,
            orbit,
            sun,
            geometry,
            utc,
        })
    }
}

/// A named sensor with its plate model.
#[derive(Debug, Clone)]
pub struct NamedPlate<T> {
    /// The sensor's label.
    pub name: String,
    /// The plate.
    pub plate: thermatt::flux::Plate<T>,
}

impl Scenario {
    /// The sensors: the preset (`sensors = "cubesat-6"`) followed by any `[[sensor]]` tables, in order.
    pub fn plates<T: thermatt::nalgebra::RealField + Copy>(&self) -> Result<Vec<NamedPlate<T>>, ScenarioError> {
        use thermatt::flux::Plate;
        use thermatt::nalgebra::{convert, Vector3};
        let mut out = Vec::new();
        match self.sensors.as_deref() {
            None => {}
            Some("cubesat-6") => {
                let names = ["+X", "+Y", "+Z", "-X", "-Y", "-Z"];
                for (name, plate) in names.iter().zip(thermatt::flux::cubesat6::<T>()) {
                    out.push(NamedPlate {
                        name: (*name).to_string(),
                        plate,
                    });
                }
            }
            Some(other) => {
                return Err(invalid(format!(
                    "sensors = \"{other}\": unknown preset (known: cubesat-6)"
                )))
            }
        }
        for (i, s) in self.sensor.iter().enumerate() {
            let name = s.name.clone().unwrap_or_else(|| format!("sensor {}", i + 1));
            let a: T = convert(s.absorptivity);
            let e: T = convert(s.emissivity);
            let plate = match (s.direction_angles_deg, s.normal) {
                (Some([al, be, ga]), None) => {
                    Plate::from_direction_angles_deg(convert(al), convert(be), convert(ga), a, e)
                }
                (None, Some([x, y, z])) => Plate::new(Vector3::new(convert(x), convert(y), convert(z)), a, e),
                _ => {
                    return Err(invalid(format!(
                        "[[sensor]] \"{name}\": give exactly one of direction_angles_deg or normal"
                    )))
                }
            }
            .map_err(|err| invalid(format!("[[sensor]] \"{name}\": {err}")))?;
            out.push(NamedPlate { name, plate });
        }
        if out.is_empty() {
            return Err(invalid(
                "no sensors: set sensors = \"cubesat-6\" or add [[sensor]] tables",
            ));
        }
        Ok(out)
    }

    /// The `[attitude]` table as an attitude, if present.
    pub fn attitude<T: thermatt::nalgebra::RealField + Copy>(
        &self,
    ) -> Result<Option<thermatt::frames::Attitude<T>>, ScenarioError> {
        use thermatt::nalgebra::convert;
        self.attitude
            .map(|a| {
                thermatt::frames::Attitude::from_degrees(convert(a.pitch_deg), convert(a.yaw_deg), convert(a.roll_deg))
                    .map_err(|e| invalid(format!("[attitude]: {e}")))
            })
            .transpose()
    }
}

impl ResolvedEpoch {
    /// The flux models' per-epoch context in precision `T`, with the chosen albedo model.
    pub fn flux_context<T: thermatt::nalgebra::RealField + Copy>(
        &self,
        albedo_model: thermatt::flux::AlbedoModel,
    ) -> Result<thermatt::flux::EpochContext<T>, ScenarioError> {
        let g = &self.geometry;
        let env = thermatt::flux::FluxEnvironment::for_planet(&g.planet_constants, g.solar_flux_w_m2)
            .with_albedo_model(albedo_model);
        thermatt::flux::EpochContext::new(&env, &g.b_matrix, &g.sun_eq, g.radius_m)
            .map_err(|e| invalid(format!("flux context: {e}")))
    }
}
