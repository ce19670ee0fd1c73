//! The configured robots: each one's settings next to its live backend, looked up by name.

use std::collections::BTreeMap;
use std::sync::Arc;

use crate::config::RobotSettings;
use crate::robot::RobotBackend;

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

    pub fn get(&self, name: &str) -> Option<&FleetRobot> {
        self.robots.get(name)
    }

    pub fn iter(&self) -> impl Iterator<Item = &FleetRobot> {
        self.robots.values()
    }
}
