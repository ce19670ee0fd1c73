//! The JSON shapes of sessions: what a MES needs to drive a calibration without the tablet
//! (every marker with its user position, capture and prediction; the distance check).

use serde::Serialize;
use utoipa::ToSchema;

use crate::calib::{Method, PairDistance};
use crate::kinds::Timestamp;
use crate::reports::HistoryEntry;
use crate::session::{Advice, CaptureSource, LiveForecast, SessionState, SessionStatus, Step};
use crate::store::CalibSession;

/// A session without its captures, as lists show it.
#[derive(Serialize, ToSchema)]
pub struct SessionSummary {
    pub id: i64,
    pub robot: String,
    pub station: String,
    pub frame_name: String,
    pub layout: String,
    /// `three_point` for three markers, `best_fit` for more; on a landmark layout
    /// `single_landmark` for one landmark, `multi_landmark` for more.
    #[schema(value_type = String)]
    pub method: Method,
    pub status: SessionStatus,
    /// Where an open session stands; the API starts sessions at `capture`.
    pub step: Step,
    pub operator: String,
    #[schema(value_type = String)]
    pub created_at: Timestamp,
    #[schema(value_type = String)]
    pub updated_at: Timestamp,
    /// The frame version an accepted session created.
    pub frame_version_id: Option<i64>,
}

impl From<&CalibSession> for SessionSummary {
    fn from(s: &CalibSession) -> Self {
        Self {
            id: s.id,
            robot: s.robot.clone(),
            station: s.station.clone(),
            frame_name: s.frame_name.clone(),
            layout: s.layout_name.clone(),
            method: s.method,
            status: s.status,
            step: s.step,
            operator: s.operator_name.clone(),
            created_at: s.created_at,
            updated_at: s.updated_at,
            frame_version_id: s.frame_version_id,
        }
    }
}

/// A line of the history, as the session list shows it.
impl From<&HistoryEntry> for SessionSummary {
    fn from(e: &HistoryEntry) -> Self {
        let r = &e.row;
        Self {
            id: r.id,
            robot: r.robot.clone(),
            station: r.station.clone(),
            frame_name: r.frame_name.clone(),
            layout: r.layout.clone(),
            method: r.method,
            status: r.outcome,
            step: r.step,
            operator: r.operator.clone(),
            created_at: r.created_at,
            updated_at: r.updated_at,
            frame_version_id: r.frame_version_id,
        }
    }
}

#[derive(Serialize, ToSchema)]
pub struct SessionView {
    #[serde(flatten)]
    pub summary: SessionSummary,
    pub markers: Vec<MarkerView>,
    /// The first marker without a capture; `null` when all are captured (then solve).
    pub next_marker: Option<String>,
    /// Every pair of captured markers: | |u_i − u_j| − |r_i − r_j| | against the tolerance, mm.
    pub distance_check: Vec<PairDistance>,
    /// Set when a pair fails the distance check: the marker to recapture, when one is common
    /// to every failing pair.
    pub wrong_marker: Option<WrongMarkerView>,
    /// From four captures on: the forecast again with the capture noise the residuals show.
    pub expected: Option<LiveForecast>,
    /// From the fourth touch: `compute` (the station's target is reached, even with markers
    /// untouched), or the marker to `touch` or `touch_again`, the one that lowers the expected
    /// mean RP over the work area most (mm, now and after it), or `add_marker` near
    /// (`x_mm`, `y_mm`) when a marker the layout does not have would lower it at least twice
    /// as much (add it with `POST /sessions/{id}/markers`).
    pub advice: Option<Advice>,
    /// A landmark session: what the camera saw of each captured landmark (empty otherwise).
    pub landmarks: Vec<SeenView>,
}

/// What the camera saw of one landmark; its centre is the marker's `capture.robot_mm`.
#[derive(Serialize, ToSchema)]
pub struct SeenView {
    pub landmark: String,
    /// The id the camera read; `null` from a detector that does not say.
    pub seen_id: Option<String>,
    /// Camera to landmark, mm (`null` for a detection sent by the API).
    pub distance_mm: Option<f64>,
    /// Between the camera's line of sight and the landmark's normal, degrees.
    pub view_angle_deg: Option<f64>,
}

#[derive(Serialize, ToSchema)]
pub struct MarkerView {
    pub name: String,
    /// Where the marker is in the user frame, mm.
    pub user_mm: [f64; 3],
    /// `true` for a marker added to the session (`POST /sessions/{id}/markers`), not the
    /// layout's.
    pub added: bool,
    pub capture: Option<CaptureView>,
    /// How many touches of the marker the fit uses (0: not captured).
    pub touches: usize,
    /// From three captures on: where the robot should find this marker (M · u), robot frame, mm.
    pub predicted_robot_mm: Option<[f64; 3]>,
}

#[derive(Serialize, ToSchema)]
pub struct CaptureView {
    /// The captured TCP position, robot frame, mm: the mean of the marker's touches.
    pub robot_mm: [f64; 3],
    /// Largest distance of a burst reading from the mean, mm (backend captures only; of the
    /// newest touch).
    pub spread_mm: Option<f64>,
    /// Of the newest touch.
    pub source: CaptureSource,
    /// When the newest touch was taken.
    #[schema(value_type = String)]
    pub captured_at: Timestamp,
}

#[derive(Serialize, ToSchema)]
pub struct WrongMarkerView {
    pub failing: Vec<PairDistance>,
    pub suspect: Option<String>,
}

impl From<&SessionState> for SessionView {
    fn from(s: &SessionState) -> Self {
        let markers = s
            .session
            .markers
            .iter()
            .enumerate()
            .map(|(i, m)| MarkerView {
                name: m.name.clone(),
                user_mm: [m.x, m.y, m.z],
                added: s.session.is_added(i),
                capture: s.capture_of(&m.name).map(|c| CaptureView {
                    robot_mm: c.robot_mm,
                    spread_mm: c.spread_mm,
                    source: c.source,
                    captured_at: c.captured_at,
                }),
                touches: s.touch_count(&m.name),
                predicted_robot_mm: s.analysis.prediction(&m.name).map(|p| p.robot_mm.into()),
            })
            .collect();
        Self {
            summary: SessionSummary::from(&s.session),
            markers,
            next_marker: s.next_marker().map(|m| m.name.clone()),
            distance_check: s.analysis.distance_check.clone(),
            wrong_marker: s.analysis.wrong.as_ref().map(|w| WrongMarkerView {
                failing: w.failing.clone(),
                suspect: w.suspect.clone(),
            }),
            expected: s.expected.clone(),
            advice: s.advice.clone(),
            landmarks: s
                .seen()
                .into_iter()
                .map(|seen| SeenView {
                    landmark: seen.marker,
                    seen_id: seen.seen_id,
                    distance_mm: seen.distance_mm,
                    view_angle_deg: seen.view_angle_deg,
                })
                .collect(),
        }
    }
}
