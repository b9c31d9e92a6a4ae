//! Fit benchmarks (filled in with the fit crate).
fn main() {}
