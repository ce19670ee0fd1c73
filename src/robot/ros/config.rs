//! A ROS robot's settings: how to reach it, its topics, and the timings real ROS needs.

use std::time::Duration;

use serde::Deserialize;

pub use super::dialect::RosVersion;
use crate::robot::saturating_duration;

/// How the robot is reached.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RosTransport {
    /// Native ROS 1 (TCPROS) through the ROS master at this URI, e.g. `http://127.0.0.1:11311`.
    Ros1 { master_uri: String },
    /// Native ROS 2 (DDS) on this domain (`ROS_DOMAIN_ID`).
    Ros2 { domain_id: u16 },
    /// The rosbridge v2 websocket protocol at this URL, e.g. `ws://127.0.0.1:9090`, to a
    /// server in front of ROS `version`.
    Rosbridge { url: String, version: RosVersion },
}

impl RosTransport {
    /// Where the robot is, for messages: "the ROS master at http://…".
    pub fn describe(&self) -> String {
        match self {
            Self::Ros1 { master_uri } => format!("the ROS master at {master_uri}"),
            Self::Ros2 { domain_id } => format!("ROS 2 DDS domain {domain_id}"),
            Self::Rosbridge { url, .. } => format!("the rosbridge server at {url}"),
        }
    }
}

/// Everything the ROS backend needs to drive one robot.
#[derive(Clone, Debug, PartialEq)]
pub struct RosConfig {
    /// The robot's configured name, as in messages and the API.
    pub name: String,
    pub transport: RosTransport,
    /// `geometry_msgs/PoseStamped`: the TCP in the robot base frame, metres.
    pub pose_topic: String,
    /// `geometry_msgs/PoseStamped`: a motion target for the TCP. Without it uframe cannot
    /// move the robot (no "move near marker", no verification runs).
    pub goal_topic: Option<String>,
    /// `std_msgs/Float64`: the proximity probe's reading along the tool axis, metres.
    pub probe_topic: Option<String>,
    /// `geometry_msgs/PoseStamped`: the pose of the landmark the wrist camera sees, in the
    /// robot base frame, metres, as ArUco/AprilTag detector nodes publish it.
    pub landmark_topic: Option<String>,
    pub tuning: RosTuning,
}

/// Timings and tolerances of a ROS robot (`[robots.ros]`), with defaults that suit a cobot
/// publishing its pose at 50 Hz or more.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RosTuning {
    /// A pose (or probe reading) older than this is not captured, s: it means the stream
    /// stalled and the robot may have moved since.
    pub max_pose_age_s: f64,
    /// How long connecting may take before it counts as failed, s.
    pub connect_timeout_s: f64,
    /// With no pose for this long the link is dropped and built again from scratch, s.
    pub reconnect_after_s: f64,
    /// Longest wait between reconnection attempts, s (the wait doubles from 0.5 s).
    pub max_backoff_s: f64,
    /// A motion goal is sent again after this long until the pose shows the robot took it,
    /// s: the first message on a new ROS connection can be lost.
    pub goal_resend_s: f64,
    /// Longest a move may take, s; the robot's own controller chooses the speed.
    pub move_timeout_s: f64,
    /// The TCP has arrived when it is this close to the goal, mm.
    pub arrive_tolerance_mm: f64,
    /// The robot stands still when its poses of the last 0.25 s lie within this of their
    /// mean, mm.
    pub still_tolerance_mm: f64,
    /// `header.frame_id` of the motion goals: the robot's base frame.
    pub base_frame: String,
    /// The probe's measuring range, mm. Readings outside it, and NaN or ±inf (which ROS range
    /// sensors publish when nothing is in range), count as out of range.
    pub probe_range_mm: [f64; 2],
}

impl Default for RosTuning {
    fn default() -> Self {
        Self {
            max_pose_age_s: 0.5,
            connect_timeout_s: 3.0,
            reconnect_after_s: 5.0,
            max_backoff_s: 10.0,
            goal_resend_s: 0.5,
            move_timeout_s: 60.0,
            arrive_tolerance_mm: 0.2,
            still_tolerance_mm: 0.05,
            base_frame: "base".into(),
            probe_range_mm: [0.0, 50.0],
        }
    }
}

