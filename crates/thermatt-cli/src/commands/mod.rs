//! Command implementations, one file per subcommand, each with its clap `Args` struct.
pub mod ihcp;
pub mod simulate_sensor;
