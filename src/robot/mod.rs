//! The robot, as uframe sees it: one object-safe async trait that every backend implements
//! (the built-in simulator, ROS). Calibration, the wizard and the API reach robots only
//! through [`RobotBackend`], so all of them run unchanged on the simulator and on real robots.
//!
//! Positions are in the robot base frame, in millimetres; orientations are unit quaternions.

pub mod ros;
pub mod sim;

use std::time::{Duration, SystemTime};

use async_trait::async_trait;
use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;
use tokio::sync::watch;

use crate::calib::landmark::{DetectedLandmark, PlacedLandmark};
use crate::failure::{Failure, FailureKind};
pub use sim::SimBump;

/// What a backend can do; the UI and the API offer only what is possible.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Capabilities {
    /// The backend can command linear moves and jogs.
    pub can_move: bool,
    /// A single-axis proximity probe along the tool axis is fitted.
    pub has_probe: bool,
    /// An external sensor reports the full 3-D position of the tip (for 3-D repeatability).
    pub external_3d: bool,
    /// This is the simulator: "guide to marker" and the sim truth view exist.
    pub simulated: bool,
    /// A wrist camera finds printed landmarks and estimates their pose.
    pub landmarks: bool,
}

#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "state", rename_all = "snake_case")]
pub enum ConnectionState {
    Connected,
    Lost { reason: String },
    Reconnecting { attempt: u32, reason: String },
}

impl ConnectionState {
    /// Why the robot is not connected; `None` while it is.
    pub fn reason(&self) -> Option<&str> {
        match self {
            Self::Connected => None,
            Self::Lost { reason } | Self::Reconnecting { reason, .. } => Some(reason),
        }
    }
}

/// One reading of the tool centre point.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TcpReading {
    /// TCP position in the robot base frame, mm.
    pub position_mm: Vector3<f64>,
    /// TCP orientation in the robot base frame.
    pub orientation: UnitQuaternion<f64>,
    pub at: SystemTime,
}

/// The live state that the wizard shows (one value per update on [`RobotBackend::watch`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobotState {
    pub connection: ConnectionState,
    /// Latest reading, if any arrived yet.
    pub tcp: Option<TcpReading>,
    /// True while the robot moves (commanded, jogged or hand guided).
    pub moving: bool,
}

/// How a capture samples the robot: `samples` readings spread over `duration`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BurstSpec {
    pub samples: usize,
    pub duration: std::time::Duration,
    /// A burst whose readings spread more than this (max distance from their mean) shows motion.
    pub max_spread_mm: f64,
}

impl Default for BurstSpec {
    fn default() -> Self {
        Self {
            samples: 10,
            duration: std::time::Duration::from_millis(200),
            max_spread_mm: 0.05,
        }
    }
}

/// An averaged burst of readings, taken while the robot stood still.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Capture {
    /// Mean TCP position of the burst, mm, robot frame.
    pub position_mm: Vector3<f64>,
    /// Largest distance of a reading from the mean, mm.
    pub spread_mm: f64,
    /// Every reading of the burst, kept for the record.
    pub readings: Vec<TcpReading>,
}

impl Capture {
    /// Averages a burst of readings. Refuses it as [`RobotError::Moving`] when the robot moved
    /// during it or its readings spread more than `burst` allows; every backend captures
    /// through this, so "still" means the same on the simulator and on a real robot.
    pub fn from_burst(
        robot: &str,
        readings: Vec<TcpReading>,
        saw_motion: bool,
        burst: &BurstSpec,
    ) -> Result<Self, RobotError> {
        if readings.is_empty() {
            return Err(RobotError::Invalid {
                robot: robot.to_string(),
                message: "a capture needs at least one reading".into(),
            });
        }
        let mean =
            readings.iter().map(|r| r.position_mm).sum::<Vector3<f64>>() / readings.len() as f64;
        let spread_mm = readings
            .iter()
            .map(|r| (r.position_mm - mean).norm())
            .fold(0.0, f64::max);
        let why = if saw_motion {
            Some(MotionSign::Reported)
        } else {
            (spread_mm > burst.max_spread_mm).then_some(MotionSign::Spread {
                spread_mm,
                limit_mm: burst.max_spread_mm,
            })
        };
        if let Some(why) = why {
            return Err(RobotError::Moving {
                robot: robot.to_string(),
                why,
            });
        }
        Ok(Self {
            position_mm: mean,
            spread_mm,
            readings,
        })
    }
}

