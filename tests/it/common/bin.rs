//! The built binary, run as a user runs it.

use std::path::Path;
use std::process::{Command, Output};

/// Runs `shearband ARGS` in `dir` and returns what it did (any exit status).
pub fn shearband(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shearband"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}
