//! A real ROS 2 graph for the ROS 2 tests: the rclpy robot driver `tests/ros2/robot_node.py`,
//! run by the Python in `UFRAME_ROS2_PYTHON` (the one with the ROS 2 wheels), on the DDS
//! domain `ROS_DOMAIN_ID`; and for the rosbridge tests the rosbridge-server-rs at
//! `UFRAME_ROS2_ROSBRIDGE_URL`, on that domain. DDS finds its peers by multicast, so `.ci/run`
//! runs them in a network namespace whose loopback carries multicast.
//!
//! Without these the tests skip and print why, unless `CI` or `UFRAME_REQUIRE_ROS2` is set:
//! then they fail, so CI cannot pass without really running them.

use std::process::{Child, Command, Stdio};

/// Where the ROS 2 graph is.
pub struct Ros2Graph {
    pub python: String,
    /// The DDS domain of the graph, from `ROS_DOMAIN_ID` (ROS 2's default 0 without it).
    pub domain_id: u16,
}

fn required() -> bool {
    ["CI", "UFRAME_REQUIRE_ROS2"]
        .iter()
        .any(|v| std::env::var(v).is_ok_and(|v| !v.is_empty() && v != "0" && v != "false"))
}

fn skip_or_fail<T>(test: &str, why: String) -> Option<T> {
    if required() {
        panic!("{test} needs ROS 2, and CI requires it: {why}");
    }
    eprintln!("SKIPPED {test}: {why}");
    None
}

/// The ROS 2 graph when it is here to test against; `None` (after printing why) when it is not
/// and it is not required.
pub fn graph(test: &str) -> Option<Ros2Graph> {
    let Ok(python) = std::env::var("UFRAME_ROS2_PYTHON") else {
        return skip_or_fail(
            test,
            "UFRAME_ROS2_PYTHON does not name a Python with the ROS 2 wheels (see .ci/run)".into(),
        );
    };
    let imports = Command::new(&python)
        .args(["-c", "import rclpy, geometry_msgs.msg, std_msgs.msg"])
        .status();
    if !imports.is_ok_and(|s| s.success()) {
        return skip_or_fail(
            test,
            format!(
                "{python} cannot import rclpy (pip install 'ros-rclpy[fastrtps]' ros-geometry-msgs ros-std-msgs)"
            ),
        );
    }
    let domain_id = match std::env::var("ROS_DOMAIN_ID") {
        Err(_) => 0,
        Ok(id) => match id.parse() {
            Ok(id) => id,
            Err(_) => return skip_or_fail(test, format!("ROS_DOMAIN_ID={id:?} is not a number")),
        },
    };
    Some(Ros2Graph { python, domain_id })
}

/// The rosbridge-server-rs in front of the graph, `ws://…`.
pub fn rosbridge(test: &str) -> Option<String> {
    match std::env::var("UFRAME_ROS2_ROSBRIDGE_URL") {
        Ok(url) => Some(url),
        Err(_) => skip_or_fail(
            test,
            "UFRAME_ROS2_ROSBRIDGE_URL does not name a ROS 2 rosbridge server (see .ci/run)".into(),
        ),
    }
}

/// The rclpy robot driver, under namespace `ns`; killed when dropped.
pub struct Ros2RobotNode {
    child: Child,
}

impl Ros2RobotNode {
    /// `fault` is the driver's `fault` parameter: "" for none, "nan_probe", "nan_pose".
    pub fn start(graph: &Ros2Graph, ns: &str, fault: &str) -> Self {
        let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/ros2/robot_node.py");
        let child = Command::new(&graph.python)
            .arg(script)
            .args(["--ros-args", "-r", &format!("__ns:={ns}")])
            .args(["-p", &format!("fault:={fault:?}")])
            .env("ROS_DOMAIN_ID", graph.domain_id.to_string())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("the rclpy robot node starts");
        Self { child }
    }

    fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Ros2RobotNode {
    fn drop(&mut self) {
        self.kill();
    }
}
