//! No build step: this script exists so that `[build-dependencies]` in `Cargo.toml` can name
//! the host-side features the test build enables (see the comment there).

fn main() {}
