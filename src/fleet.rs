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
    /// One lock per robot, held while work on it (a calibration session, a verification run)
    /// checks that the robot is free and starts, so two starts in the same instant cannot
    /// both pass the check.
    claims: BTreeMap<String, Arc<tokio::sync::Mutex<()>>>,
}

/// Held while starting work on a robot; see [`Fleet::claim`].
pub type RobotClaim = tokio::sync::OwnedMutexGuard<()>;

impl Fleet {
    pub fn new(robots: impl IntoIterator<Item = FleetRobot>) -> Self {
        let robots: BTreeMap<String, FleetRobot> = robots
            .into_iter()
            .map(|r| (r.settings.name.clone(), r))
            .collect();
        let claims = robots
            .keys()
            .map(|name| (name.clone(), Arc::default()))
            .collect();
        Self { robots, claims }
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

    /// Waits for the robot's claim; `None` for a robot that is not configured. Check that the
    /// robot is free and start the work while holding it.
    pub async fn claim(&self, name: &str) -> Option<RobotClaim> {
        Some(self.claims.get(name)?.clone().lock_owned().await)
    }

    pub fn iter(&self) -> impl Iterator<Item = &FleetRobot> {
        self.robots.values()
    }
}
