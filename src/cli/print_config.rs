//! `uframe print-config`: a commented example settings file.

use std::process::ExitCode;

pub fn run() -> ExitCode {
    print!("{}", crate::config::EXAMPLE_TOML);
    ExitCode::SUCCESS
}
