//! Library side of the `thermatt` ground tool: scenario files and command implementations.
pub mod commands;
pub mod csv;
pub mod ihcp_batch;
