//! Calibration sessions, as the wizard and the REST API drive them: start, placement,
//! captures (with the distance check at capture time and predictions from three captures on),
//! the fit and its verdict, accept (a new immutable frame version) or discard, and the time
//! of each step. Everything is stored as it happens, so a session survives a reload, a lost
//! tablet and a server restart. The web layer only parses input and renders what this returns.

mod added_markers;
mod analysis;
mod approach;
mod capture_check;
mod check;
mod error;
mod forecast;
mod judgement;
mod landmarks;
mod live_forecast;
mod sim_bump;
mod surface;
mod targets;
mod timing;
mod touches;
mod verdict;

use nalgebra::Vector3;

use crate::calib::{self, Method, Point, Solution};
use crate::config::Settings;
use crate::fleet::{Fleet, FleetRobot};
use crate::layouts::{self, Layout, LayoutKind, Marker};
use crate::robot::BurstSpec;
use crate::store::{
    CalibSession, CaptureRow, FrameVersion, LandmarkCaptureRow, NewCalibSession, NewCapture,
    SessionChange, Store,
};
use crate::text;

pub use crate::calib::advice::{Action, Advice};
pub use crate::kinds::{CaptureSource, SessionStatus, Step};
use crate::kinds::{ChangeKind, Role, Timestamp};
pub use analysis::{CaptureAnalysis, PredictedBy, Prediction, PreviousFrame, WrongMarker};
pub use capture_check::{FarCapture, SAME_PLACE_MM};
pub use check::{CHECK_TOLERANCE_X_RP, CheckRequest, CheckSubject, deviation_in_user_axes};
pub use error::SessionError;
pub use forecast::LayoutForecast;
pub use landmarks::{CAMERA_HEIGHT_MM, Seen};
pub use live_forecast::LiveForecast;
pub use targets::{LayoutReach, TARGET_MAX_MM, TargetAdvice};
pub use timing::{StepDuration, StepTimes};
pub use touches::Touch;
pub use verdict::{Level, Verdict};

/// A start time older than this is not believed (a stale Start form).
const MAX_START_STEP: chrono::Duration = chrono::Duration::hours(2);

/// What the session functions work with; borrowed from the server's state.
#[derive(Clone, Copy)]
pub struct Context<'a> {
    pub store: &'a Store,
    pub settings: &'a Settings,
    pub fleet: &'a Fleet,
}

pub struct StartRequest<'a> {
    pub robot: &'a str,
    pub station: &'a str,
    pub frame_name: &'a str,
    pub layout: &'a str,
    /// When the Start screen was opened, for the Start step's time.
    pub start_opened_at: Option<Timestamp>,
}

/// Who changes a session (the user and their role) and the revision their screen showed
/// (`None`: not checked, for callers that hold no screen, such as the REST API). An operator
/// changes only their own sessions; a supervisor or an admin any session, on the record.
#[derive(Clone, Copy, Debug)]
pub struct Edit {
    pub by: i64,
    pub role: Role,
    pub seen: Option<i64>,
}

impl From<Edit> for crate::store::Edit {
    fn from(edit: Edit) -> Self {
        crate::store::Edit {
            by: edit.by,
            seen: edit.seen,
        }
    }
}

/// Who accepts a result, and why, when the verdict is red.
#[derive(Clone, Copy, Debug)]
pub struct Acceptor<'a> {
    pub user_id: i64,
    pub role: Role,
    /// Required of a supervisor accepting a red result; ignored otherwise.
    pub reason: Option<&'a str>,
    /// The revision the accepting screen showed (`None`: not checked).
    pub seen: Option<i64>,
}

