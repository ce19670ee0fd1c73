//! Sessions on a landmark layout: instead of touching markers, the wrist camera detects each
//! printed landmark's pose (centre and axes, with its id), and the frame comes from
//! `calib::landmark` (one landmark's pose, or the fit of several). A detection is stored as a
//! capture of its landmark (its centre) with its orientation beside it, so a recapture
//! replaces it like a touched capture, and everything after the fit (verdict, accept, verify,
//! export) is the touched sessions' own.

use nalgebra::{Matrix3, Vector3};

use super::{
    CaptureSource, Context, Edit, FarCapture, SessionError, SessionState, SessionStatus, Step,
    capture_check, check_no_run,
};
use crate::calib::landmark::{
    self, DetectedLandmark, DetectionSigma, LandmarkMethod, PlacedLandmark, Sighting,
};
use crate::calib::{self, Frame, Solution};
use crate::fleet::FleetRobot;
use crate::layouts::{Layout, LayoutKind, Marker};
use crate::store::{CalibSession, LandmarkCaptureRow, LandmarkDetection, NewCapture};

/// How high above a landmark the robot brings the camera by itself, mm: the focus distance
/// fiducial cameras are set up for at the line, and the simulator's default standoff (it
/// sees from half to three times its standoff).
pub const CAMERA_HEIGHT_MM: f64 = 200.0;

/// What a landmark session's captures show: per captured landmark, what the camera saw.
#[derive(Clone, Debug, PartialEq)]
pub struct Seen {
    pub marker: String,
    /// The id the camera read (`None`: the detector does not say).
    pub seen_id: Option<String>,
    /// Camera to landmark, mm.
    pub distance_mm: Option<f64>,
    /// Between the camera's line of sight and the landmark's normal, degrees.
    pub view_angle_deg: Option<f64>,
}

impl From<&LandmarkCaptureRow> for Seen {
    fn from(row: &LandmarkCaptureRow) -> Self {
        Self {
            marker: row.marker.clone(),
            seen_id: row.detection.seen_id.clone(),
            distance_mm: row.detection.distance_mm,
            view_angle_deg: row.detection.view_angle_deg,
        }
    }
}

/// Where a detection comes from: the robot's own camera, with how it saw the landmark, or
/// the line's vision system through the API.
#[derive(Clone, Copy)]
enum Origin {
    Camera {
        distance_mm: f64,
        view_angle_deg: f64,
    },
    Sent,
}

impl Origin {
    fn source(self) -> CaptureSource {
        match self {
            Origin::Camera { .. } => CaptureSource::Backend,
            Origin::Sent => CaptureSource::Manual,
        }
    }

    fn distance_mm(self) -> Option<f64> {
        match self {
            Origin::Camera { distance_mm, .. } => Some(distance_mm),
            Origin::Sent => None,
        }
    }

    fn view_angle_deg(self) -> Option<f64> {
        match self {
            Origin::Camera { view_angle_deg, .. } => Some(view_angle_deg),
            Origin::Sent => None,
        }
    }
}

/// A landmark layout needs a robot with a camera; said before the session starts.
pub(super) fn check_robot_sees(layout: &Layout, robot: &FleetRobot) -> Result<(), SessionError> {
    if layout.kind == LayoutKind::Landmarks && !robot.backend.capabilities().landmarks {
        return Err(SessionError::NoCamera {
            robot: robot.settings.name.clone(),
            layout: layout.name.clone(),
        });
    }
    Ok(())
}

/// A touched capture is refused in a landmark session: its fit needs orientations.
pub(super) fn check_touched(session: &CalibSession, marker: &str) -> Result<(), SessionError> {
    match session.method.landmark() {
        Some(_) => Err(SessionError::LandmarkSession {
            id: session.id,
            marker: marker.into(),
        }),
        None => Ok(()),
    }
}

/// Where the layout puts a landmark.
fn placed(marker: &Marker) -> PlacedLandmark {
    PlacedLandmark::along_x(&marker.name, marker.user_mm())
}

