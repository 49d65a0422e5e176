//! `thermatt geometry FILE [--json]`: the attitude-independent geometry of one epoch.

use super::{print_json, CommandError};
use crate::scenario::Scenario;
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `thermatt geometry`.
#[derive(Debug, clap::Args)]
pub struct GeometryArgs {
    /// Scenario TOML file.
    pub file: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The geometry report (also the JSON schema).
#[derive(Debug, Clone, Serialize)]
pub struct GeometryReport {
    /// Planet name.
    pub planet: String,
    /// Sun unit vector, equatorial frame.
    pub sun_eq: [f64; 3],
    /// Radial unit vector, equatorial frame.
    pub radial_eq: [f64; 3],
    /// Orbit radius (km).
    pub radius_km: f64,
    /// Altitude above the mean radius (km).
    pub altitude_km: f64,
    /// γ_S, angle between the radius vector and the Sun (deg).
    pub gamma_s_deg: f64,
    /// θ₀, the planet's angular radius from the spacecraft (deg).
    pub theta0_deg: f64,
    /// The shadow flag (1.79).
    pub in_shadow: bool,
    /// Solar flux S (W/m²).
    pub solar_flux_w_m2: f64,
    /// Sun–planet distance used for S (AU).
    pub sun_distance_au: f64,
    /// The albedo regime the dissertation's switching rule selects: `diffuse` (γ_S ≤ 60°), `specular`, or
    /// `shadow`.
    pub albedo_regime: String,
}

/// Builds the report for a scenario.
pub fn report(scenario: &Scenario) -> Result<GeometryReport, CommandError> {
    let epoch = scenario.resolve_epoch()?;
    let g = epoch.geometry;
    let v = |x: &thermatt::nalgebra::Vector3<f64>| [x.x, x.y, x.z];
    let regime = if g.in_shadow {
        "shadow"
    } else if g.gamma_s_rad <= 60f64.to_radians() {
        "diffuse"
    } else {
        "specular"
    };
    Ok(GeometryReport {
        planet: epoch.planet.name().to_string(),
        sun_eq: v(&g.sun_eq),
        radial_eq: v(&g.radial_eq),
        radius_km: g.radius_m / 1e3,
        altitude_km: g.altitude_m / 1e3,
        gamma_s_deg: g.gamma_s_rad.to_degrees(),
        theta0_deg: g.theta0_rad.to_degrees(),
        in_shadow: g.in_shadow,
        solar_flux_w_m2: g.solar_flux_w_m2,
        sun_distance_au: g.sun_distance_au,
        albedo_regime: regime.to_string(),
    })
}

/// Runs the command.
pub fn run(args: &GeometryArgs) -> Result<(), CommandError> {
    let scenario = Scenario::load(&args.file)?;
    let r = report(&scenario)?;
    if args.json {
        return print_json(&r);
    }
    println!("planet            {}", r.planet);
    println!(
        "sun (equatorial)  [{:+.9}, {:+.9}, {:+.9}]",
        r.sun_eq[0], r.sun_eq[1], r.sun_eq[2]
    );
    println!(
        "radial (equat.)   [{:+.9}, {:+.9}, {:+.9}]",
        r.radial_eq[0], r.radial_eq[1], r.radial_eq[2]
    );
    println!("radius            {:.3} km", r.radius_km);
    println!("altitude          {:.3} km", r.altitude_km);
    println!("gamma_S           {:.4} deg", r.gamma_s_deg);
    println!("theta_0           {:.4} deg", r.theta0_deg);
    println!("in shadow         {}", r.in_shadow);
    println!("albedo regime     {}", r.albedo_regime);
    println!(
        "solar flux        {:.3} W/m² (at {:.6} AU)",
        r.solar_flux_w_m2, r.sun_distance_au
    );
    Ok(())
}