/// A session with its active captures and what they show so far.
pub struct SessionState {
    pub session: CalibSession,
    /// One row per captured marker: the mean of its touches ([`Touch`]).
    pub captures: Vec<CaptureRow>,
    /// A landmark session: the detection of each active capture (empty for touched ones).
    pub landmarks: Vec<LandmarkCaptureRow>,
    /// Every touch the fit uses, oldest first.
    pub touches: Vec<CaptureRow>,
    pub analysis: CaptureAnalysis,
    /// What the captures so far say the finished calibration will give (from four on).
    pub expected: Option<LiveForecast>,
    /// From the fourth touch: compute now, or which marker to touch next.
    pub advice: Option<Advice>,
}

impl SessionState {
    pub fn capture_of(&self, marker: &str) -> Option<&CaptureRow> {
        self.captures.iter().find(|c| c.marker == marker)
    }

    /// The first marker of the layout that has no capture yet.
    pub fn next_marker(&self) -> Option<&Marker> {
        self.session
            .markers
            .iter()
            .find(|m| self.capture_of(&m.name).is_none())
    }

    pub fn marker(&self, name: &str) -> Result<&Marker, SessionError> {
        find_marker(&self.session, name)
    }
}

/// The result screen's content.
pub struct SessionResult {
    pub state: SessionState,
    pub solution: Solution,
    pub verdict: Verdict,
    /// The active frame for the same robot, station and frame name, and how far the new fit
    /// moved from it.
    pub previous: Option<ChangeFromActive>,
    pub times: StepTimes,
    /// The repeatability the verdict compares with, mm: the robot's newest reference run, or
    /// its configured value while it has none.
    pub reference_rp_mm: f64,
    /// Where `reference_rp_mm` comes from, in words for the result screen.
    pub reference_source: String,
}

/// How far a new fit is from the active frame of its robot, station and name.
pub struct ChangeFromActive {
    pub frame: FrameVersion,
    pub change: calib::FrameDelta,
    /// Beyond a drift threshold ([`crate::config::Thresholds::moved_or_bumped`], the rule
    /// `/drift` applies too): the cobot or the table was moved or bumped.
    pub moved_or_bumped: bool,
}

impl<'a> Context<'a> {
    /// A layout by name: the built-ins, then supervisors' custom layouts.
    pub async fn layout(&self, name: &str) -> Result<Layout, SessionError> {
        if let Some(layout) = layouts::builtin_named(name) {
            return Ok(layout);
        }
        self.store
            .custom_layout(name)
            .await?
            .ok_or_else(|| SessionError::UnknownLayout(name.into()))
    }

    pub async fn layouts(&self) -> Result<Vec<Layout>, SessionError> {
        let mut all = layouts::builtin();
        all.extend(self.store.custom_layouts().await?);
        Ok(all)
    }

