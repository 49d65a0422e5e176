//! `thermatt flux FILE [--json] [--albedo MODEL]`: per-sensor fluxes and gradients at the scenario's attitude.

use super::{print_json, CommandError};
use crate::scenario::Scenario;
use serde::Serialize;
use std::path::PathBuf;
use thermatt::flux::{self, AlbedoModel, FluxSample};

/// Arguments of `thermatt flux`.
#[derive(Debug, clap::Args)]
pub struct FluxArgs {
    /// Scenario TOML file with `[attitude]` and sensors.
    pub file: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Albedo model: `dissertation` (φ₂ / specular, the default, as in the source) or `quadrature` (Lambertian).
    #[arg(long, default_value = "dissertation", value_parser = parse_albedo)]
    pub albedo: AlbedoModel,
}

/// Parses an albedo model name for clap.
pub fn parse_albedo(s: &str) -> Result<AlbedoModel, String> {
    AlbedoModel::parse(s).ok_or_else(|| format!("unknown albedo model \"{s}\" (dissertation or quadrature)"))
}

/// One sensor's line of the report.
#[derive(Debug, Clone, Serialize)]
pub struct SensorFlux {
    /// The sensor's label.
    pub name: String,
    /// Incident direct solar flux q_S (W/m²), before A_S.
    pub direct_w_m2: f64,
    /// Incident reflected flux q_R (W/m²), before A_S.
    pub albedo_w_m2: f64,
    /// Incident planet IR q_e (W/m²), before ε.
    pub planet_ir_w_m2: f64,
    /// The model that produced q_R: diffuse, specular, diffuse-fallback, quadrature, shadow or not-visible.
    pub albedo_model: String,
    /// Absorbed flux q_Σ = A_S (q_S + q_R) + ε q_e (W/m²) (3.1).
    pub absorbed_w_m2: f64,
    /// [∂q_Σ/∂ϑ, ∂q_Σ/∂ψ, ∂q_Σ/∂γ] (W/m² per rad).
    pub gradient_w_m2_per_rad: [f64; 3],
}

/// The flux report (also the JSON schema).
#[derive(Debug, Clone, Serialize)]
pub struct FluxReport {
    /// The shadow flag (1.79).
    pub in_shadow: bool,
    /// The albedo model used.
    pub albedo: String,
    /// One entry per sensor, in order.
    pub sensors: Vec<SensorFlux>,
}

/// Computes the report.
pub fn report(scenario: &Scenario, albedo: AlbedoModel) -> Result<FluxReport, CommandError> {
    let epoch = scenario.resolve_epoch()?;
    let ctx = epoch.flux_context::<f64>(albedo)?;
    let named = scenario.plates::<f64>()?;
    let plates: Vec<_> = named.iter().map(|p| p.plate).collect();
    let attitude = scenario
        .attitude::<f64>()?
        .ok_or_else(|| CommandError("the scenario needs an [attitude] table for `flux`".into()))?;
    let mut samples = vec![FluxSample::default(); plates.len()];
    flux::absorbed(&ctx, &plates, &attitude, &mut samples).map_err(|e| CommandError(e.to_string()))?;
    let sensors = named
        .iter()
        .zip(&samples)
        .map(|(p, s)| SensorFlux {
            name: p.name.clone(),
            direct_w_m2: s.direct_w_m2,
            albedo_w_m2: s.albedo_w_m2,
            planet_ir_w_m2: s.planet_ir_w_m2,
            albedo_model: s.albedo_regime.name().to_string(),
            absorbed_w_m2: s.absorbed_w_m2,
            gradient_w_m2_per_rad: s.gradient_w_m2_per_rad,
        })
        .collect();
    Ok(FluxReport {
        in_shadow: ctx.in_shadow(),
        albedo: albedo.name().to_string(),
        sensors,
    })
}

/// Runs the command.
pub fn run(args: &FluxArgs) -> Result<(), CommandError> {
    let scenario = Scenario::load(&args.file)?;
    let r = report(&scenario, args.albedo)?;
    if args.json {
        return print_json(&r);
    }
    println!("in shadow: {}   albedo model: {}", r.in_shadow, r.albedo);
    println!(
        "{:<8} {:>10} {:>10} {:>10} {:>17} {:>10}   {:>30}",
        "sensor", "q_S", "q_R", "q_e", "albedo", "absorbed", "d/d(pitch, yaw, roll) per rad"
    );
    for s in &r.sensors {
        let [a, b, c] = s.gradient_w_m2_per_rad;
        println!(
            "{:<8} {:>10.3} {:>10.3} {:>10.3} {:>17} {:>10.3}   [{a:>9.3}, {b:>9.3}, {c:>9.3}]",
            s.name, s.direct_w_m2, s.albedo_w_m2, s.planet_ir_w_m2, s.albedo_model, s.absorbed_w_m2
        );
    }
    println!("(fluxes in W/m²; q_S, q_R, q_e incident, before A_S and ε)");
    Ok(())
}
