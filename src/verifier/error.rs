//! Why a verification action was refused, in words an operator can act on.

use crate::failure::{Failure, FailureKind};
use crate::iso9283::VerifyError;
use crate::robot::RobotError;
use crate::session::SessionError;
use crate::store::StoreError;

#[derive(Debug, thiserror::Error)]
pub enum VerificationError {
    #[error("verification run {0} does not exist")]
    NotFound(i64),
    #[error("frame version {0} does not exist")]
    NoSuchFrame(i64),
    #[error("there is no robot named {0:?}")]
    UnknownRobot(String),
    /// A reference run goes to the robot coordinates above the markers of an accepted frame.
    #[error(
        "robot {0} has no accepted frame yet: calibrate one first, the reference run goes to \
         the robot coordinates above its markers"
    )]
    NoFrame(String),
    #[error("frame version {0} has no calibration session, so its markers are unknown")]
    NoLayout(i64),
    #[error("verification run {id} is {state} and cannot be {wanted}: reload the page")]
    WrongState {
        id: i64,
        state: &'static str,
        wanted: String,
    },
    /// One run drives a robot at a time: two would send it to different poses at once.
    #[error(
        "robot {robot} is already running verification run {run}: wait for it to finish, or \
         cancel it first"
    )]
    RobotBusy { robot: String, run: i64 },
    #[error("robot {0} is not the simulator: guide the tip onto the marker by hand, then check")]
    NotSimulated(String),
    #[error("{0}")]
    BadInput(String),
    /// The robot cannot do the run, the spec is invalid, or the run's samples do not fit.
    #[error(transparent)]
    Verify(#[from] VerifyError),
    /// A calibration session holds the robot.
    #[error(transparent)]
    Session(#[from] SessionError),
    #[error(transparent)]
    Robot(#[from] RobotError),
    #[error(transparent)]
    Store(#[from] StoreError),
}

/// A run that does not fit (no frame, no markers known, cycles out of range, an unknown
/// robot) is a 422 the operator can act on, as the API documents; a run in another state or
/// a robot already busy is a 409.
impl Failure for VerificationError {
    fn failure(&self) -> (FailureKind, &'static str) {
        use VerificationError as E;
        match self {
            E::Store(store) => store.failure(),
            E::Session(session) => session.failure(),
            E::Robot(robot) => robot.failure(),
            E::Verify(verify) => verify.failure(),
            E::NotFound(_) => (FailureKind::NotFound, "verification_not_found"),
            E::NoSuchFrame(_) => (FailureKind::NotFound, "frame_not_found"),
            // As for a calibration session: the simulator's guide does not exist here.
            E::NotSimulated(_) => (FailureKind::NotFound, "not_simulated"),
            E::UnknownRobot(_) => (FailureKind::Unprocessable, "unknown_robot"),
            E::NoFrame(_) => (FailureKind::Unprocessable, "no_frame"),
            E::NoLayout(_) => (FailureKind::Unprocessable, "no_layout"),
            E::BadInput(_) => (FailureKind::Unprocessable, "invalid_input"),
            E::WrongState { .. } => (FailureKind::Conflict, "wrong_state"),
            E::RobotBusy { .. } => (FailureKind::Conflict, "robot_busy"),
        }
    }
}
