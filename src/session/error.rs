use crate::calib::CalibError;
use crate::failure::{Failure, FailureKind};
use crate::robot::RobotError;
use crate::store::StoreError;

use super::{SessionStatus, Step};

/// Why a session action was refused, in words an operator can act on.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    #[error("calibration session {0} does not exist")]
    NotFound(i64),
    #[error("there is no robot named {0:?}")]
    UnknownRobot(String),
    #[error("there is no station named {0:?}")]
    UnknownStation(String),
    #[error("there is no layout named {0:?}")]
    UnknownLayout(String),
    #[error("marker {marker:?} is not in layout {layout} (its markers: {})", known.join(", "))]
    UnknownMarker {
        marker: String,
        layout: String,
        known: Vec<String>,
    },
    #[error("frame name {0:?} is not valid: use {rule}", rule = super::frame_name_rule())]
    BadFrameName(String),
    #[error("session {id} is at step {at}, not {wanted}: reload the page")]
    WrongStep { id: i64, at: Step, wanted: Step },
    #[error("session {id} was already {} ({at}): nothing was changed", status.as_str())]
    Closed {
        id: i64,
        status: SessionStatus,
        at: String,
    },
    /// An operator acting on a session another user started.
    #[error(
        "session {id} is {operator}'s: only {operator} or a supervisor can see or change it; \
         ask a supervisor to discard it if {operator} cannot go on"
    )]
    NotYourSession { id: i64, operator: String },
    /// The form came from a screen that showed an older revision of the session.
    #[error(
        "your screen was out of date, so nothing was changed: {}. This is the screen as it is now",
        changes.join("; ")
    )]
    StaleScreen { id: i64, changes: Vec<String> },
    #[error("capture every marker first; still missing: {}", missing.join(", "))]
    Incomplete { missing: Vec<String> },
    #[error("capture three markers first: the prediction needs a fit")]
    NeedsPrediction,
    #[error("robot {0} cannot move by command: guide it by hand")]
    CannotMove(String),
    #[error("robot {0} is not the simulator: guide it by hand")]
    NotSimulated(String),
    /// "Do not use" is not overruled by an operator.
    #[error(
        "a red result cannot be accepted by an operator ({headline}): recapture the point the \
         result names, or discard the session and start again"
    )]
    RedVerdict { headline: String },
    /// A supervisor overrules a red verdict only with a reason that is kept with the frame.
    #[error(
        "this result is red ({headline}): a supervisor may accept it only with a written reason \
         (5 to 500 characters), which is stored with the frame version"
    )]
    ReasonNeeded { headline: String },
    /// One robot, one calibration at a time: another session holds the robot.
    #[error(
        "robot {robot} is in use by calibration session {session} ({operator}, since {since}, \
         {captured} of {markers} markers captured): {operator} (or a supervisor) can resume \
         it; a supervisor can discard it"
    )]
    RobotInUse {
        robot: String,
        session: i64,
        operator: String,
        since: String,
        captured: i64,
        markers: usize,
    },
    /// A verification run drives the robot.
    #[error(
        "robot {robot} is busy with verification run {run} (started by {by}, {since}): wait \
         until it ends, or cancel it on its page"
    )]
    RobotVerifying {
        robot: String,
        run: i64,
        by: String,
        since: String,
    },
    /// The tip still rests where another marker was captured.
    #[error(
        "you have not moved to {marker} yet: the robot is where {other} was captured \
         ({distance_mm:.1} mm from it). Move the tip onto {marker}, then capture; if {other} was \
         touched at the wrong place, redo {other}"
    )]
    NotMoved {
        marker: String,
        other: String,
        distance_mm: f64,
    },
    /// Far from where the marker should be: asked before it is stored.
    #[error(
        "{marker} was not stored: the robot is {distance_mm:.1} mm from where {predicted_by} \
         puts it (more than {limit_mm:.1} mm). Check that the tip is on {marker}; if it is \
         (the cart was moved), capture it anyway"
    )]
    FarFromPrediction {
        marker: String,
        distance_mm: f64,
        limit_mm: f64,
        predicted_by: String,
    },
    /// "Touch again" on a marker without a touch to add to.
    #[error(
        "{marker} has no touch to add to yet: capture it first (touch again adds one more \
         touch to a marker's touches)"
    )]
    NotTouchedYet { marker: String },
    /// A marker added to a method whose markers are fixed.
    #[error(
        "a {method} calibration uses its layout's markers only: markers can be added to a \
         best-fit or affine session (a layout of four or more touched markers)"
    )]
    FixedMarkers { method: &'static str },
    #[error(
        "no marker was added: the session has {limit} added markers already, the most one \
         session may add; compute the frame, or touch its markers again"
    )]
    TooManyMarkers { limit: usize },
    #[error(
        "no marker was added: ({x_mm:.1}, {y_mm:.1}) mm is off the table's work area (user x \
         {:.0} to {:.0} mm, y {:.0} to {:.0} mm: the rectangle the markers of every layout \
         span): choose a place within it",
        area.x_min_mm, area.x_max_mm, area.y_min_mm, area.y_max_mm
    )]
    OutsideWorkArea {
        x_mm: f64,
        y_mm: f64,
        area: crate::calib::error_map::WorkArea,
    },
    #[error(
        "no marker was added: ({x_mm:.1}, {y_mm:.1}) mm is {distance_mm:.1} mm from {marker}, \
         and a new marker must be at least {min_mm:.0} mm from every marker (nearer, it adds \
         little that touching {marker} again would not)"
    )]
    TooCloseToMarker {
        x_mm: f64,
        y_mm: f64,
        marker: String,
        distance_mm: f64,
        min_mm: f64,
    },
    #[error("frame {0} does not exist")]
    FrameNotFound(i64),
    /// A compensated transform of a frame without a surface correction.
    #[error("frame {frame_id} has no surface correction: {why}; transform without \"compensated\"")]
    NoSurface { frame_id: i64, why: String },
    #[error("the station's check settings were not changed: {0}")]
    BadCheckSettings(String),
    #[error("the simulator was not bumped: {0}")]
    BadBump(String),
    #[error("the station's target was not changed: {0}")]
    BadTarget(String),
    /// The robot's own approach to the next marker of a re-teach was refused or cut off.
    #[error(
        "the robot stopped on its way to {marker}: {source}. Guide the tip onto {marker} by \
         hand, then capture"
    )]
    ApproachStopped { marker: String, source: RobotError },
    /// A landmark layout on a robot without a camera.
    #[error(
        "layout {layout} places vision landmarks, and robot {robot} has no landmark camera \
         (the simulator's has_camera, or a landmark_topic for ROS): choose a layout of touched \
         markers"
    )]
    NoCamera { robot: String, layout: String },
    /// A touched capture in a landmark session.
    #[error(
        "session {id} sees landmarks: capture {marker} with the camera (its position and \
         orientation), not by touching it"
    )]
    LandmarkSession { id: i64, marker: String },
    /// A landmark capture in a session of touched markers.
    #[error("session {id} (layout {layout}) touches markers: capture positions, not landmarks")]
    TouchedSession { id: i64, layout: String },
    /// The camera reads another landmark's id than the one to capture.
    #[error(
        "the camera sees landmark {seen}, not {marker}: move the camera above {marker}, then \
         capture"
    )]
    WrongLandmark { marker: String, seen: String },
    #[error(transparent)]
    Robot(#[from] RobotError),
    #[error(transparent)]
    Calib(#[from] CalibError),
    #[error(transparent)]
    Store(#[from] StoreError),
}

/// Unknown names and invalid values are 422 as the API documents them (the request is well
/// formed JSON or a well formed form, its content is not valid); the state of the session or
/// the robot refusing an action is a 409.
impl Failure for SessionError {
    fn failure(&self) -> (FailureKind, &'static str) {
        use SessionError as E;
        match self {
            E::Store(store) => store.failure(),
            E::Robot(robot) | E::ApproachStopped { source: robot, .. } => robot.failure(),
            E::Calib(calib) => calib.failure(),
            E::NotFound(_) => (FailureKind::NotFound, "session_not_found"),
            E::NoCamera { .. } => (FailureKind::Unprocessable, "no_camera"),
            E::LandmarkSession { .. } => (FailureKind::Unprocessable, "landmark_session"),
            E::TouchedSession { .. } => (FailureKind::Unprocessable, "touched_session"),
            E::WrongLandmark { .. } => (FailureKind::Conflict, "wrong_landmark"),
            // The simulator's extra actions (its guide) do not exist for a real robot: as for a
            // route that is not there, 404, which the API has always answered. A 409 would tell
            // a client to retry once the state changes, and it never will.
            E::NotSimulated(_) => (FailureKind::NotFound, "not_simulated"),
            E::FrameNotFound(_) => (FailureKind::NotFound, "frame_not_found"),
            E::NoSurface { .. } => (FailureKind::Unprocessable, "no_surface"),
            E::FixedMarkers { .. } => (FailureKind::Unprocessable, "fixed_markers"),
            E::TooManyMarkers { .. } => (FailureKind::Unprocessable, "too_many_markers"),
            E::OutsideWorkArea { .. } => (FailureKind::Unprocessable, "outside_work_area"),
            E::TooCloseToMarker { .. } => (FailureKind::Unprocessable, "too_close"),
            E::BadCheckSettings(_) => (FailureKind::Unprocessable, "bad_check_settings"),
            E::BadBump(_) => (FailureKind::Unprocessable, "bad_bump"),
            E::BadTarget(_) => (FailureKind::Unprocessable, "bad_target"),
            E::UnknownRobot(_) => (FailureKind::Unprocessable, "unknown_robot"),
            E::UnknownStation(_) => (FailureKind::Unprocessable, "unknown_station"),
            E::UnknownLayout(_) => (FailureKind::Unprocessable, "unknown_layout"),
            E::UnknownMarker { .. } => (FailureKind::Unprocessable, "unknown_marker"),
            E::BadFrameName(_) => (FailureKind::Unprocessable, "bad_frame_name"),
            E::WrongStep { .. } => (FailureKind::Conflict, "wrong_step"),
            E::Closed { .. } => (FailureKind::Conflict, "session_closed"),
            E::StaleScreen { .. } => (FailureKind::Conflict, "stale_screen"),
            E::NotYourSession { .. } => (FailureKind::Forbidden, "not_your_session"),
            E::Incomplete { .. } => (FailureKind::Conflict, "incomplete"),
            E::NeedsPrediction => (FailureKind::Conflict, "needs_prediction"),
            E::CannotMove(_) => (FailureKind::Conflict, "cannot_move"),
            E::RobotInUse { .. } => (FailureKind::Conflict, "robot_in_use"),
            E::RedVerdict { .. } => (FailureKind::Conflict, "red_verdict"),
            E::NotMoved { .. } => (FailureKind::Conflict, "not_moved"),
            E::FarFromPrediction { .. } => (FailureKind::Conflict, "far_from_prediction"),
            E::NotTouchedYet { .. } => (FailureKind::Conflict, "not_touched_yet"),
            E::ReasonNeeded { .. } => (FailureKind::Unprocessable, "reason_needed"),
            // The same code as a second verification run on the robot: a run holds it.
            E::RobotVerifying { .. } => (FailureKind::Conflict, "robot_busy"),
        }
    }
}
