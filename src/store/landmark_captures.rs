//! The detections of a landmark session's captures: each one's `captures` row holds the
//! detected centre, and a `landmark_captures` row (migration 0018) its orientation and what
//! the camera saw, written in the same transaction.

use super::captures::{Touch, insert_capture_in};
use super::{NewCapture, Store, StoreResult, from_json, to_json};

/// What the camera reported of one landmark besides its centre.
#[derive(Clone, Debug, PartialEq)]
pub struct LandmarkDetection {
    /// The id the detector read; `None` from one that does not say.
    pub seen_id: Option<String>,
    /// The detected axes in the robot frame, row-major (columns: landmark x, y, normal).
    pub rotation: [[f64; 3]; 3],
    /// Camera to landmark centre, mm (`None` for a detection sent by the API).
    pub distance_mm: Option<f64>,
    /// Between the line of sight and the landmark's normal, degrees.
    pub view_angle_deg: Option<f64>,
}

/// The detection of an active capture, by its capture id.
#[derive(Clone, Debug, PartialEq)]
pub struct LandmarkCaptureRow {
    pub capture_id: i64,
    pub marker: String,
    pub detection: LandmarkDetection,
}

#[derive(sqlx::FromRow)]
struct DetectionDbRow {
    capture_id: i64,
    marker: String,
    seen_id: Option<String>,
    rotation_json: String,
    distance_mm: Option<f64>,
    view_angle_deg: Option<f64>,
}

impl Store {
    /// Commits a landmark capture at once: its centre as a capture of `new.marker`, and its
    /// detection, in one transaction.
    pub async fn insert_landmark_capture(
        &self,
        new: NewCapture<'_>,
        detection: &LandmarkDetection,
    ) -> StoreResult<i64> {
        let mut tx = self.pool.begin().await?;
        let id = insert_capture_in(&mut tx, new, Touch::Replaces).await?;
        sqlx::query(
            "INSERT INTO landmark_captures (capture_id, seen_id, rotation_json, distance_mm,
                view_angle_deg)
             VALUES (?, ?, ?, ?, ?)",
        )
        .bind(id)
        .bind(&detection.seen_id)
        .bind(to_json(&detection.rotation)?)
        .bind(detection.distance_mm)
        .bind(detection.view_angle_deg)
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(id)
    }

    /// The detection of each marker's active (newest) capture that has one, in capture order.
    pub async fn active_landmark_captures(
        &self,
        session_id: i64,
    ) -> StoreResult<Vec<LandmarkCaptureRow>> {
        let rows: Vec<DetectionDbRow> = sqlx::query_as(
            "SELECT l.capture_id, c.marker, l.seen_id, l.rotation_json, l.distance_mm,
                    l.view_angle_deg
             FROM captures c JOIN landmark_captures l ON l.capture_id = c.id
             WHERE c.session_id = ? AND c.id = (
                SELECT MAX(id) FROM captures WHERE session_id = c.session_id AND marker = c.marker)
             ORDER BY c.id",
        )
        .bind(session_id)
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter()
            .map(|r| {
                Ok(LandmarkCaptureRow {
                    capture_id: r.capture_id,
                    marker: r.marker,
                    detection: LandmarkDetection {
                        seen_id: r.seen_id,
                        rotation: from_json("landmark_captures.rotation_json", &r.rotation_json)?,
                        distance_mm: r.distance_mm,
                        view_angle_deg: r.view_angle_deg,
                    },
                })
            })
            .collect()
    }
}
