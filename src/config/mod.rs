//! Settings: built-in defaults, then an optional TOML file, then environment variables, then
//! command-line flags (the last two are merged by clap in `cli::serve`, which hands the
//! result to [`Settings::with_overrides`]). With no file at all uframe runs one simulated robot
//! `sim-1` and one station `station-1`, so `cargo run` is a working demo.
//!
//! Every table denies unknown keys: a typo fails at start with the key's name instead of being
//! silently ignored on the line.

mod api;
mod robots;
mod secret;
mod server;
mod thresholds;

use std::net::SocketAddr;
use std::path::{Path, PathBuf};

use serde::Deserialize;

pub use api::{WebhookRetry, WebhookSettings};
pub use robots::{BackendKind, Brand, RobotSettings};
pub use secret::Secret;
pub use server::{AddressRange, ServerSettings};
pub use thresholds::Thresholds;

/// The commented example that `uframe print-config` prints; a test checks that it parses.
pub const EXAMPLE_TOML: &str = include_str!("example.toml");

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Settings {
    /// Where the HTTP server listens; 0.0.0.0:8080 makes it reachable for tablets on the line.
    pub bind: SocketAddr,
    /// The SQLite file, created on first start. It is the only file uframe writes.
    pub database: PathBuf,
    /// How often the server re-runs SQLite's quick check of the whole database (it also runs
    /// at every start); `/healthz` reports what the last one found. Seconds.
    pub integrity_check_interval_s: u64,
    /// Password for the `admin` user created on first start; generated and logged once if unset.
    pub admin_password: Option<Secret>,
    pub robots: Vec<RobotSettings>,
    pub stations: Vec<StationSettings>,
    pub thresholds: Thresholds,
    /// A second listener for `/metrics` alone, without credentials (for a Prometheus on the
    /// plant network); on the main listener `/metrics` needs an API token.
    pub metrics_bind: Option<SocketAddr>,
    /// Receivers of signed events (frame accepted, frame due).
    pub webhooks: Vec<WebhookSettings>,
    pub webhook_retry: WebhookRetry,
    /// TLS and the trusted reverse proxies (`[server]`).
    pub server: ServerSettings,
}

/// A station is a place on the line (a table, a fixture) that owns user frames.
#[derive(Clone, Debug, serde::Serialize, Deserialize, PartialEq, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct StationSettings {
    pub name: String,
    #[serde(default)]
    pub description: String,
}

#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read the settings file {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("bad setting in {path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("bad setting `{key}`: {message}")]
    Invalid { key: String, message: String },
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            bind: SocketAddr::from(([127, 0, 0, 1], 8080)),
            database: PathBuf::from("uframe.db"),
            integrity_check_interval_s: 600,
            admin_password: None,
            robots: vec![RobotSettings::default_sim()],
            stations: vec![StationSettings {
                name: "station-1".into(),
                description: "Default station".into(),
            }],
            thresholds: Thresholds::default(),
            metrics_bind: None,
            webhooks: Vec::new(),
            webhook_retry: WebhookRetry::default(),
            server: ServerSettings::default(),
        }
    }
}

/// Values from the environment and the command line, which win over the file.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    pub bind: Option<SocketAddr>,
    pub database: Option<PathBuf>,
    pub admin_password: Option<Secret>,
}

impl Settings {
    /// Defaults, then the optional file.
    pub fn load(file: Option<&Path>) -> Result<Self, ConfigError> {
        let settings = match file {
            None => Self::default(),
            Some(path) => {
                let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
                    path: path.to_owned(),
                    source,
                })?;
                Self::from_toml(&text).map_err(|e| ConfigError::Parse {
                    path: path.to_owned(),
                    message: e.to_string(),
                })?
            }
        };
        settings.validate()?;
        Ok(settings)
    }

    /// Parses TOML text; the error message names the offending key and line.
    pub fn from_toml(text: &str) -> Result<Self, toml::de::Error> {
        toml::from_str(text)
    }

    pub fn with_overrides(mut self, overrides: Overrides) -> Self {
        if let Some(bind) = overrides.bind {
            self.bind = bind;
        }
        if let Some(database) = overrides.database {
            self.database = database;
        }
        if overrides.admin_password.is_some() {
            self.admin_password = overrides.admin_password;
        }
        self
    }

    /// Checks what types alone cannot: names present and unique, thresholds in order.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.robots.is_empty() {
            return Err(invalid("robots", "at least one [[robots]] entry is needed"));
        }
        if self.stations.is_empty() {
            return Err(invalid(
                "stations",
                "at least one [[stations]] entry is needed",
            ));
        }
        if self.integrity_check_interval_s == 0 {
            return Err(invalid(
                "integrity_check_interval_s",
                "must be at least 1 (seconds between checks of the database)",
            ));
        }
        unique_names("robots", self.robots.iter().map(|r| r.name.as_str()))?;
        unique_names("stations", self.stations.iter().map(|s| s.name.as_str()))?;
        for robot in &self.robots {
            robot.validate()?;
        }
        self.thresholds.validate()?;
        self.server.validate()?;
        api::validate(&self.webhooks, &self.webhook_retry)
    }

    pub fn robot(&self, name: &str) -> Option<&RobotSettings> {
        self.robots.iter().find(|r| r.name == name)
    }

    pub fn station(&self, name: &str) -> Option<&StationSettings> {
        self.stations.iter().find(|s| s.name == name)
    }
}

fn invalid(key: &str, message: impl Into<String>) -> ConfigError {
    ConfigError::Invalid {
        key: key.into(),
        message: message.into(),
    }
}

