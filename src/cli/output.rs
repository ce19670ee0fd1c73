//! Reading a document from a file or stdin, and printing results and errors the same way for
//! every subcommand: JSON on stdout with `--json`, a report otherwise; bad input exits 2.

use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use serde::Serialize;

use crate::contract::ErrorBody;

/// Exit code for bad input.
const BAD_INPUT: u8 = 2;

/// Reads FILE, or stdin for `-` or no file.
pub fn read_input(file: Option<&PathBuf>) -> Result<String, ErrorBody> {
    let mut text = String::new();
    match file.filter(|f| f.as_os_str() != "-") {
        Some(path) => {
            text = std::fs::read_to_string(path).map_err(|e| {
                ErrorBody::new(
                    "unreadable_input",
                    format!("cannot read {}: {e}", path.display()),
                )
            })?;
        }
        None => {
            std::io::stdin().read_to_string(&mut text).map_err(|e| {
                ErrorBody::new("unreadable_input", format!("cannot read stdin: {e}"))
            })?;
        }
    }
    Ok(text)
}

/// Prints a result (JSON or the report) or an error, and returns the exit code.
pub fn finish<T: Serialize>(
    json: bool,
    result: Result<T, ErrorBody>,
    report: impl FnOnce(&T) -> String,
) -> ExitCode {
    match result {
        Ok(value) if json => match serde_json::to_string_pretty(&value) {
            Ok(text) => {
                print_stdout(&format!("{text}\n"));
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("uframe: cannot write the result: {e}");
                ExitCode::FAILURE
            }
        },
        Ok(value) => {
            print_stdout(&report(&value));
            ExitCode::SUCCESS
        }
        Err(error) => {
            if json {
                // An ErrorBody always serialises.
                print_stdout(&format!(
                    "{}\n",
                    serde_json::to_string_pretty(&error).unwrap_or_default()
                ));
            } else {
                eprintln!("uframe: {}", error.error.message);
            }
            ExitCode::from(BAD_INPUT)
        }
    }
}

/// Parses a JSON document into a request type.
pub fn parse<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, ErrorBody> {
    serde_json::from_str(text).map_err(|e| ErrorBody::invalid_json(&e))
}

/// Writes to stdout; a closed pipe (`uframe solve --json | head`) is not an error.
fn print_stdout(text: &str) {
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
}
