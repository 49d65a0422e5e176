//! Library side of the `thermatt` ground tool: scenario files and command implementations.