/// What showed that the robot moved during a capture burst: each says only what was seen, so
/// the message never quotes a spread that was within its limit.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MotionSign {
    #[error("it reported motion during the capture burst")]
    Reported,
    #[error(
        "its readings spread {spread_mm:.3} mm during the capture burst, more than the \
         {limit_mm:.3} mm of a robot standing still"
    )]
    Spread { spread_mm: f64, limit_mm: f64 },
}

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RobotError {
    #[error("robot {robot} is not connected ({reason})")]
    NotConnected { robot: String, reason: String },
    #[error("robot {robot} is moving ({why}): wait until it stands still, then capture again")]
    Moving { robot: String, why: MotionSign },
    #[error("robot {robot} cannot {action}: {why}")]
    Unsupported {
        robot: String,
        action: String,
        why: String,
    },
    #[error("the probe reads out of range ({reading}); its range is {min_mm:.1} to {max_mm:.1} mm")]
    ProbeOutOfRange {
        reading: String,
        min_mm: f64,
        max_mm: f64,
    },
    #[error("robot {robot}: {message}")]
    Invalid { robot: String, message: String },
    #[error("robot {robot} did not answer in time: {what}")]
    Timeout { robot: String, what: String },
}

/// A robot out of reach is a 503 worth a retry; one that moves or cannot do an action is a
/// state conflict.
impl Failure for RobotError {
    fn failure(&self) -> (FailureKind, &'static str) {
        match self {
            RobotError::NotConnected { .. } => (FailureKind::Unavailable, "robot_not_connected"),
            RobotError::Timeout { .. } => (FailureKind::Unavailable, "robot_timeout"),
            RobotError::Invalid { .. } => (FailureKind::BadRequest, "robot_invalid"),
            RobotError::Moving { .. } => (FailureKind::Conflict, "robot_moving"),
            RobotError::Unsupported { .. } => (FailureKind::Conflict, "robot_unsupported"),
            RobotError::ProbeOutOfRange { .. } => (FailureKind::Conflict, "probe_out_of_range"),
        }
    }
}

/// A robot as uframe uses it. Object safe: the server keeps `Arc<dyn RobotBackend>`.
#[async_trait]
pub trait RobotBackend: Send + Sync {
    /// The robot's configured name, e.g. `sim-1`.
    fn name(&self) -> &str;
    fn capabilities(&self) -> Capabilities;
    /// Live state updates (position, moving or still, connection), for server-sent events.
    fn watch(&self) -> watch::Receiver<RobotState>;
    /// The latest TCP reading.
    async fn tcp(&self) -> Result<TcpReading, RobotError>;
    /// Whether the robot stands still now.
    async fn is_still(&self) -> Result<bool, RobotError>;
    /// Takes a burst of readings and averages it; refuses with [`RobotError::Moving`] when
    /// the burst shows motion.
    async fn capture(&self, burst: BurstSpec) -> Result<Capture, RobotError>;
    /// Moves the TCP linearly to `target_mm` (robot frame) at `speed_mm_s`, keeping the
    /// orientation; returns when the robot has arrived and stands still.
    async fn move_linear(&self, target_mm: Vector3<f64>, speed_mm_s: f64)
    -> Result<(), RobotError>;
    /// Jogs the TCP by a small step `delta_mm` (robot frame).
    async fn jog(&self, delta_mm: Vector3<f64>) -> Result<(), RobotError>;
    /// Reads the single-axis proximity probe, mm.
    async fn read_probe(&self) -> Result<f64, RobotError>;
    /// The tip's position as an external sensor (laser tracker, camera) measures it, robot
    /// frame, mm: the 3-D repeatability measurement. Only backends whose
    /// [`Capabilities::external_3d`] is true override this.
    async fn read_external_3d(&self) -> Result<Vector3<f64>, RobotError> {
        Err(RobotError::Unsupported {
            robot: self.name().to_string(),
            action: "measure the tip's 3-D position".into(),
            why: "no external 3-D sensor is configured for it".into(),
        })
    }
    /// The pose of the landmark the wrist camera sees now, robot frame. Only backends whose
    /// [`Capabilities::landmarks`] is true override this.
    async fn detect_landmark(&self) -> Result<DetectedLandmark, RobotError> {
        Err(RobotError::Unsupported {
            robot: self.name().to_string(),
            action: "detect a landmark".into(),
            why: "no landmark camera is configured for it".into(),
        })
    }
    /// The simulator's extra controls; `None` on real robots.
    fn sim(&self) -> Option<&dyn SimControls> {
        None
    }
}

