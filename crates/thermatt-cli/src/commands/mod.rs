//! One module per `thermatt` subcommand. Each has a clap `Args` struct and a `run` function; the physics is in the
//! core crate, these only parse, call and format.

pub mod fault_inject;
pub mod flux;
pub mod geometry;
pub mod ihcp;
pub mod montecarlo;
pub mod plot_convergence;
pub mod plot_cost;
pub mod replay;
pub mod restart_study;
pub mod run;
pub mod simulate_pass;
pub mod simulate_sensor;
pub mod solve;
pub mod study;
pub mod tc;
pub mod window_study;

/// The error of a command: a message for the user. Commands never panic on input.
#[derive(Debug)]
pub struct CommandError(pub String);

impl std::fmt::Display for CommandError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for CommandError {}

impl From<crate::scenario::ScenarioError> for CommandError {
    fn from(e: crate::scenario::ScenarioError) -> Self {
        CommandError(e.to_string())
    }
}

/// Prints a value as pretty JSON on stdout.
pub fn print_json<T: serde::Serialize>(value: &T) -> Result<(), CommandError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| CommandError(format!("JSON output: {e}")))?;
    println!("{text}");
    Ok(())
}