/// The captured landmarks in layout order, as the core takes them.
fn sightings(state: &SessionState) -> Vec<Sighting> {
    state
        .session
        .markers
        .iter()
        .filter_map(|m| {
            let capture = state.capture_of(&m.name)?;
            let seen = state
                .landmarks
                .iter()
                .find(|l| l.capture_id == capture.id)?;
            Some(Sighting {
                placed: placed(m),
                detected: DetectedLandmark {
                    id: seen.detection.seen_id.clone(),
                    position_mm: Vector3::from(capture.robot_mm),
                    rotation: Matrix3::from_fn(|r, c| seen.detection.rotation[r][c]),
                },
                sigma: DetectionSigma::default(),
            })
        })
        .collect()
}

/// The fit of a landmark session; every landmark must be captured with its detection.
pub(super) fn solve(
    state: &SessionState,
    method: LandmarkMethod,
    limits: &calib::Limits,
) -> Result<Solution, SessionError> {
    let sightings = sightings(state);
    let missing: Vec<String> = state
        .session
        .markers
        .iter()
        .filter(|m| !sightings.iter().any(|s| s.placed.id == m.name))
        .map(|m| m.name.clone())
        .collect();
    if !missing.is_empty() {
        return Err(SessionError::Incomplete { missing });
    }
    Ok(landmark::landmark_solution(method, &sightings, limits)?)
}

/// The frame the landmarks captured so far give (one landmark's pose is a whole frame), to
/// find the others.
fn frame_so_far(state: &SessionState, limits: &calib::Limits) -> Option<Frame> {
    let sightings = sightings(state);
    let method = match sightings.len() {
        0 => return None,
        1 => LandmarkMethod::SingleLandmark,
        _ => LandmarkMethod::MultiLandmark,
    };
    landmark::solve_landmarks(method, &sightings, limits)
        .ok()
        .map(|fit| fit.frame)
}

