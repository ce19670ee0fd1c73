//! The document of one accepted frame version, as the REST API answers it and the webhooks
//! send it: the matrix with its convention, every vendor format, the quality, who accepted it.

use serde::Serialize;
use utoipa::ToSchema;

use crate::calib::{Evidence, Formats, Method, Quality};
use crate::kinds::Timestamp;
use crate::store::{FrameVersion, Store, StoreError, StoreResult};

/// Stated in every frame response, so nobody has to guess the direction or the unit.
pub const CONVENTION: &str =
    "P_robot = M · P_user; M is the row-major 4×4 homogeneous matrix; lengths in mm";

#[derive(Clone, Serialize, ToSchema)]
pub struct FrameView {
    /// This version's id (what `/frames/{id}` takes).
    pub id: i64,
    pub robot: String,
    pub station: String,
    pub frame_name: String,
    pub version: i64,
    /// Still the newest version of its robot, station and name.
    pub active: bool,
    pub convention: &'static str,
    /// M, row-major, mm.
    pub matrix: [[f64; 4]; 4],
    pub formats: Formats,
    #[schema(value_type = String)]
    pub method: Method,
    pub points: i64,
    pub rms_mm: Option<f64>,
    /// What the figures can judge: `exact` (three points; `rms_mm` only shows how far the
    /// touches disagree with the layout's distances and judges nothing) or `fitted`.
    pub evidence: Evidence,
    /// The summary figure in the words every screen uses.
    pub summary: String,
    pub quality: Quality,
    pub session_id: Option<i64>,
    pub accepted_by: i64,
    #[schema(value_type = String)]
    pub accepted_at: Timestamp,
    /// Set when a supervisor accepted this version despite a red verdict ("do not use"):
    /// the reason they wrote. `null` for a version whose verdict was not red.
    pub red_override_reason: Option<String>,
}

impl FrameView {
    /// The document of a stored version; `active` says whether it is still the newest.
    pub fn of(stored: FrameVersion, active: bool) -> StoreResult<FrameView> {
        let frame = stored.frame()?;
        let evidence = Evidence::of(stored.method, stored.points as usize);
        let quality: Quality = serde_json::from_str(&stored.quality_json)
            .map_err(|e| StoreError::Corrupt(format!("frame {} quality: {e}", stored.id)))?;
        Ok(FrameView {
            id: stored.id,
            active,
            convention: CONVENTION,
            matrix: stored.matrix,
            formats: Formats::from_frame(&frame),
            quality,
            robot: stored.robot,
            station: stored.station,
            frame_name: stored.frame_name,
            version: stored.version,
            method: stored.method,
            evidence,
            summary: evidence.summary(stored.points, stored.rms_mm),
            points: stored.points,
            rms_mm: stored.rms_mm,
            session_id: stored.session_id,
            accepted_by: stored.accepted_by,
            accepted_at: stored.accepted_at,
            red_override_reason: stored.red_override_reason,
        })
    }
}

/// The document of frame version `id`, or `None` if there is no such version.
pub async fn frame_document(store: &Store, id: i64) -> StoreResult<Option<FrameView>> {
    store
        .frame_version_and_active(id)
        .await?
        .map(|(stored, active)| FrameView::of(stored, active))
        .transpose()
}
