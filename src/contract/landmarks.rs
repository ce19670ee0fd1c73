//! The landmark solve document: where the layout put each landmark and how a camera saw it,
//! in, the frame (with every vendor format) and how well each landmark agrees with it, out.
//! For a line whose own vision system detects the landmarks (`POST /api/v1/solve/landmarks`).

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::calib::landmark::{
    self, DetectedLandmark, DetectionSigma, LandmarkMethod, LandmarkResidual, PlacedLandmark,
    Sighting,
};
use crate::calib::{CalibError, Formats, Frame, Limits};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LandmarkSolveRequest {
    pub method: LandmarkMethod,
    #[schema(min_items = 1)]
    pub landmarks: Vec<LandmarkInput>,
}

/// One landmark: placed in the user frame, seen in the robot base frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LandmarkInput {
    /// The landmark's id, as printed on it.
    #[schema(min_length = 1, max_length = 40)]
    pub id: String,
    /// Its centre in the user frame, mm (where the layout puts it).
    #[schema(min_items = 3, max_items = 3)]
    pub user: [f64; 3],
    /// The turn of its grid about user z, degrees (it lies flat on the table).
    #[serde(default)]
    pub yaw_deg: f64,
    /// Its detected centre in the robot base frame, mm.
    #[schema(min_items = 3, max_items = 3)]
    pub position: [f64; 3],
    /// Its detected axes in the robot base frame, a unit quaternion (ROS order x, y, z, w).
    #[schema(min_items = 4, max_items = 4)]
    pub orientation_xyzw: [f64; 4],
    /// The detector's expected position error, mm (default 0.2).
    #[serde(default)]
    pub sigma_position_mm: Option<f64>,
    /// Its expected orientation error, degrees (default 0.3).
    #[serde(default)]
    pub sigma_rotation_deg: Option<f64>,
}

/// The frame (P_robot = M · P_user, mm), each landmark's residual and every vendor format.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct LandmarkSolveResponse {
    pub method: LandmarkMethod,
    pub frame: Frame,
    pub residuals: Vec<LandmarkResidual>,
    /// Per landmark, how far the frame fitted without it predicts its position, mm (the
    /// multi-landmark fit only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leave_one_out_mm: Option<Vec<f64>>,
    pub formats: Formats,
}

/// A detection made by the line's own vision system, for a landmark session's capture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DetectionInput {
    /// The id the detector read off the landmark; absent when it does not say.
    #[serde(default)]
    #[schema(min_length = 1, max_length = 40)]
    pub id: Option<String>,
    /// The landmark's detected centre in the robot base frame, mm.
    #[schema(min_items = 3, max_items = 3)]
    pub position: [f64; 3],
    /// Its detected axes in the robot base frame, a unit quaternion (ROS order x, y, z, w).
    #[schema(min_items = 4, max_items = 4)]
    pub orientation_xyzw: [f64; 4],
}

impl DetectionInput {
    /// The detection as the core takes it; `marker` names it in a refusal.
    pub fn detected(&self, marker: &str) -> Result<DetectedLandmark, CalibError> {
        Ok(DetectedLandmark {
            id: self.id.clone(),
            position_mm: Vector3::from(self.position),
            rotation: rotation_of(marker, self.orientation_xyzw)?,
        })
    }
}

/// The rotation of a unit quaternion given as x, y, z, w; refused when it is not one.
fn rotation_of(landmark: &str, [x, y, z, w]: [f64; 4]) -> Result<Matrix3<f64>, CalibError> {
    let q = Quaternion::new(w, x, y, z);
    let norm = q.norm();
    if !(norm.is_finite() && (norm - 1.0).abs() < 1e-3) {
        return Err(CalibError::InvalidInput(format!(
            "landmark {landmark}: orientation_xyzw is not a unit quaternion (norm {norm:.4}); \
             give x, y, z, w of the detected rotation"
        )));
    }
    Ok(*UnitQuaternion::from_quaternion(q)
        .to_rotation_matrix()
        .matrix())
}

impl LandmarkInput {
    fn sighting(&self) -> Result<Sighting, CalibError> {
        let defaults = DetectionSigma::default();
        Ok(Sighting {
            placed: PlacedLandmark {
                id: self.id.clone(),
                user_mm: Vector3::from(self.user),
                yaw_deg: self.yaw_deg,
            },
            detected: DetectedLandmark {
                id: Some(self.id.clone()),
                position_mm: Vector3::from(self.position),
                rotation: rotation_of(&self.id, self.orientation_xyzw)?,
            },
            sigma: DetectionSigma {
                position_mm: self.sigma_position_mm.unwrap_or(defaults.position_mm),
                rotation_deg: self.sigma_rotation_deg.unwrap_or(defaults.rotation_deg),
            },
        })
    }
}

/// Runs a landmark solve document.
pub fn landmarks(
    request: &LandmarkSolveRequest,
    limits: &Limits,
) -> Result<LandmarkSolveResponse, CalibError> {
    let sightings = request
        .landmarks
        .iter()
        .map(LandmarkInput::sighting)
        .collect::<Result<Vec<_>, _>>()?;
    let fit = landmark::solve_landmarks(request.method, &sightings, limits)?;
    Ok(LandmarkSolveResponse {
        method: request.method,
        formats: Formats::from_frame(&fit.frame),
        frame: fit.frame,
        residuals: fit.residuals,
        leave_one_out_mm: fit.leave_one_out_mm,
    })
}
