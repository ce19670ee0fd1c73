use crate::calib::CalibError;
use crate::robot::RobotError;
use crate::store::StoreError;

use super::Step;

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
    #[error(
        "frame name {0:?} is not valid: use 1 to 40 letters, digits, '-', '_' or '.', e.g. table-A"
    )]
    BadFrameName(String),
    #[error("session {id} is at step {at}, not {wanted}: reload the page")]
    WrongStep { id: i64, at: Step, wanted: Step },
    #[error("session {0} is finished (accepted or discarded)")]
    Closed(i64),
    #[error("capture every marker first; still missing: {}", missing.join(", "))]
    Incomplete { missing: Vec<String> },
    #[error("capture three markers first: the prediction needs a fit")]
    NeedsPrediction,
    #[error("robot {0} cannot move by command: guide it by hand")]
    CannotMove(String),
    #[error("robot {0} is not the simulator: guide it by hand")]
    NotSimulated(String),
    /// One robot, one calibration at a time: another session holds the robot.
    #[error(
        "robot {robot} is in use by calibration session {session} ({operator}, since {since}, \
         {captured} of {markers} markers captured): resume that session, or ask a supervisor \
         to discard it"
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
        "robot {robot} is busy with verification run {run} (started {since}): wait until it \
         ends, or cancel it on its page"
    )]
    RobotVerifying {
        robot: String,
        run: i64,
        since: String,
    },
    #[error(transparent)]
    Robot(#[from] RobotError),
    #[error(transparent)]
    Calib(#[from] CalibError),
    #[error(transparent)]
    Store(#[from] StoreError),
}