impl Context<'_> {
    /// The captures' detections of a session (none for a touched one).
    pub(super) async fn landmark_rows(
        &self,
        session: &CalibSession,
    ) -> Result<Vec<LandmarkCaptureRow>, SessionError> {
        if session.method.landmark().is_none() {
            return Ok(Vec::new());
        }
        Ok(self.store.active_landmark_captures(session.id).await?)
    }

    /// On the simulator, confirming the placement lays the printed landmarks where the
    /// layout puts them (at the line, the operator does).
    pub(super) fn place_on_simulator(&self, session: &CalibSession) -> Result<(), SessionError> {
        if session.method.landmark().is_none() {
            return Ok(());
        }
        if let Some(sim) = self.robot(&session.robot)?.backend.sim() {
            for marker in &session.markers {
                sim.place_landmark(&placed(marker));
            }
        }
        Ok(())
    }

    /// Captures `marker` from the robot's camera: one detection, refused while the robot
    /// moves, when the camera reads another landmark's id, or at another landmark's place.
    pub async fn capture_landmark(
        &self,
        edit: Edit,
        id: i64,
        marker: &str,
        far: FarCapture,
    ) -> Result<SessionState, SessionError> {
        let session = self.landmark_session_at_capture(id, edit, marker).await?;
        let robot = self.robot(&session.robot)?;
        check_no_run(self.store, &session.robot).await?;
        // The simulator's table is rebuilt at a restart: lay the landmarks again.
        self.place_on_simulator(&session)?;
        let detected = robot.backend.detect_landmark().await?;
        let camera = robot.backend.tcp().await?.position_mm;
        let sight = detected.position_mm - camera;
        let normal = detected.rotation.column(2).into_owned();
        let origin = Origin::Camera {
            distance_mm: sight.norm(),
            view_angle_deg: (-sight).angle(&normal).to_degrees(),
        };
        self.store_detection(edit, id, marker, &detected, origin, far)
            .await
    }

    /// Records a detection made elsewhere (the line's own vision system, through the API)
    /// under the same rules as one from the robot's camera.
    pub async fn capture_landmark_detection(
        &self,
        edit: Edit,
        id: i64,
        marker: &str,
        detected: &DetectedLandmark,
        far: FarCapture,
    ) -> Result<SessionState, SessionError> {
        self.landmark_session_at_capture(id, edit, marker).await?;
        self.store_detection(edit, id, marker, detected, Origin::Sent, far)
            .await
    }

    async fn store_detection(
        &self,
        edit: Edit,
        id: i64,
        marker: &str,
        detected: &DetectedLandmark,
        origin: Origin,
        far: FarCapture,
    ) -> Result<SessionState, SessionError> {
        if let Some(seen) = detected.id.as_ref().filter(|seen| *seen != marker) {
            return Err(SessionError::WrongLandmark {
                marker: marker.into(),
                seen: seen.clone(),
            });
        }
        let state = self.state(id).await?;
        // The core's own checks of a sighting (finite, a proper rotation), before it is kept.
        let marker_at = state.marker(marker)?;
        landmark::single_landmark(&Sighting {
            placed: placed(marker_at),
            detected: detected.clone(),
            sigma: DetectionSigma::default(),
        })?;
        let limit_mm = self.settings.thresholds.far_from_prediction_mm;
        capture_check::vet(&state, marker, &detected.position_mm, limit_mm, far)?;
        let p = detected.position_mm;
        let r = detected.rotation;
        self.store
            .insert_landmark_capture(
                NewCapture {
                    session_id: id,
                    marker,
                    robot_mm: [p.x, p.y, p.z],
                    spread_mm: None,
                    burst_json: None,
                    source: origin.source(),
                    edit: edit.into(),
                },
                &LandmarkDetection {
                    seen_id: detected.id.clone(),
                    rotation: std::array::from_fn(|row| std::array::from_fn(|col| r[(row, col)])),
                    distance_mm: origin.distance_mm(),
                    view_angle_deg: origin.view_angle_deg(),
                },
            )
            .await?;
        tracing::info!(session = id, marker, "landmark captured");
        self.state(id).await
    }

    /// Simulator only: stands in for hand guiding the camera over a landmark.
    pub async fn guide_camera_to(&self, id: i64, marker: &str) -> Result<(), SessionError> {
        let session = self.open_at(id, Step::Capture, None).await?;
        let user = super::find_marker(&session, marker)?.user_mm();
        let sim = self
            .robot(&session.robot)?
            .backend
            .sim()
            .ok_or_else(|| SessionError::NotSimulated(session.robot.clone()))?;
        self.place_on_simulator(&session)?;
        sim.guide_camera_above(user).await?;
        Ok(())
    }

    /// Where the robot can, brings the camera above the next landmark by itself: from the
    /// first landmark on (one landmark's pose already places the others), or from the
    /// frame's previous version before. Returns that landmark; `None` when there is nothing
    /// to go by, the robot cannot move, or every landmark is captured.
    pub async fn approach_next_landmark(&self, id: i64) -> Result<Option<String>, SessionError> {
        let state = self.state(id).await?;
        let session = &state.session;
        if session.method.landmark().is_none()
            || session.status != SessionStatus::Open
            || session.step != Step::Capture
        {
            return Ok(None);
        }
        let robot = self.robot(&session.robot)?;
        if !robot.backend.capabilities().can_move {
            return Ok(None);
        }
        let Some(next) = state.next_marker() else {
            return Ok(None);
        };
        let frame = match frame_so_far(&state, &self.limits()) {
            Some(frame) => frame,
            None => match self.previous_frame(session).await? {
                Some((_, previous)) => previous,
                None => return Ok(None),
            },
        };
        check_no_run(self.store, &session.robot).await?;
        let above = next.user_mm() + Vector3::new(0.0, 0.0, CAMERA_HEIGHT_MM);
        robot
            .backend
            .move_linear(frame.to_robot(&above), robot.settings.approach_speed_mm_s)
            .await
            .map_err(|source| SessionError::ApproachStopped {
                marker: next.name.clone(),
                source,
            })?;
        tracing::info!(session = id, landmark = %next.name, "camera brought above the next landmark");
        Ok(Some(next.name.clone()))
    }

    /// The session, open at Capture, a landmark session, the editor's, and `marker` in it.
    async fn landmark_session_at_capture(
        &self,
        id: i64,
        edit: Edit,
        marker: &str,
    ) -> Result<CalibSession, SessionError> {
        let session = self.open_at(id, Step::Capture, Some(edit)).await?;
        if session.method.landmark().is_none() {
            return Err(SessionError::TouchedSession {
                id,
                layout: session.layout_name.clone(),
            });
        }
        super::find_marker(&session, marker)?;
        Ok(session)
    }
}

impl SessionState {
    /// What the camera saw of each captured landmark, in capture order.
    pub fn seen(&self) -> Vec<Seen> {
        self.landmarks.iter().map(Seen::from).collect()
    }
}