fn unique_names<'a>(key: &str, names: impl Iterator<Item = &'a str>) -> Result<(), ConfigError> {
    let mut seen = std::collections::HashSet::new();
    for name in names {
        if name.trim().is_empty() {
            return Err(invalid(&format!("{key}.name"), "a name must not be empty"));
        }
        if !seen.insert(name) {
            return Err(invalid(
                &format!("{key}.name"),
                format!("`{name}` appears twice"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_example_simulator_section_uncommented_is_the_default() {
        let uncommented: String = EXAMPLE_TOML
            .lines()
            .map(|l| match l.strip_prefix("# ") {
                Some(rest)
                    if !rest.starts_with('#')
                        && (rest.contains(" = ") || rest == "[robots.sim]")
                        && !l.contains("admin_password") =>
                {
                    rest
                }
                _ => l,
            })
            .map(|l| format!("{l}\n"))
            .collect();
        let settings = Settings::from_toml(&uncommented).expect("uncommented example parses");
        assert_eq!(
            settings.robots[0].sim,
            crate::robot::sim::SimConfig::default()
        );
    }

    #[test]
    fn the_example_ros_robot_uncommented_is_a_valid_ros1_robot_with_the_default_timings() {
        let start = EXAMPLE_TOML.find("#[[robots]]").expect("the ROS example");
        let uncommented: String = EXAMPLE_TOML[..start]
            .lines()
            .chain(EXAMPLE_TOML[start..].lines().map(|l| &l[1..]))
            .map(|l| format!("{l}\n"))
            .collect();
        let settings = Settings::from_toml(&uncommented).expect("uncommented example parses");
        settings.validate().expect("uncommented example is valid");
        let ros = settings.robots[1]
            .ros_config()
            .unwrap()
            .expect("a ROS robot");
        assert_eq!(
            ros.transport,
            crate::robot::ros::RosTransport::Ros1 {
                master_uri: "http://127.0.0.1:11311".into()
            }
        );
        assert_eq!(ros.goal_topic.as_deref(), Some("/cobot/goal"));
        assert_eq!(ros.tuning, crate::robot::ros::RosTuning::default());
    }

    #[test]
    fn a_ros_robot_without_its_topics_or_with_a_bad_url_is_refused_by_key() {
        for (robot, key) in [
            ("backend = \"ros1\"", "pose_topic"),
            ("backend = \"rosbridge\"\npose_topic = \"/p\"", "url"),
            (
                "backend = \"rosbridge\"\nurl = \"http://x\"\npose_topic = \"/p\"",
                "url",
            ),
            ("backend = \"ros1\"\npose_topic = \"p\"", "pose_topic"),
            (
                "backend = \"ros1\"\npose_topic = \"/p\"\n[robots.ros]\nmax_pose_age_s = -1",
                "ros",
            ),
            (
                "backend = \"ros2\"\ndomain_id = 233\npose_topic = \"/p\"",
                "domain_id",
            ),
            (
                "backend = \"rosbridge\"\nurl = \"ws://x\"\nros_version = \"3\"\npose_topic = \"/p\"",
                "ros_version",
            ),
        ] {
            let toml = format!("[[robots]]\nname = \"r\"\n{robot}\n");
            let err = match Settings::from_toml(&toml) {
                Err(e) => e.to_string(),
                Ok(s) => s.validate().expect_err(&toml).to_string(),
            };
            assert!(err.contains(key), "{toml}: {err}");
        }
    }

    #[test]
    fn a_ros2_robot_joins_its_domain_and_a_rosbridge_one_names_its_ros_version() {
        let toml = "[[robots]]\nname = \"ur\"\nbackend = \"ros2\"\ndomain_id = 42\npose_topic = \"/ur/tcp_pose\"\n\
                    [[robots]]\nname = \"ur-bridge\"\nbackend = \"rosbridge\"\nurl = \"ws://cell:9090\"\n\
                    ros_version = \"2\"\npose_topic = \"/ur/tcp_pose\"\n";
        let settings = Settings::from_toml(toml).expect("parses");
        settings.validate().expect("valid");
        let transports: Vec<_> = settings
            .robots
            .iter()
            .map(|r| r.ros_config().unwrap().unwrap().transport)
            .collect();
        use crate::robot::ros::{RosTransport, RosVersion};
        assert_eq!(
            transports,
            [
                RosTransport::Ros2 { domain_id: 42 },
                RosTransport::Rosbridge {
                    url: "ws://cell:9090".into(),
                    version: RosVersion::Ros2
                },
            ]
        );
    }

    #[test]
    fn the_example_parses_and_validates() {
        let settings = Settings::from_toml(EXAMPLE_TOML).expect("example parses");
        settings.validate().expect("example is valid");
        assert!(settings.robot("sim-1").is_some());
    }

    #[test]
    fn defaults_have_one_sim_robot_and_one_station() {
        let settings = Settings::default();
        settings.validate().expect("defaults are valid");
        assert_eq!(settings.robots.len(), 1);
        assert_eq!(settings.robots[0].name, "sim-1");
        assert_eq!(settings.stations[0].name, "station-1");
    }

    #[test]
    fn an_unknown_key_is_named() {
        let err = Settings::from_toml("bnid = \"0.0.0.0:1\"").unwrap_err();
        assert!(err.to_string().contains("bnid"), "{err}");
        let err = Settings::from_toml("[thresholds]\ngreen = 1.0").unwrap_err();
        assert!(err.to_string().contains("green"), "{err}");
    }

    #[test]
    fn duplicate_robots_are_refused() {
        let text = "[[robots]]\nname = \"a\"\n[[robots]]\nname = \"a\"\n";
        let err = Settings::from_toml(text).unwrap().validate().unwrap_err();
        assert!(err.to_string().contains("robots.name"), "{err}");
    }
}