/// A ROS setting that cannot work.
#[derive(Debug, thiserror::Error)]
pub enum RosSettingError {
    #[error("{key} must be a positive number, not {value}")]
    NotPositive { key: &'static str, value: f64 },
    #[error(
        "reconnect_after_s ({reconnect_after_s} s) must be longer than max_pose_age_s ({max_pose_age_s} s)"
    )]
    ReconnectTooSoon {
        reconnect_after_s: f64,
        max_pose_age_s: f64,
    },
    #[error("probe_range_mm must be [lowest, highest] in mm, not [{low}, {high}]")]
    ProbeRange { low: f64, high: f64 },
    #[error("base_frame must name the robot's base frame")]
    NoBaseFrame,
    #[error("{key} = {topic:?} is not a global ROS topic name (like /robot/tcp_pose)")]
    Topic { key: String, topic: String },
}

impl RosTuning {
    pub fn validate(&self) -> Result<(), RosSettingError> {
        let positive = [
            ("max_pose_age_s", self.max_pose_age_s),
            ("connect_timeout_s", self.connect_timeout_s),
            ("reconnect_after_s", self.reconnect_after_s),
            ("max_backoff_s", self.max_backoff_s),
            ("goal_resend_s", self.goal_resend_s),
            ("move_timeout_s", self.move_timeout_s),
            ("arrive_tolerance_mm", self.arrive_tolerance_mm),
            ("still_tolerance_mm", self.still_tolerance_mm),
        ];
        for (key, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(RosSettingError::NotPositive { key, value });
            }
        }
        if self.reconnect_after_s <= self.max_pose_age_s {
            return Err(RosSettingError::ReconnectTooSoon {
                reconnect_after_s: self.reconnect_after_s,
                max_pose_age_s: self.max_pose_age_s,
            });
        }
        let [low, high] = self.probe_range_mm;
        if !(low.is_finite() && high.is_finite() && low < high) {
            return Err(RosSettingError::ProbeRange { low, high });
        }
        if self.base_frame.trim().is_empty() {
            return Err(RosSettingError::NoBaseFrame);
        }
        Ok(())
    }

    pub fn max_pose_age(&self) -> Duration {
        saturating_duration(self.max_pose_age_s)
    }

    pub fn connect_timeout(&self) -> Duration {
        saturating_duration(self.connect_timeout_s)
    }

    pub fn reconnect_after(&self) -> Duration {
        saturating_duration(self.reconnect_after_s)
    }

    pub fn goal_resend(&self) -> Duration {
        saturating_duration(self.goal_resend_s)
    }

    pub fn move_timeout(&self) -> Duration {
        saturating_duration(self.move_timeout_s)
    }

    /// The wait before reconnection attempt `attempt` (1, 2, …): 0.5 s doubling, capped.
    pub fn backoff(&self, attempt: u32) -> Duration {
        let seconds = 0.5 * 2f64.powi(attempt.saturating_sub(1).min(16) as i32);
        saturating_duration(seconds.min(self.max_backoff_s))
    }
}

/// A ROS topic name as roslibrust takes it: global, starting with `/`.
pub fn validate_topic(key: &str, topic: &str) -> Result<(), RosSettingError> {
    let valid = topic.starts_with('/')
        && topic.len() > 1
        && topic.split('/').skip(1).all(|part| {
            part.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
                && part.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        });
    if valid {
        Ok(())
    } else {
        Err(RosSettingError::Topic {
            key: key.to_owned(),
            topic: topic.to_owned(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backoff_doubles_up_to_the_cap() {
        let tuning = RosTuning::default();
        let waits: Vec<f64> = (1..=7).map(|n| tuning.backoff(n).as_secs_f64()).collect();
        assert_eq!(waits, vec![0.5, 1.0, 2.0, 4.0, 8.0, 10.0, 10.0]);
    }

    #[test]
    fn topics_must_be_global_ros_names() {
        assert!(validate_topic("pose_topic", "/robot/tcp_pose").is_ok());
        for bad in [
            "robot/pose",
            "/",
            "/robot//pose",
            "/robot/1pose",
            "/robot pose",
        ] {
            assert!(validate_topic("pose_topic", bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn defaults_are_valid_and_nonsense_is_refused() {
        assert!(RosTuning::default().validate().is_ok());
        let stalled = RosTuning {
            reconnect_after_s: 0.2,
            ..RosTuning::default()
        };
        assert!(
            stalled
                .validate()
                .unwrap_err()
                .to_string()
                .contains("reconnect_after_s")
        );
        let nan = RosTuning {
            max_pose_age_s: f64::NAN,
            ..RosTuning::default()
        };
        assert!(
            nan.validate()
                .unwrap_err()
                .to_string()
                .contains("max_pose_age_s")
        );
    }
}
