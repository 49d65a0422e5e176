//! The `thermatt` ground tool.
use clap::{Parser, Subcommand};
use thermatt_cli::commands;

#[derive(Parser)]
#[command(name = "thermatt", about = "Spacecraft attitude from plate-sensor heat fluxes")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Absorbed flux from a sensor temperature trace (inverse heat conduction).
    Ihcp(commands::ihcp::IhcpArgs),
    /// Sensor temperature trace from an absorbed-flux history.
    SimulateSensor(commands::simulate_sensor::SimulateSensorArgs),
}

fn main() -> std::process::ExitCode {
    let r = match &Cli::parse().command {
        Command::Ihcp(a) => commands::ihcp::run(a),
        Command::SimulateSensor(a) => commands::simulate_sensor::run(a),
    };
    match r {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("thermatt: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
