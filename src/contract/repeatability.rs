use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::calib::{
    CalibError,
    repeatability::{PoseRepeatability, rp_1d, rp_3d, rp_all},
};

/// `{"kind": "1d"|"3d", "poses": [{"name", "samples": [...], "commanded": optional}]}`, mm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RepeatabilityRequest {
    pub kind: Kind,
    #[schema(min_items = 1)]
    pub poses: Vec<PoseInput>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
pub enum Kind {
    /// A single-axis probe: each sample is one reading, mm.
    #[serde(rename = "1d")]
    OneD,
    /// A 3-D sensor: each sample is [x, y, z], mm.
    #[serde(rename = "3d")]
    ThreeD,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PoseInput {
    pub name: String,
    #[schema(schema_with = super::schema::samples)]
    pub samples: Vec<Sample>,
    #[serde(default)]
    #[schema(schema_with = super::schema::optional_sample)]
    pub commanded: Option<Sample>,
}

/// A reading: a number (1-D) or a triple (3-D).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(untagged)]
pub enum Sample {
    Reading(f64),
    Position([f64; 3]),
}

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct RepeatabilityResponse {
    pub kind: Kind,
    pub poses: Vec<PoseResult>,
    /// sqrt(Σ RP² / k), mm.
    pub rp_all_mm: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct PoseResult {
    pub name: String,
    #[serde(flatten)]
    pub stats: PoseRepeatability,
}

pub fn repeatability(request: &RepeatabilityRequest) -> Result<RepeatabilityResponse, CalibError> {
    if request.poses.is_empty() {
        return Err(CalibError::InvalidInput(
            "no poses given; give at least one pose with its samples".into(),
        ));
    }
    let poses = request
        .poses
        .iter()
        .map(|pose| {
            let stats = match request.kind {
                Kind::OneD => rp_1d(
                    &pose.name,
                    &readings(pose, &pose.samples)?,
                    pose.commanded
                        .map(|c| reading(pose, "commanded value", c))
                        .transpose()?,
                )?,
                Kind::ThreeD => rp_3d(
                    &pose.name,
                    &positions(pose, &pose.samples)?,
                    pose.commanded
                        .map(|c| position(pose, "commanded position", c))
                        .transpose()?,
                )?,
            };
            Ok(PoseResult {
                name: pose.name.clone(),
                stats,
            })
        })
        .collect::<Result<Vec<_>, CalibError>>()?;
    let rps: Vec<f64> = poses.iter().map(|p| p.stats.rp_mm).collect();
    Ok(RepeatabilityResponse {
        kind: request.kind,
        rp_all_mm: rp_all(&rps),
        poses,
    })
}

fn readings(pose: &PoseInput, samples: &[Sample]) -> Result<Vec<f64>, CalibError> {
    samples
        .iter()
        .enumerate()
        .map(|(k, s)| reading(pose, &format!("sample {}", k + 1), *s))
        .collect()
}

fn positions(pose: &PoseInput, samples: &[Sample]) -> Result<Vec<Vector3<f64>>, CalibError> {
    samples
        .iter()
        .enumerate()
        .map(|(k, s)| position(pose, &format!("sample {}", k + 1), *s))
        .collect()
}

fn reading(pose: &PoseInput, what: &str, s: Sample) -> Result<f64, CalibError> {
    match s {
        Sample::Reading(v) => Ok(v),
        Sample::Position(_) => Err(CalibError::InvalidInput(format!(
            "{} {what} is a triple, but kind \"1d\" takes one reading (mm) per sample",
            pose.name
        ))),
    }
}

fn position(pose: &PoseInput, what: &str, s: Sample) -> Result<Vector3<f64>, CalibError> {
    match s {
        Sample::Position(p) => Ok(Vector3::from(p)),
        Sample::Reading(_) => Err(CalibError::InvalidInput(format!(
            "{} {what} is a single number, but kind \"3d\" takes [x, y, z] (mm) per sample",
            pose.name
        ))),
    }
}