    pub fn robot(&self, name: &str) -> Result<&'a FleetRobot, SessionError> {
        self.fleet
            .get(name)
            .ok_or_else(|| SessionError::UnknownRobot(name.into()))
    }

    /// Starts a session; it stands at Placement. Refused while the robot has an open session
    /// or a verification run: captures from two jobs on one robot would mix.
    pub async fn start(&self, user_id: i64, req: StartRequest<'_>) -> Result<i64, SessionError> {
        let robot = self.robot(req.robot)?;
        if self.settings.station(req.station).is_none() {
            return Err(SessionError::UnknownStation(req.station.into()));
        }
        let frame_name = req.frame_name.trim();
        if !is_valid_frame_name(frame_name) {
            return Err(SessionError::BadFrameName(req.frame_name.into()));
        }
        let layout = self.layout(req.layout).await?;
        landmarks::check_robot_sees(&layout, robot)?;
        let method = method_for(&layout);
        let now = Timestamp::now();
        let opened = req
            .start_opened_at
            .filter(|t| *t <= now && now - *t <= MAX_START_STEP)
            .unwrap_or(now);
        // The check and the insert are one step: held until the session exists.
        let _claim = self.fleet.claim(req.robot).await;
        check_robot_free(self.store, req.robot).await?;
        let id = self
            .store
            .create_calib_session(NewCalibSession {
                robot: req.robot,
                station: req.station,
                frame_name,
                layout_name: &layout.name,
                markers: &layout.markers,
                method,
                operator_id: user_id,
                start_opened_at: opened,
            })
            .await?;
        tracing::info!(session = id, robot = req.robot, layout = %layout.name, "session started");
        Ok(id)
    }

    pub async fn session(&self, id: i64) -> Result<CalibSession, SessionError> {
        self.store
            .calib_session(id)
            .await?
            .ok_or(SessionError::NotFound(id))
    }

    /// The session with its active captures, distance check and predictions.
    pub async fn state(&self, id: i64) -> Result<SessionState, SessionError> {
        let session = self.session(id).await?;
        let touches = self.store.active_touches(id).await?;
        let captures = touches::per_marker(&touches);
        let previous = self.previous_frame(&session).await?;
        let analysis = CaptureAnalysis::new(
            &session.markers,
            &captures,
            &self.limits(),
            self.settings.thresholds.distance_tolerance_mm,
            previous.as_ref().map(|(version, frame)| PreviousFrame {
                frame,
                version: version.version,
            }),
        );
        let expected = self.live_forecast(&session, &touches).await?;
        let advice = match &expected {
            Some(expected) => self.advice(&session, &touches, expected).await?,
            None => None,
        };
        let landmarks = self.landmark_rows(&session).await?;
        Ok(SessionState {
            session,
            captures,
            landmarks,
            touches,
            analysis,
            expected,
            advice,
        })
    }

    /// The active frame of the session's robot, station and frame name, other than the one
    /// the session made: what the new fit replaces, and what predicts its markers.
    async fn previous_frame(
        &self,
        session: &CalibSession,
    ) -> Result<Option<(FrameVersion, calib::Frame)>, SessionError> {
        let active = self
            .store
            .active_frame(&session.robot, &session.station, &session.frame_name)
            .await?
            .filter(|frame| Some(frame.id) != session.frame_version_id);
        Ok(active.and_then(|version| {
            let stored = nalgebra::Matrix4::from_fn(|r, c| version.matrix[r][c]);
            let frame = calib::Frame::from_matrix(&stored).ok()?;
            Some((version, frame))
        }))
    }

    /// The operator confirmed that the markers are placed as drawn.
    pub async fn confirm_placement(&self, edit: Edit, id: i64) -> Result<(), SessionError> {
        self.step_change(edit, id, Step::Placement, Step::Capture)
            .await?;
        self.place_on_simulator(&self.session(id).await?)
    }

    /// Captures `marker` from the robot: a burst, refused while the robot moves, at another
    /// marker's place, or (unless confirmed) far from where the marker is predicted (for a
    /// touch again: from its touches so far).
    pub async fn capture_from_robot(
        &self,
        edit: Edit,
        id: i64,
        (marker, touch): (&str, Touch),
        far: FarCapture,
    ) -> Result<SessionState, SessionError> {
        let session = self.open_at(id, Step::Capture, Some(edit)).await?;
        find_marker(&session, marker)?;
        let robot = self.robot(&session.robot)?;
        // A run's poses are not a marker (sessions opened before one robot, one job).
        check_no_run(self.store, &session.robot).await?;
        let capture = robot.backend.capture(BurstSpec::default()).await?;
        self.vet_capture(id, (marker, touch), &capture.position_mm, far)
            .await?;
        let burst_json = serde_json::to_string(&capture.readings).ok();
        let p = capture.position_mm;
        touches::store_touch(
            self.store,
            touch,
            NewCapture {
                session_id: id,
                marker,
                robot_mm: [p.x, p.y, p.z],
                spread_mm: Some(capture.spread_mm),
                burst_json,
                source: CaptureSource::Backend,
                edit: edit.into(),
            },
        )
        .await?;
        tracing::info!(session = id, marker, ?touch, "captured from the robot");
        self.state(id).await
    }

    /// Records a robot position measured elsewhere (typed in, or sent by the API), mm, under
    /// the same rules as a capture from the robot.
    pub async fn capture_manual(
        &self,
        edit: Edit,
        id: i64,
        (marker, touch): (&str, Touch),
        robot_mm: [f64; 3],
        far: FarCapture,
    ) -> Result<SessionState, SessionError> {
        let session = self.open_at(id, Step::Capture, Some(edit)).await?;
        find_marker(&session, marker)?;
        self.vet_capture(id, (marker, touch), &Vector3::from(robot_mm), far)
            .await?;
        touches::store_touch(
            self.store,
            touch,
            NewCapture {
                session_id: id,
                marker,
                robot_mm,
                spread_mm: None,
                burst_json: None,
                source: CaptureSource::Manual,
                edit: edit.into(),
            },
        )
        .await?;
        self.state(id).await
    }

    /// The checks a capture passes before it is stored: the core's limits, then
    /// [`capture_check::vet`] against the session's captures and predictions (a touch again:
    /// against the marker's touches so far).
    async fn vet_capture(
        &self,
        id: i64,
        (marker, touch): (&str, Touch),
        robot_mm: &Vector3<f64>,
        far: FarCapture,
    ) -> Result<(), SessionError> {
        check_position(marker, robot_mm)?;
        let state = self.state(id).await?;
        landmarks::check_touched(&state.session, marker)?;
        let limit_mm = self.settings.thresholds.far_from_prediction_mm;
        match touch {
            Touch::Replace => capture_check::vet(&state, marker, robot_mm, limit_mm, far),
            Touch::Again => touches::vet_again(&state, marker, robot_mm, limit_mm, far),
        }
    }

    /// Simulator only: stands in for hand guiding the tip onto the marker.
    pub async fn guide_to_marker(&self, id: i64, marker: &str) -> Result<(), SessionError> {
        let session = self.open_at(id, Step::Capture, None).await?;
        let user = find_marker(&session, marker)?.user_mm();
        let robot = self.robot(&session.robot)?;
        let sim = robot
            .backend
            .sim()
            .ok_or_else(|| SessionError::NotSimulated(session.robot.clone()))?;
        sim.guide_to_marker(user).await?;
        Ok(())
    }

    /// Sends the robot to its approach height above the predicted marker position.
    pub async fn move_near_marker(&self, id: i64, marker: &str) -> Result<(), SessionError> {
        let state = self.state(id).await?;
        if state.session.status != SessionStatus::Open || state.session.step != Step::Capture {
            return Err(wrong_step(&state.session, Step::Capture));
        }
        let user = state.marker(marker)?.user_mm();
        let robot = self.robot(&state.session.robot)?;
        if !robot.backend.capabilities().can_move {
            return Err(SessionError::CannotMove(state.session.robot.clone()));
        }
        let fit = state
            .analysis
            .fit
            .as_ref()
            .ok_or(SessionError::NeedsPrediction)?;
        let height = robot.settings.approach_height_mm;
        let target = fit.to_robot(&(user + Vector3::new(0.0, 0.0, height)));
        robot
            .backend
            .move_linear(target, robot.settings.approach_speed_mm_s)
            .await?;
        Ok(())
    }

    /// Every marker captured: fit, store the fit, go to the Result step.
    pub async fn finish_capture(&self, edit: Edit, id: i64) -> Result<(), SessionError> {
        self.open_at(id, Step::Capture, Some(edit)).await?;
        let state = self.state(id).await?;
        let solution = self.solve(&state)?;
        let json = serde_json::json!({
            "method": solution.method,
            "frame": solution.frame,
            "quality": solution.quality,
        });
        let (reference_rp_mm, _) = self.reference(&state.session.robot).await?;
        let verdict = self.verdict(&state, &solution, reference_rp_mm);
        self.store
            .insert_solution(id, solution.method, &json.to_string(), &to_json(&verdict)?)
            .await?;
        self.step_change(edit, id, Step::Capture, Step::Result)
            .await
    }

    /// From the result back to capturing (to recapture an outlier).
    pub async fn back_to_capture(&self, edit: Edit, id: i64) -> Result<(), SessionError> {
        self.step_change(edit, id, Step::Result, Step::Capture)
            .await
    }

    pub async fn result(&self, id: i64) -> Result<SessionResult, SessionError> {
        let state = self.state(id).await?;
        let solution = self.solve(&state)?;
        let session = &state.session;
        let (reference_rp_mm, reference_source) = self.reference(&session.robot).await?;
        let verdict = self.verdict(&state, &solution, reference_rp_mm);
        let thresholds = &self.settings.thresholds;
        let previous = self.previous_frame(session).await?.map(|(frame, old)| {
            let change = old.difference(&solution.frame);
            ChangeFromActive {
                moved_or_bumped: thresholds.moved_or_bumped(&change),
                frame,
                change,
            }
        });
        let times = StepTimes::new(&self.store.step_times(id).await?, Timestamp::now());
        Ok(SessionResult {
            state,
            solution,
            verdict,
            previous,
            times,
            reference_rp_mm,
            reference_source,
        })
    }

    /// Accepts the fit: a new immutable frame version, active for its robot, station and name.
    /// A red verdict ("do not use") is refused to an operator; a supervisor may accept it with
    /// a written reason, stored with the version.
    pub async fn accept(&self, by: Acceptor<'_>, id: i64) -> Result<i64, SessionError> {
        let edit = Edit {
            by: by.user_id,
            role: by.role,
            seen: by.seen,
        };
        self.open_at(id, Step::Result, Some(edit)).await?;
        let result = self.result(id).await?;
        let state = &result.state;
        let red_override_reason = if result.verdict.level == Level::Red {
            let headline = result.verdict.headline.clone();
            if by.role < Role::Supervisor {
                return Err(SessionError::RedVerdict { headline });
            }
            let reason = by.reason.and_then(|r| text::check_text(r, 500).ok());
            match reason {
                Some(reason) if reason.chars().count() >= 5 => Some(reason),
                _ => return Err(SessionError::ReasonNeeded { headline }),
            }
        } else {
            None
        };
        let solution = &result.solution;
        let quality_json = to_json(&solution.quality)?;
        let frame_id = self
            .store
            .accept_calib_session(crate::store::NewFrameVersion {
                session_id: id,
                matrix: solution.frame.rows(),
                method: solution.method,
                points: state.captures.len() as i64,
                rms_mm: Some(solution.quality.rms_mm),
                quality_json: &quality_json,
                edit: edit.into(),
                red_override_reason,
                verdict_json: &to_json(&result.verdict)?,
            })
            .await?;
        tracing::info!(
            session = id,
            frame_version = frame_id,
            overruled_red = red_override_reason.is_some(),
            "frame accepted"
        );
        Ok(frame_id)
    }

    pub async fn discard(&self, edit: Edit, id: i64) -> Result<(), SessionError> {
        let session = self.session(id).await?;
        check_seen(self.store, &session, edit.seen).await?;
        if session.status != SessionStatus::Open {
            return Err(closed(&session));
        }
        check_owner(&session, edit)?;
        self.store.discard_calib_session(id, edit.into()).await?;
        tracing::info!(session = id, "session discarded");
        Ok(())
    }

    /// The core's limits with the configured distance tolerance (the API's `solve` uses them too).
    pub fn limits(&self) -> calib::Limits {
        calib::Limits {
            distance_tolerance_mm: self.settings.thresholds.distance_tolerance_mm,
            ..calib::Limits::default()
        }
    }

    /// Fits the session's method to every touch in force. While capturing, every marker must
    /// be captured, unless the advice says the station's target is reached already.
    fn solve(&self, state: &SessionState) -> Result<Solution, SessionError> {
        let missing: Vec<String> = state
            .session
            .markers
            .iter()
            .filter(|m| state.capture_of(&m.name).is_none())
            .map(|m| m.name.clone())
            .collect();
        let reached = matches!(&state.advice, Some(a) if a.action == Action::Compute);
        if !missing.is_empty() && state.session.step == Step::Capture && !reached {
            return Err(SessionError::Incomplete { missing });
        }
        if let Some(method) = state.session.method.landmark() {
            return landmarks::solve(state, method, &self.limits());
        }
        let points = touches::touch_points(&state.session.markers, &state.touches);
        Ok(calib::touches::solve_touched(
            state.session.method,
            &points,
            &self.limits(),
        )?)
    }

    /// The session, when it is open at `step` and, for an `edit`, still at the revision its
    /// screen showed and the editor's to change.
    async fn open_at(
        &self,
        id: i64,
        step: Step,
        edit: Option<Edit>,
    ) -> Result<CalibSession, SessionError> {
        let session = self.session(id).await?;
        if let Some(edit) = edit {
            check_seen(self.store, &session, edit.seen).await?;
            if session.status == SessionStatus::Open {
                check_owner(&session, edit)?;
            }
        }
        if session.status != SessionStatus::Open || session.step != step {
            return Err(wrong_step(&session, step));
        }
        Ok(session)
    }

    async fn step_change(
        &self,
        edit: Edit,
        id: i64,
        from: Step,
        to: Step,
    ) -> Result<(), SessionError> {
        let session = self.open_at(id, from, Some(edit)).await?;
        self.store
            .change_step(session.id, from, to, edit.into())
            .await?;
        Ok(())
    }

    /// What a screen that showed revision `seen` of session `id` missed, as the refusal of
    /// its change says it; `None` when the session has not changed since.
    pub async fn stale_screen(
        &self,
        id: i64,
        seen: i64,
    ) -> Result<Option<SessionError>, SessionError> {
        let session = self.session(id).await?;
        Ok(check_seen(self.store, &session, Some(seen)).await.err())
    }
}

