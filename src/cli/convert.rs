use std::process::ExitCode;

use crate::calib::Vendor;
use crate::contract::{self, ConvertRequest, ErrorBody};

use super::compute::{formats_report, frame_report};
use super::output::finish;

#[derive(clap::Args)]
pub struct ConvertArgs {
    /// The format of the pose: ur, abb, kuka, fanuc or ros.
    #[arg(long)]
    from: String,
    /// The pose values, comma separated, in the vendor's order and units
    /// (e.g. KUKA: X,Y,Z,A,B,C in mm and degrees).
    #[arg(long, allow_hyphen_values = true)]
    pose: String,
    /// Print JSON instead of the report.
    #[arg(long)]
    json: bool,
}

pub fn run(args: ConvertArgs) -> ExitCode {
    let result =
        request(&args).and_then(|r| contract::convert(&r).map_err(|e| ErrorBody::from(&e)));
    finish(args.json, result, |r| {
        let mut out = String::new();
        frame_report(&mut out, &r.frame);
        formats_report(&mut out, &r.formats);
        out
    })
}

fn request(args: &ConvertArgs) -> Result<ConvertRequest, ErrorBody> {
    let from: Vendor = args.from.parse().map_err(|e| ErrorBody::from(&e))?;
    let pose = args
        .pose
        .split(',')
        .map(|v| {
            let v = v.trim();
            v.parse::<f64>().map_err(|_| {
                ErrorBody::new("invalid_pose", format!("{v:?} in --pose is not a number"))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(ConvertRequest { from, pose })
}
