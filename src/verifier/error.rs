//! Why a verification action was refused, in words an operator can act on.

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
