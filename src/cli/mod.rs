//! The `uframe` command line (clap). Each subcommand lives in its own file; the JSON it reads
//! and prints is the contract in [`crate::contract`].

mod admin;
mod admin_backup;
mod admin_token;
mod compute;
mod convert;
mod output;
mod print_config;
mod repeatability;
mod serve;
mod simulate;
mod solve;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "uframe",
    version,
    about = "Guided user-frame calibration for cobots (P_robot = M · P_user, mm)"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Computes a frame and its quality from captured points (a solve document, FILE or stdin).
    Solve(solve::SolveArgs),
    /// Converts a vendor pose (UR, ABB, KUKA, FANUC, ROS) to the frame matrix and every format.
    Convert(convert::ConvertArgs),
    /// ISO 9283 repeatability RP and accuracy AP from samples per pose (FILE or stdin).
    Repeatability(repeatability::RepeatabilityArgs),
    /// Reruns the study's experiment on the simulator: RP of each calibration method.
    Simulate(simulate::SimulateArgs),
    /// Runs the operator wizard server (what `uframe` alone does).
    Serve(serve::ServeArgs),
    /// User administration from the shell.
    Admin(admin::AdminArgs),
    /// Prints a commented example settings file.
    PrintConfig,
}

/// Runs the command line; bad input exits with code 2.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Solve(args)) => solve::run(args),
        Some(Command::Convert(args)) => convert::run(args),
        Some(Command::Repeatability(args)) => repeatability::run(args),
        Some(Command::Simulate(args)) => simulate::run(args),
        Some(Command::Serve(args)) => serve::run(args),
        Some(Command::Admin(args)) => admin::run(args),
        Some(Command::PrintConfig) => print_config::run(),
        None => serve::run(serve::ServeArgs::from_env()),
    }
}
