//! Benchmarks of the coupled model (filled in with the model).
fn main() {}
