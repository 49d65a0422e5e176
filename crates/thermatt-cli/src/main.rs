//! The `thermatt` ground tool.
fn main() {}
