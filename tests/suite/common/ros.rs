//! A real ROS 1 graph for the ROS tests: the master named by `ROS_MASTER_URI` (roscore on
//! 127.0.0.1:11311 by default) and the rospy robot driver in `tests/ros/robot_node.py`.
//!
//! Without a reachable master or rospy the tests skip and print why, unless `CI` or
//! `UFRAME_REQUIRE_ROS` is set: then they fail, so CI cannot pass without really running them.

use std::net::{TcpStream, ToSocketAddrs};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

pub const DEFAULT_MASTER_URI: &str = "http://127.0.0.1:11311";
/// Debian's interpreter: the one that sees the rospy package.
const PYTHON: &str = "/usr/bin/python3";

pub fn master_uri() -> String {
    std::env::var("ROS_MASTER_URI").unwrap_or_else(|_| DEFAULT_MASTER_URI.into())
}

fn required() -> bool {
    ["CI", "UFRAME_REQUIRE_ROS"]
        .iter()
        .any(|v| std::env::var(v).is_ok_and(|v| !v.is_empty() && v != "0" && v != "false"))
}

/// The ROS master's URI when ROS is here to test against; `None` (after printing why) when
/// it is not and it is not required.
pub fn graph(test: &str) -> Option<String> {
    let uri = master_uri();
    let problem = if !std::path::Path::new(PYTHON).exists()
        || !Command::new(PYTHON)
            .args(["-c", "import rospy, geometry_msgs.msg, std_msgs.msg"])
            .status()
            .is_ok_and(|s| s.success())
    {
        Some(format!(
            "{PYTHON} cannot import rospy (apt-get install python3-rospy python3-roslaunch python3-geometry-msgs python3-std-srvs)"
        ))
    } else if !reachable(&uri) {
        Some(format!("no ROS master answers at {uri} (start roscore)"))
    } else {
        None
    };
    match problem {
        None => Some(uri),
        Some(why) if required() => panic!("{test} needs ROS 1, and CI requires it: {why}"),
        Some(why) => {
            eprintln!("SKIPPED {test}: {why}");
            None
        }
    }
}

fn reachable(uri: &str) -> bool {
    let host_port = uri
        .trim_start_matches("http://")
        .trim_end_matches('/')
        .to_string();
    host_port
        .to_socket_addrs()
        .ok()
        .and_then(|mut addrs| addrs.next())
        .is_some_and(|addr| TcpStream::connect_timeout(&addr, Duration::from_secs(1)).is_ok())
}

/// The rospy robot driver, started under namespace `ns`; killed when dropped.
pub struct RobotNode {
    child: Child,
}

impl RobotNode {
    pub fn start(master_uri: &str, ns: &str) -> Self {
        let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/ros/robot_node.py");
        let child = Command::new(PYTHON)
            .arg(script)
            .arg(format!("__ns:={ns}"))
            .env("ROS_MASTER_URI", master_uri)
            .stdout(Stdio::null())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("the rospy robot node starts");
        Self { child }
    }

    fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for RobotNode {
    fn drop(&mut self) {
        self.kill();
    }
}
