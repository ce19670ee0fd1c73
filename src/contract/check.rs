//! The document of one frame check, as the REST API answers it and the `frame.check_failed`
//! webhook sends it.

use serde::Serialize;
use utoipa::ToSchema;

use crate::kinds::{CaptureSource, Timestamp};
use crate::store::FrameCheck;

#[derive(Clone, Debug, Serialize, ToSchema)]
pub struct CheckView {
    pub id: i64,
    /// The frame version checked.
    pub frame_id: i64,
    pub robot: String,
    pub station: String,
    pub frame_name: String,
    pub version: i64,
    pub marker: String,
    /// The marker's user coordinates, mm.
    pub user_mm: [f64; 3],
    /// The measured robot position, mm.
    pub robot_mm: [f64; 3],
    /// `backend` (read from the robot) or `manual` (sent with the request).
    pub source: CaptureSource,
    /// Measured minus M · u in the user axes (dx, dy, dz), mm: which way the table moved.
    pub deviation_user_mm: [f64; 3],
    /// Length of the deviation, mm.
    pub deviation_mm: f64,
    pub tolerance_mm: f64,
    /// `deviation_mm` ≤ `tolerance_mm`.
    pub passed: bool,
    pub checked_by: String,
    #[schema(value_type = String)]
    pub checked_at: Timestamp,
    /// From the check screen's opening to the verdict, s; absent over the API.
    pub duration_s: Option<f64>,
}

impl From<&FrameCheck> for CheckView {
    fn from(c: &FrameCheck) -> Self {
        Self {
            id: c.id,
            frame_id: c.frame_version_id,
            robot: c.robot.clone(),
            station: c.station.clone(),
            frame_name: c.frame_name.clone(),
            version: c.version,
            marker: c.marker.clone(),
            user_mm: c.user_mm,
            robot_mm: c.robot_mm,
            source: c.source,
            deviation_user_mm: c.deviation_user_mm,
            deviation_mm: c.deviation_mm,
            tolerance_mm: c.tolerance_mm,
            passed: c.passed,
            checked_by: c.checked_by_name.clone(),
            checked_at: c.checked_at,
            duration_s: c.duration_s(),
        }
    }
}