/// Refuses when an open session or a live verification run holds the robot; call it while
/// holding the robot's claim ([`Fleet::claim`]), and start the new work before letting go.
pub async fn check_robot_free(store: &Store, robot: &str) -> Result<(), SessionError> {
    if let Some((open, captured)) = store.open_calib_session_of_robot(robot).await? {
        return Err(SessionError::RobotInUse {
            robot: robot.into(),
            session: open.id,
            operator: open.operator_name,
            since: open.created_at.date_time().to_string(),
            captured,
            markers: open.markers.len(),
        });
    }
    check_no_run(store, robot).await
}

/// Refuses while a verification run drives the robot, naming it, who started it and when.
async fn check_no_run(store: &Store, robot: &str) -> Result<(), SessionError> {
    let Some(run) = store.live_verification_run_of_robot(robot).await? else {
        return Ok(());
    };
    let by = store
        .user_by_id(run.created_by)
        .await?
        .map_or_else(|| format!("user {}", run.created_by), |u| u.name);
    Err(SessionError::RobotVerifying {
        robot: robot.into(),
        run: run.id,
        by,
        since: run.created_at.date_time().to_string(),
    })
}

/// Three touched markers are the pendant method (origin, +X, XY side), more are fitted by
/// least squares; one landmark's pose is the frame, more landmarks are fitted together.
fn method_for(layout: &Layout) -> Method {
    match (layout.kind, layout.markers.len()) {
        (LayoutKind::Touched, 3) => Method::ThreePoint,
        (LayoutKind::Touched, _) => Method::BestFit,
        (LayoutKind::Landmarks, 1) => Method::SingleLandmark,
        (LayoutKind::Landmarks, _) => Method::MultiLandmark,
    }
}

