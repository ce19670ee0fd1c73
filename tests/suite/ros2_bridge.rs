//! The rosbridge backend against a real ROS 2 graph: rosbridge-server-rs on the ROS 2 wheels
//! (Kilted, Fast DDS) in front of the rclpy robot driver `tests/ros2/robot_node.py`. A
//! five-point calibration and a verification run through the REST API, a session that survives
//! the driver restarting, and the faults a real server shows (NaN and ±inf come as `null`).
//! See `common::ros2` for what they need and when they skip.

use std::time::Duration;

use crate::common::ros_graph::{
    calibrate_and_verify, robot_connection, server_with, survive_driver_restart, wait_connected,
};
use crate::common::ros2::{Ros2RobotNode, graph, rosbridge};
use uframe::config::{BackendKind, RobotSettings};
use uframe::robot::RobotError;
use uframe::robot::ros::RosVersion;

fn bridge_robot(name: &str, url: &str, ns: &str) -> RobotSettings {
    RobotSettings {
        name: name.into(),
        backend: BackendKind::Rosbridge,
        url: Some(url.into()),
        ros_version: RosVersion::Ros2,
        pose_topic: Some(format!("{ns}/tcp_pose")),
        goal_topic: Some(format!("{ns}/goal")),
        probe_topic: Some(format!("{ns}/probe")),
        ..RobotSettings::default_sim()
    }
}

fn namespace(test: &str) -> String {
    format!("/uframe_test_{}_{test}", std::process::id())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn five_point_calibration_through_rosbridge_on_ros2() {
    let test = "five_point_calibration_through_rosbridge_on_ros2";
    let (Some(graph), Some(url)) = (graph(test), rosbridge(test)) else {
        return;
    };
    let ns = namespace("bridge_a");
    let _driver = Ros2RobotNode::start(&graph, &ns, "");
    calibrate_and_verify(bridge_robot("cobot-ros2-bridge", &url, &ns)).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_session_survives_the_ros2_driver_restarting_behind_rosbridge() {
    let test = "a_session_survives_the_ros2_driver_restarting_behind_rosbridge";
    let (Some(graph), Some(url)) = (graph(test), rosbridge(test)) else {
        return;
    };
    let ns = namespace("bridge_b");
    let driver = Ros2RobotNode::start(&graph, &ns, "");
    survive_driver_restart(bridge_robot("cobot-ros2-b", &url, &ns), driver, || {
        Ros2RobotNode::start(&graph, &ns, "")
    })
    .await;
}

/// A probe that reads NaN goes through rosbridge-server-rs as `null`; it reads out of range
/// with that reason. A pose with a NaN is refused, and the robot says why.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn nan_from_a_ros2_driver_is_refused_with_its_reason_through_rosbridge() {
    let test = "nan_from_a_ros2_driver_is_refused_with_its_reason_through_rosbridge";
    let (Some(graph), Some(url)) = (graph(test), rosbridge(test)) else {
        return;
    };
    let ns = namespace("bridge_nan");
    let _driver = Ros2RobotNode::start(&graph, &ns, "nan_probe");
    let dir = tempfile::tempdir().unwrap();
    let (_server, _api, fleet) = server_with(&dir, bridge_robot("cobot-nan", &url, &ns)).await;
    let robot = fleet.get("cobot-nan").unwrap().backend.clone();
    wait_connected(robot.as_ref(), Duration::from_secs(20)).await;
    let mut probe = robot.read_probe().await;
    for _ in 0..100 {
        if matches!(probe, Err(RobotError::ProbeOutOfRange { .. })) {
            break;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
        probe = robot.read_probe().await;
    }
    let said = probe.unwrap_err().to_string();
    assert!(
        said.contains("out of range") && said.contains("data is null"),
        "{said}"
    );

    let bad_ns = namespace("bridge_nan_pose");
    let _bad = Ros2RobotNode::start(&graph, &bad_ns, "nan_pose");
    let dir = tempfile::tempdir().unwrap();
    let (_server, api_bad, fleet) =
        server_with(&dir, bridge_robot("cobot-nan-pose", &url, &bad_ns)).await;
    let bad = fleet.get("cobot-nan-pose").unwrap().backend.clone();
    let mut reason = String::new();
    for _ in 0..200 {
        let connection = robot_connection(&api_bad, "cobot-nan-pose").await;
        reason = connection["reason"].as_str().unwrap_or_default().to_owned();
        if reason.contains("pose.position.x is null") {
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    assert!(reason.contains("no usable pose"), "{reason}");
    assert!(reason.contains("pose.position.x is null"), "{reason}");
    assert!(bad.tcp().await.is_err());
}
