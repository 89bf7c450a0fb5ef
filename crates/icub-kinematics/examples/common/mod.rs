//! What the `fk` and `ik` examples share: the chain arguments (clap) and the error convention
//! (a message on stderr prefixed with the example's name, exit status 1; `--help` prints the
//! usage and exits 0).

use std::process::ExitCode;

use clap::Parser;
use icub_kinematics::Chain;

/// The serial chain an example works on.
#[derive(clap::Args, Debug)]
pub struct ChainArgs {
    /// The URDF file.
    #[arg(long)]
    pub urdf: String,
    /// The chain's base link.
    #[arg(long)]
    pub base: String,
    /// The chain's tip link.
    #[arg(long)]
    pub tip: String,
}

impl ChainArgs {
    /// Loads the chain, the loader's error as text.
    pub fn load(&self) -> Result<Chain, String> {
        Chain::from_urdf_file(&self.urdf, &self.base, &self.tip).map_err(|e| e.to_string())
    }
}

/// Parses the arguments and runs `body`; every error goes to stderr as `name: message`.
pub fn main_with<A: Parser>(name: &str, body: impl FnOnce(A) -> Result<(), String>) -> ExitCode {
    let args = match A::try_parse() {
        Ok(args) => args,
        Err(e) if !e.use_stderr() => {
            // --help and --version: their text on stdout, success.
            print!("{e}");
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprint!("{name}: {e}");
            return ExitCode::FAILURE;
        }
    };
    match body(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("{name}: {message}");
            ExitCode::FAILURE
        }
    }
}