/// The limits every fit applies (finite, within the core's coordinate range), applied when a
/// position is captured, so a capture the fit would refuse is never stored.
fn check_position(marker: &str, robot_mm: &Vector3<f64>) -> Result<(), SessionError> {
    Ok(calib::check_vector(
        &format!("{marker} robot position"),
        robot_mm,
    )?)
}

/// A stored document (a quality report, a verdict) as JSON.
fn to_json(value: &impl serde::Serialize) -> Result<String, SessionError> {
    serde_json::to_string(value)
        .map_err(|e| SessionError::Store(crate::store::StoreError::Corrupt(e.to_string())))
}

fn find_marker<'s>(session: &'s CalibSession, name: &str) -> Result<&'s Marker, SessionError> {
    session
        .markers
        .iter()
        .find(|m| m.name == name)
        .ok_or_else(|| SessionError::UnknownMarker {
            marker: name.into(),
            layout: session.layout_name.clone(),
            known: session.markers.iter().map(|m| m.name.clone()).collect(),
        })
}

fn wrong_step(session: &CalibSession, wanted: Step) -> SessionError {
    if session.status != SessionStatus::Open {
        closed(session)
    } else {
        SessionError::WrongStep {
            id: session.id,
            at: session.step,
            wanted,
        }
    }
}

