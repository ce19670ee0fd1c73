use std::fmt::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use crate::calib::Limits;
use crate::contract::{self, ErrorBody, SolveRequest, SolveResponse};

use super::compute::{formats_report, frame_report};
use super::output::{finish, parse, read_input};

#[derive(clap::Args)]
pub struct SolveArgs {
    /// The solve document (JSON); `-` or nothing reads stdin.
    file: Option<PathBuf>,
    /// Print JSON instead of the report.
    #[arg(long)]
    json: bool,
}

pub fn run(args: SolveArgs) -> ExitCode {
    let request = read_input(args.file.as_ref()).and_then(|text| parse::<SolveRequest>(&text));
    let names: Vec<String> = match &request {
        Ok(r) => r.points.iter().map(|p| p.name.clone()).collect(),
        Err(_) => Vec::new(),
    };
    let result = request
        .and_then(|r| contract::solve(&r, &Limits::default()).map_err(|e| ErrorBody::from(&e)));
    finish(args.json, result, |response| report(&names, response))
}

fn report(names: &[String], r: &SolveResponse) -> String {
    let mut out = String::new();
    let q = &r.quality;
    let _ = writeln!(out, "Method: {} ({} points)", r.method.name(), names.len());
    frame_report(&mut out, &r.frame);
    let _ = writeln!(out, "Residuals (mm):");
    for (i, name) in names.iter().enumerate() {
        let loo = q
            .loo_mm
            .as_ref()
            .and_then(|l| l[i])
            .map(|v| format!("   leave-one-out {v:.3}"))
            .unwrap_or_default();
        let _ = writeln!(out, "  {name:<6} {:>8.3}{loo}", q.residuals_mm[i]);
    }
    let _ = writeln!(out, "RMS {:.3} mm, max {:.3} mm", q.rms_mm, q.max_mm);
    let bad: Vec<_> = q.distance_check.iter().filter(|p| !p.ok).collect();
    if bad.is_empty() {
        let _ = writeln!(
            out,
            "Distance check: all {} pairs agree",
            q.distance_check.len()
        );
    }
    for p in bad {
        let _ = writeln!(
            out,
            "Distance check: {}–{} differ by {:.2} mm (user {:.2} mm, robot {:.2} mm): wrong marker touched?",
            p.a, p.b, p.error_mm, p.user_mm, p.robot_mm
        );
    }
    let [s1, s2, s3] = q.singular_values;
    let _ = writeln!(
        out,
        "Flatness of the captured points: {:.3} mm",
        q.flatness_mm
    );
    let _ = writeln!(
        out,
        "Spread of the markers (singular values): {s1:.1}, {s2:.1}, {s3:.1} mm"
    );
    match &q.outlier {
        Some(o) => {
            let _ = writeln!(
                out,
                "Outlier: {} (leave-one-out {:.3} mm, others' median {:.3} mm): recapture it",
                o.name, o.loo_mm, o.others_median_loo_mm
            );
        }
        None => {
            let _ = writeln!(out, "Outlier: none");
        }
    }
    if let Some(a) = &r.affine {
        let _ = writeln!(
            out,
            "Affine ‖AᵀA − I‖ = {:.2e} (the frame above is the nearest rigid one)",
            a.rotation_deviation
        );
    }
    for note in &q.notes {
        let _ = writeln!(out, "Note: {note}");
    }
    formats_report(&mut out, &r.formats);
    out
}
