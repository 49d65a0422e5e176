//! `thermatt`: ground tool for attitude determination from external heat fluxes.
//!
//! Run `thermatt --help` for the commands; the README describes the scenario format.

use clap::{Parser, Subcommand};
use std::process::ExitCode;
use thermatt_cli::commands;

/// Attitude determination from the external heat fluxes absorbed by plate sensors.
#[derive(Debug, Parser)]
#[command(name = "thermatt", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Orbit, Sun and shadow geometry of one epoch.
    Geometry(commands::geometry::GeometryArgs),
    /// Per-sensor fluxes and their attitude gradients at the scenario's attitude.
    Flux(commands::flux::FluxArgs),
    /// Attitude from measured (or simulated) absorbed fluxes.
    Solve(commands::solve::SolveArgs),
    /// Absorbed flux from a sensor temperature trace (inverse heat conduction).
    Ihcp(commands::ihcp::IhcpArgs),
    /// Sensor temperature trace from an absorbed-flux history.
    SimulateSensor(commands::simulate_sensor::SimulateSensorArgs),
    /// Thermocouple traces, true attitude and true fluxes of a whole simulated pass.
    SimulatePass(commands::simulate_pass::SimulatePassArgs),
    /// The end-to-end estimator over a pass: temperatures → fluxes → attitude, with errors against the truth.
    Run(commands::run::RunArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Geometry(a) => commands::geometry::run(a),
        Command::Flux(a) => commands::flux::run(a),
        Command::Solve(a) => commands::solve::run(a),
        Command::Ihcp(a) => commands::ihcp::run(a).map_err(commands::CommandError),
        Command::SimulateSensor(a) => commands::simulate_sensor::run(a).map_err(commands::CommandError),
        Command::SimulatePass(a) => commands::simulate_pass::run(a),
        Command::Run(a) => commands::run::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("thermatt: error: {e}");
            ExitCode::from(2)
        }
    }
}
