//! Robot settings: which backend drives it and which vendor format its frames export to.

use serde::{Deserialize, Serialize};

use super::{ConfigError, invalid};
use crate::robot::ros::config::validate_topic;
use crate::robot::ros::{RosConfig, RosTransport, RosTuning, RosVersion};
use crate::robot::sim::SimConfig;

/// ROS's own default master.
const DEFAULT_MASTER_URI: &str = "http://127.0.0.1:11311";
/// The highest DDS domain ROS 2 can use on Linux (its port arithmetic runs out above it).
const MAX_DOMAIN_ID: u16 = 232;

/// The vendor whose frame format the result screen shows for this robot.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Brand {
    Ur,
    Abb,
    Kuka,
    Fanuc,
    Generic,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, Default, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum BackendKind {
    /// The built-in simulator (`[robots.sim]` holds its settings).
    #[default]
    Sim,
    /// Native ROS 1 through the ROS master at `master_uri`.
    Ros1,
    /// Native ROS 2 (DDS) on the domain `domain_id`.
    Ros2,
    /// rosbridge v2 over the websocket at `url`.
    Rosbridge,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSettings {
    pub name: String,
    #[serde(default = "default_brand")]
    pub brand: Brand,
    #[serde(default)]
    pub backend: BackendKind,
    /// The simulator's settings (`[robots.sim]`); its defaults when absent. Its `name` is
    /// always the robot's.
    #[serde(default)]
    pub sim: SimConfig,
    /// The robot's own positioning repeatability (mm) until a reference run measures it.
    #[serde(default = "default_reference_rp_mm")]
    pub reference_rp_mm: f64,
    /// σ of a touch's height on a marker (contact, centering tool), mm, beside the arm's own
    /// scatter while guided: what the forecast before the first capture assumes. 0 to 5 mm.
    #[serde(default = "default_touch_sigma_mm")]
    pub touch_sigma_mm: f64,
    /// Where the robot stops above a predicted marker when it approaches by itself (a
    /// re-teach, "Move near marker"), along the user +Z axis, mm: the operator makes the last
    /// millimetres. 5 to 100 mm.
    #[serde(default = "default_approach_height_mm")]
    pub approach_height_mm: f64,
    /// Speed of those approaches, mm/s: above 0 and at most 250 mm/s (ISO 10218-1's reduced
    /// speed, the cobot limit for motion with a person beside the arm).
    #[serde(default = "default_approach_speed_mm_s")]
    pub approach_speed_mm_s: f64,
    /// ROS 1 master (`backend = "ros1"`), e.g. `http://127.0.0.1:11311`.
    pub master_uri: Option<String>,
    /// ROS 2's DDS domain (`backend = "ros2"`), as `ROS_DOMAIN_ID`: 0 (ROS 2's default) to
    /// 232.
    pub domain_id: Option<u16>,
    /// rosbridge websocket (`backend = "rosbridge"`), e.g. `ws://127.0.0.1:9090`.
    pub url: Option<String>,
    /// rosbridge: the ROS version behind the server, `"1"` (the default) or `"2"`; ROS 2
    /// has other type names, no header `seq` and times of `{sec, nanosec}`.
    #[serde(default)]
    pub ros_version: RosVersion,
    /// ROS backends: `geometry_msgs/PoseStamped`, the TCP in the robot base frame (metres).
    pub pose_topic: Option<String>,
    /// ROS backends: `geometry_msgs/PoseStamped` motion targets; without it uframe cannot move
    /// the robot.
    pub goal_topic: Option<String>,
    /// ROS backends: `std_msgs/Float64`, the probe reading along the tool axis (metres).
    pub probe_topic: Option<String>,
    /// ROS backends: `geometry_msgs/PoseStamped`, the pose of the landmark the wrist camera
    /// sees, in the robot base frame (metres), as ArUco/AprilTag detector nodes publish it.
    pub landmark_topic: Option<String>,
    /// ROS timings and tolerances (`[robots.ros]`); their defaults when absent.
    #[serde(default)]
    pub ros: RosTuning,
}

fn default_brand() -> Brand {
    Brand::Generic
}

/// The study's reference repeatability of its cobot.
/// The simulator's contact σ, with which the forecast matches the study on the simulator.
fn default_touch_sigma_mm() -> f64 {
    0.03
}

fn default_reference_rp_mm() -> f64 {
    0.08
}

fn default_approach_height_mm() -> f64 {
    20.0
}

fn default_approach_speed_mm_s() -> f64 {
    100.0
}

/// The highest approach speed, mm/s (ISO 10218-1's reduced speed).
pub const MAX_APPROACH_SPEED_MM_S: f64 = 250.0;

impl RobotSettings {
    pub fn default_sim() -> Self {
        Self {
            name: "sim-1".into(),
            brand: Brand::Ur,
            backend: BackendKind::Sim,
            sim: SimConfig::default(),
            reference_rp_mm: default_reference_rp_mm(),
            touch_sigma_mm: default_touch_sigma_mm(),
            approach_height_mm: default_approach_height_mm(),
            approach_speed_mm_s: default_approach_speed_mm_s(),
            master_uri: None,
            domain_id: None,
            url: None,
            ros_version: RosVersion::default(),
            pose_topic: None,
            goal_topic: None,
            probe_topic: None,
            landmark_topic: None,
            ros: RosTuning::default(),
        }
    }

    /// The ROS backend's configuration of a `ros1` or `rosbridge` robot; `None` for others.
    pub fn ros_config(&self) -> Result<Option<RosConfig>, ConfigError> {
        let fail = |key: &str, message: String| {
            invalid(
                &format!("robots.{key}"),
                format!("robot {}: {message}", self.name),
            )
        };
        let transport = match self.backend {
            BackendKind::Sim => return Ok(None),
            BackendKind::Ros1 => RosTransport::Ros1 {
                master_uri: self
                    .master_uri
                    .clone()
                    .unwrap_or_else(|| DEFAULT_MASTER_URI.into()),
            },
            BackendKind::Ros2 => match self.domain_id.unwrap_or(0) {
                domain_id @ 0..=MAX_DOMAIN_ID => RosTransport::Ros2 { domain_id },
                other => {
                    return Err(fail(
                        "domain_id",
                        format!(
                            "{other} is not a ROS 2 domain: 0 to {MAX_DOMAIN_ID}, as ROS_DOMAIN_ID"
                        ),
                    ));
                }
            },
            BackendKind::Rosbridge => RosTransport::Rosbridge {
                url: self.url.clone().ok_or_else(|| {
                    fail(
                        "url",
                        "a rosbridge robot needs url = \"ws://host:9090\"".into(),
                    )
                })?,
                version: self.ros_version,
            },
        };
        match &transport {
            RosTransport::Ros1 { master_uri } if !master_uri.starts_with("http://") => {
                return Err(fail(
                    "master_uri",
                    format!("{master_uri:?} is not an http:// URI like {DEFAULT_MASTER_URI}"),
                ));
            }
            RosTransport::Rosbridge { url, .. }
                if !(url.starts_with("ws://") || url.starts_with("wss://")) =>
            {
                return Err(fail("url", format!("{url:?} is not a ws:// or wss:// URL")));
            }
            _ => {}
        }
        let pose_topic = self.pose_topic.clone().ok_or_else(|| {
            fail(
                "pose_topic",
                "a ROS robot needs pose_topic (geometry_msgs/PoseStamped of the TCP)".into(),
            )
        })?;
        let topics = [
            ("pose_topic", Some(&pose_topic)),
            ("goal_topic", self.goal_topic.as_ref()),
            ("probe_topic", self.probe_topic.as_ref()),
            ("landmark_topic", self.landmark_topic.as_ref()),
        ];
        for (key, topic) in topics {
            if let Some(topic) = topic {
                validate_topic(key, topic).map_err(|e| fail(key, e.to_string()))?;
            }
        }
        self.ros
            .validate()
            .map_err(|e| fail("ros", e.to_string()))?;
        Ok(Some(RosConfig {
            name: self.name.clone(),
            transport,
            pose_topic,
            goal_topic: self.goal_topic.clone(),
            probe_topic: self.probe_topic.clone(),
            landmark_topic: self.landmark_topic.clone(),
            tuning: self.ros.clone(),
        }))
    }

    pub(super) fn validate(&self) -> Result<(), ConfigError> {
        if !(self.touch_sigma_mm.is_finite() && (0.0..=5.0).contains(&self.touch_sigma_mm)) {
            return Err(invalid(
                "robots.touch_sigma_mm",
                format!(
                    "robot {}: must be a number of mm from 0 to 5, not {}",
                    self.name, self.touch_sigma_mm
                ),
            ));
        }
        if !(self.reference_rp_mm.is_finite() && self.reference_rp_mm > 0.0) {
            return Err(invalid(
                "robots.reference_rp_mm",
                format!(
                    "robot {}: must be a positive number of mm, not {}",
                    self.name, self.reference_rp_mm
                ),
            ));
        }
        if !(5.0..=100.0).contains(&self.approach_height_mm) {
            return Err(invalid(
                "robots.approach_height_mm",
                format!(
                    "robot {}: must be 5 to 100 mm, not {}",
                    self.name, self.approach_height_mm
                ),
            ));
        }
        if !(self.approach_speed_mm_s > 0.0 && self.approach_speed_mm_s <= MAX_APPROACH_SPEED_MM_S)
        {
            return Err(invalid(
                "robots.approach_speed_mm_s",
                format!(
                    "robot {}: must be above 0 and at most {MAX_APPROACH_SPEED_MM_S} mm/s, not {}",
                    self.name, self.approach_speed_mm_s
                ),
            ));
        }
        self.ros_config()?;
        self.sim
            .validate()
            .map_err(|e| invalid("robots.sim", format!("robot {}: {e}", self.name)))
    }
}