fn closed(session: &CalibSession) -> SessionError {
    SessionError::Closed {
        id: session.id,
        status: session.status,
        at: session.updated_at.date_time().to_string(),
    }
}

/// An operator sees and changes only the sessions they started; supervisors and admins (and
/// the tokens admins create) any session, each change recorded with who made it.
pub fn check_owner(session: &CalibSession, edit: Edit) -> Result<(), SessionError> {
    if edit.role < Role::Supervisor && edit.by != session.operator_id {
        return Err(SessionError::NotYourSession {
            id: session.id,
            operator: session.operator_name.clone(),
        });
    }
    Ok(())
}

/// Refuses a change from a screen that showed an older revision, saying what changed since.
async fn check_seen(
    store: &Store,
    session: &CalibSession,
    seen: Option<i64>,
) -> Result<(), SessionError> {
    match seen {
        Some(seen) if seen != session.revision => {
            let changes = store.session_changes_since(session.id, seen).await?;
            Err(SessionError::StaleScreen {
                id: session.id,
                changes: if changes.is_empty() {
                    vec![format!(
                        "the session is at revision {}, this screen showed {seen}",
                        session.revision
                    )]
                } else {
                    changes.iter().map(describe_change).collect()
                },
            })
        }
        _ => Ok(()),
    }
}

