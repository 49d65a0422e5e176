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
    /// Where each published starting point of the dissertation's cases converges.
    Replay(commands::replay::ReplayArgs),
    /// Success rate of the restart solver against the number of restarts, on random geometries.
    RestartStudy(commands::restart_study::RestartStudyArgs),
    /// Absorbed flux from a sensor temperature trace (inverse heat conduction).
    Ihcp(commands::ihcp::IhcpArgs),
    /// Sensor temperature trace from an absorbed-flux history.
    SimulateSensor(commands::simulate_sensor::SimulateSensorArgs),
    /// NIST ITS-90 thermocouple conversion (types K and T), with cold-junction compensation.
    Tc(commands::tc::TcArgs),
    /// A stability study of §3.2 on one case: CSV, Markdown table and figure.
    Study(commands::study::StudyArgs),
    /// Monte-Carlo accuracy campaign over random LEO geometries at several flux-noise levels.
    Montecarlo(commands::montecarlo::MonteCarloArgs),
    /// Heat maps and 1-D cuts of the functional J through the true attitude, local minima marked.
    PlotCost(commands::plot_cost::PlotCostArgs),
    /// Angles and J against the iteration number of single descents from given or random starts.
    PlotConvergence(commands::plot_convergence::PlotConvergenceArgs),
    /// Thermocouple traces, true attitude and true fluxes of a whole simulated pass.
    SimulatePass(commands::simulate_pass::SimulatePassArgs),
    /// The end-to-end estimator over a pass: temperatures → fluxes → attitude, with errors against the truth.
    Run(commands::run::RunArgs),
    /// Single-bit upsets of the estimator during a pass, classified per protection level.
    FaultInject(commands::fault_inject::FaultInjectArgs),
    /// Accuracy and trust of the joint window fit and the MEKF over windows of epochs (Monte Carlo).
    WindowStudy(commands::window_study::WindowStudyArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Geometry(a) => commands::geometry::run(a),
        Command::Flux(a) => commands::flux::run(a),
        Command::Solve(a) => commands::solve::run(a),
        Command::Replay(a) => commands::replay::run(a),
        Command::RestartStudy(a) => commands::restart_study::run(a),
        Command::Ihcp(a) => commands::ihcp::run(a).map_err(commands::CommandError),
        Command::SimulateSensor(a) => commands::simulate_sensor::run(a).map_err(commands::CommandError),
        Command::Tc(a) => commands::tc::run(a),
        Command::Study(a) => commands::study::run(a),
        Command::Montecarlo(a) => commands::montecarlo::run(a),
        Command::PlotCost(a) => commands::plot_cost::run(a),
        Command::PlotConvergence(a) => commands::plot_convergence::run(a),
        Command::SimulatePass(a) => commands::simulate_pass::run(a),
        Command::Run(a) => commands::run::run(a),
        Command::FaultInject(a) => commands::fault_inject::run(a),
        Command::WindowStudy(a) => commands::window_study::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("thermatt: error: {e}");
            ExitCode::from(2)
        }
    }
}