/// Controls only the simulator has. Ground truth is here; calibration code never calls
/// [`SimControls::truth`], only `simulate`, tests and the labelled "sim truth" view do.
#[async_trait]
pub trait SimControls: Send + Sync {
    /// Stands in for hand guiding with a centering tool: puts the tip on the marker at user
    /// coordinates `marker_user_mm` (where the layout says it is), with a small centering error.
    async fn guide_to_marker(&self, marker_user_mm: Vector3<f64>) -> Result<(), RobotError>;
    /// Ground truth, for the sim truth view and for tests.
    fn truth(&self) -> SimTruth;
    /// Puts a marker back at user coordinates `marker_user_mm` (x, y), as it stood before a
    /// restart: a real table keeps its markers, the simulated one only in memory. A marker's
    /// height comes from its position and the seed, so it is the same marker as before.
    fn place_marker(&self, marker_user_mm: Vector3<f64>);
    /// Shifts and turns the simulated table (see [`SimBump`]); the markers move with it.
    fn bump(&self, bump: &SimBump);
    /// Lays a printed landmark on the table where `landmark` says (a landmark of that id
    /// moves there).
    fn place_landmark(&self, landmark: &PlacedLandmark);
    /// Stands in for hand guiding the wrist camera over a landmark at user coordinates
    /// `landmark_user_mm`: the camera ends up at its standoff above it, roughly centred.
    async fn guide_camera_above(&self, landmark_user_mm: Vector3<f64>) -> Result<(), RobotError>;
}

/// The simulator's hidden truth.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SimTruth {
    /// The true user frame: p_robot = rotation · p_user + translation_mm.
    pub rotation: nalgebra::Matrix3<f64>,
    pub translation_mm: Vector3<f64>,
}

/// A duration of `seconds`, never panicking: negative and NaN give zero, too large the
/// longest duration. Settings are validated when read, so this only guards the arithmetic.
pub fn saturating_duration(seconds: f64) -> Duration {
    Duration::try_from_secs_f64(seconds.max(0.0)).unwrap_or(Duration::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn readings(offsets_mm: &[f64]) -> Vec<TcpReading> {
        offsets_mm
            .iter()
            .map(|dx| TcpReading {
                position_mm: Vector3::new(500.0 + dx, 0.0, 0.0),
                orientation: UnitQuaternion::identity(),
                at: SystemTime::UNIX_EPOCH,
            })
            .collect()
    }

    #[test]
    fn a_moving_robot_is_told_by_what_showed_it_and_never_by_a_spread_within_its_limit() {
        let burst = BurstSpec::default();
        let reported = Capture::from_burst("sim-1", readings(&[0.0, 0.005]), true, &burst)
            .unwrap_err()
            .to_string();
        assert!(reported.contains("reported motion"), "{reported}");
        assert!(!reported.contains("spread"), "{reported}");
        let spread = Capture::from_burst("sim-1", readings(&[0.0, 0.2]), false, &burst)
            .unwrap_err()
            .to_string();
        assert!(
            spread.contains("spread 0.100 mm") && spread.contains("more than the 0.050 mm"),
            "{spread}"
        );
        assert!(Capture::from_burst("sim-1", readings(&[0.0, 0.005]), false, &burst).is_ok());
    }
}
