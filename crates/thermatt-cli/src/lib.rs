//! Library side of the `thermatt` ground tool: the scenario file format and the command implementations.
//!
//! The binary (`src/main.rs`) only dispatches; `host-tests` use this library to load fixtures the same way the
//! CLI does.

pub mod accuracy;
pub mod commands;
pub mod confidence_mc;
pub mod csv;
pub mod fault_injection;
pub mod ihcp_batch;
pub mod plot;
pub mod random_geometry;
pub mod scenario;
