//! `uframe simulate`: reruns the study's experiment (paper Section 4.3) on the simulator and
//! prints its Tables 4/5, so anyone can see how the calibration methods compare.

use std::process::ExitCode;

use crate::contract::ErrorBody;
use crate::robot::sim::{SimConfig, SimRobot};
use crate::study::{self, Layout};

use super::output::finish;

#[derive(clap::Args)]
pub struct SimulateArgs {
    /// Marker layout: close (200 × 150 mm, mid-table) or wide (600 × 400 mm, most of the table).
    #[arg(long, value_enum, default_value_t = Layout::Close)]
    layout: Layout,
    /// Cycles per method (ISO 9283: 30); at least 2.
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(2..=10_000))]
    cycles: u32,
    /// Seed of the simulator: the same seed gives the same figures.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Speed of simulated time: 0 runs instantly, 1 takes as long as the real experiment.
    #[arg(long, default_value_t = 0.0)]
    time_scale: f64,
    /// Print JSON instead of the table.
    #[arg(long)]
    json: bool,
}

pub fn run(args: SimulateArgs) -> ExitCode {
    let config = SimConfig {
        seed: args.seed,
        time_scale: args.time_scale,
        // The per-axis tables (the study's 1–3) are measured with the 3-D sensor.
        external_3d: true,
        ..SimConfig::default()
    };
    let result = tokio::runtime::Builder::new_current_thread()
        .enable_time()
        .build()
        .map_err(|e| {
            ErrorBody::new(
                "simulation_failed",
                format!("cannot start the simulation: {e}"),
            )
        })
        .and_then(|runtime| {
            runtime.block_on(async {
                let robot = SimRobot::new(config)
                    .map_err(|e| ErrorBody::new("invalid_input", e.to_string()))?;
                study::run(&robot, args.layout, args.cycles as usize)
                    .await
                    .map_err(|e| ErrorBody::new("simulation_failed", e.to_string()))
            })
        });
    finish(args.json, result, |report| report.to_string())
}