/// One change in the words of the stale-screen message: "P3 was captured by anna at 10:02".
fn describe_change(change: &SessionChange) -> String {
    let what = match (change.change, &change.marker, change.step) {
        (ChangeKind::Captured, Some(marker), _) => format!("{marker} was captured"),
        (ChangeKind::MarkerAdded, Some(marker), _) => format!("marker {marker} was added"),
        (ChangeKind::Step, _, Some(Step::Result)) => "the frame was computed".to_string(),
        (ChangeKind::Step, _, Some(step)) => format!("the session went to {}", step.title()),
        (ChangeKind::Accepted, ..) => "the frame was accepted".to_string(),
        (ChangeKind::Discarded, ..) => "the session was discarded".to_string(),
        _ => "the session changed".to_string(),
    };
    format!(
        "{what} on another screen by {} at {}",
        change.changed_by_name,
        change.changed_at.time()
    )
}

/// Frame names appear in exports and vendor programs: a [`text::is_name`] of this length.
const FRAME_NAME_MAX: usize = 40;

/// What a frame name may be, in the words the Start screen and the refusal use.
pub fn frame_name_rule() -> String {
    format!("{}, e.g. table-A", text::name_rule(FRAME_NAME_MAX))
}

fn is_valid_frame_name(name: &str) -> bool {
    text::is_name(name, FRAME_NAME_MAX)
}

/// The fitted points of a session, for callers that show them (result drawing).
pub fn fitted_points(state: &SessionState) -> Vec<Point> {
    analysis::points(&state.session.markers, &state.captures)
}
