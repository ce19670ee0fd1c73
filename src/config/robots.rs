//! Robot settings: which backend drives it and which vendor format its frames export to.

use serde::{Deserialize, Serialize};

use super::{ConfigError, invalid};
use crate::robot::sim::SimConfig;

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
}

fn default_brand() -> Brand {
    Brand::Generic
}

/// The study's reference repeatability of its cobot.
fn default_reference_rp_mm() -> f64 {
    0.08
}

impl RobotSettings {
    pub fn default_sim() -> Self {
        Self {
            name: "sim-1".into(),
            brand: Brand::Ur,
            backend: BackendKind::Sim,
            sim: SimConfig::default(),
            reference_rp_mm: default_reference_rp_mm(),
        }
    }

    pub(super) fn validate(&self) -> Result<(), ConfigError> {
        if !(self.reference_rp_mm.is_finite() && self.reference_rp_mm > 0.0) {
            return Err(invalid(
                "robots.reference_rp_mm",
                format!(
                    "robot {}: must be a positive number of mm, not {}",
                    self.name, self.reference_rp_mm
                ),
            ));
        }
        self.sim
            .validate()
            .map_err(|message| invalid("robots.sim", format!("robot {}: {message}", self.name)))
    }
}
