//! A run's figures (the study's Tables 4 and 5): RP per pose, RP_all, AP, the ratio to the
//! reference and box statistics, all from the calibration core's formulas.

use nalgebra::Vector3;
use serde::Serialize;

use super::{Measurement, PROBE_STANDOFF_MM, Reading, RunSpec, Sample, VerifyError};
use crate::calib::repeatability::{PoseRepeatability, rp_1d, rp_3d, rp_all};

/// One pose's figures: n, mean, RP, AP and the box plot, mm.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PoseResult {
    pub name: String,
    #[serde(flatten)]
    pub repeatability: PoseRepeatability,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunResult {
    pub measurement: Measurement,
    /// Cycles completed for every pose (a cancelled run may have fewer than requested).
    pub cycles: usize,
    /// Whether every requested sample was taken.
    pub complete: bool,
    pub poses: Vec<PoseResult>,
    /// RMS of the per-pose RP, mm.
    pub rp_all_mm: f64,
    /// The reference RP_all this run is compared with, mm.
    pub reference_rp_all_mm: Option<f64>,
    /// RP_all / reference RP_all: 1.0 is the robot's physical limit.
    pub ratio_to_reference: Option<f64>,
}

impl RunResult {
    /// The figures of `samples` (all of a run, or those of an unfinished one: every pose needs
    /// at least two). AP is against the probe standoff (1-D) or, where one position was
    /// commanded every cycle, that position (3-D); re-taught frames have no single one.
    pub fn compute(
        spec: &RunSpec,
        samples: &[Sample],
        reference_rp_all_mm: Option<f64>,
    ) -> Result<RunResult, VerifyError> {
        spec.check_taken(samples)?;
        let fixed_target = !spec.kind.reteaches();
        let poses = spec
            .poses
            .iter()
            .map(|pose| {
                let mine: Vec<&Sample> = samples.iter().filter(|s| s.pose == pose.name).collect();
                let repeatability = match spec.measurement {
                    Measurement::Probe1d => {
                        let d: Vec<f64> =
                            mine.iter().filter_map(|s| distance(&s.reading)).collect();
                        rp_1d(&pose.name, &d, Some(PROBE_STANDOFF_MM))
                    }
                    Measurement::External3d => {
                        let p: Vec<Vector3<f64>> =
                            mine.iter().filter_map(|s| position(&s.reading)).collect();
                        let commanded = mine.first().filter(|_| fixed_target).map(|s| s.target_mm);
                        rp_3d(&pose.name, &p, commanded)
                    }
                }
                .map_err(VerifyError::calib)?;
                Ok(PoseResult {
                    name: pose.name.clone(),
                    repeatability,
                })
            })
            .collect::<Result<Vec<_>, VerifyError>>()?;
        let rp: Vec<f64> = poses.iter().map(|p| p.repeatability.rp_mm).collect();
        let rp_all_mm = rp_all(&rp);
        Ok(RunResult {
            measurement: spec.measurement,
            cycles: samples.len() / spec.poses.len(),
            complete: samples.len() == spec.total(),
            poses,
            rp_all_mm,
            reference_rp_all_mm,
            ratio_to_reference: reference_rp_all_mm.map(|r| rp_all_mm / r),
        })
    }
}

fn distance(r: &Reading) -> Option<f64> {
    match r {
        Reading::Probe { distance_mm, .. } => Some(*distance_mm),
        Reading::Position { .. } => None,
    }
}

fn position(r: &Reading) -> Option<Vector3<f64>> {
    match r {
        Reading::Position { position_mm } => Some(*position_mm),
        Reading::Probe { .. } => None,
    }
}
