//! The configured robots: each one's settings next to its live backend, looked up by name.

use std::collections::BTreeMap;
use std::sync::Arc;

use crate::config::{RobotSettings, Settings};
use crate::robot::ros::RosRobot;
use crate::robot::sim::{SimConfig, SimRobot};
use crate::robot::{RobotBackend, RobotError};

/// A configured robot.
#[derive(Clone)]
pub struct FleetRobot {
    pub settings: RobotSettings,
    pub backend: Arc<dyn RobotBackend>,
}

/// Every robot the server drives, by name (sorted, so pick lists are stable).
#[derive(Clone, Default)]
pub struct Fleet {
    robots: BTreeMap<String, FleetRobot>,
}

impl Fleet {
    pub fn new(robots: impl IntoIterator<Item = FleetRobot>) -> Self {
        Self {
            robots: robots
                .into_iter()
                .map(|r| (r.settings.name.clone(), r))
                .collect(),
        }
    }

    /// Builds every configured robot's backend; ROS robots start connecting in the background
    /// (a Tokio runtime must be running).
    pub fn from_settings(settings: &Settings) -> Result<Self, RobotError> {
        let robots = settings
            .robots
            .iter()
            .map(|robot| {
                let ros = robot.ros_config().map_err(|e| RobotError::Invalid {
                    robot: robot.name.clone(),
                    message: e.to_string(),
                })?;
                // Only simulator robots have no ROS configuration.
                let backend: Arc<dyn RobotBackend> = match ros {
                    Some(ros) => Arc::new(RosRobot::connect(ros)),
                    None => Arc::new(SimRobot::new(SimConfig {
                        name: robot.name.clone(),
                        ..robot.sim.clone()
                    })?),
                };
                Ok(FleetRobot {
                    settings: robot.clone(),
                    backend,
                })
            })
            .collect::<Result<Vec<_>, RobotError>>()?;
        Ok(Self::new(robots))
    }

    pub fn get(&self, name: &str) -> Option<&FleetRobot> {
        self.robots.get(name)
    }

    pub fn iter(&self) -> impl Iterator<Item = &FleetRobot> {
        self.robots.values()
    }
}
