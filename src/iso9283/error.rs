//! Why a run could not start, stopped, or could not be evaluated; in operator language.

use crate::calib::CalibError;
use crate::failure::{Failure, FailureKind};
use crate::robot::RobotError;

use super::SinkError;

#[derive(Debug, thiserror::Error)]
pub enum VerifyError {
    #[error("the run is not valid: {why}")]
    InvalidSpec { why: String },
    /// The robot lacks what the run needs; checked before the first move.
    #[error("robot {robot} cannot do this run: {why}")]
    Unable { robot: String, why: String },
    #[error("the samples taken so far do not fit this run: {why}")]
    Resume { why: String },
    #[error("{0}; the samples taken so far are kept")]
    Robot(#[from] RobotError),
    /// Re-teaching (re-capturing the markers and solving) failed in a cycle.
    #[error("re-teaching {method} with {points} markers failed: {source}")]
    Teach {
        method: &'static str,
        points: usize,
        source: Box<CalibError>,
    },
    #[error("{0}")]
    Calib(Box<CalibError>),
    /// The sink could not store a sample, so the run stopped rather than lose it.
    #[error(
        "a sample could not be stored, so the run stopped (the samples before it are kept): {0}"
    )]
    Sink(SinkError),
}

impl VerifyError {
    pub(crate) fn calib(e: CalibError) -> Self {
        VerifyError::Calib(Box::new(e))
    }
}

/// What a robot cannot do and a spec that is not valid are the caller's (422), as is a resume
/// whose samples do not fit (409); a run that fails while teaching or storing is the server's.
impl Failure for VerifyError {
    fn failure(&self) -> (FailureKind, &'static str) {
        match self {
            VerifyError::InvalidSpec { .. } => (FailureKind::Unprocessable, "invalid_input"),
            VerifyError::Unable { .. } => (FailureKind::Unprocessable, "robot_unable"),
            VerifyError::Resume { .. } => (FailureKind::Conflict, "resume_mismatch"),
            VerifyError::Robot(robot) => robot.failure(),
            VerifyError::Teach { .. } | VerifyError::Calib(_) | VerifyError::Sink(_) => {
                (FailureKind::Internal, "internal")
            }
        }
    }
}
