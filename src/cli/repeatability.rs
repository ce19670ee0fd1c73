use std::fmt::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use crate::calib::repeatability::Mean;
use crate::contract::{self, ErrorBody, RepeatabilityRequest};

use super::output::{finish, parse, read_input};

#[derive(clap::Args)]
pub struct RepeatabilityArgs {
    /// The repeatability document (JSON); `-` or nothing reads stdin.
    file: Option<PathBuf>,
    /// Print JSON instead of the report.
    #[arg(long)]
    json: bool,
}

pub fn run(args: RepeatabilityArgs) -> ExitCode {
    let result = read_input(args.file.as_ref())
        .and_then(|text| parse::<RepeatabilityRequest>(&text))
        .and_then(|r| contract::repeatability(&r).map_err(|e| ErrorBody::from(&e)));
    finish(args.json, result, |r| {
        let mut out = String::new();
        let _ = writeln!(out, "ISO 9283 positioning repeatability (mm)");
        let _ = writeln!(
            out,
            "{:<8} {:>4} {:>12} {:>8} {:>8} {:>8}",
            "pose", "n", "mean", "RP", "AP", "median"
        );
        for p in &r.poses {
            let s = &p.stats;
            let mean = match s.mean {
                Mean::Reading(v) => format!("{v:.3}"),
                Mean::Position([x, y, z]) => format!("{x:.2},{y:.2},{z:.2}"),
            };
            let ap = s
                .ap_mm
                .map(|v| format!("{v:.3}"))
                .unwrap_or_else(|| "—".into());
            let _ = writeln!(
                out,
                "{:<8} {:>4} {:>12} {:>8.3} {:>8} {:>8.3}",
                p.name, s.n, mean, s.rp_mm, ap, s.box_stats.median
            );
        }
        let _ = writeln!(out, "RP_all (RMS over poses): {:.3} mm", r.rp_all_mm);
        out
    })
}
