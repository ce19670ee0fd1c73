//! The ROS 1 backend against a real ROS graph: roscore from Debian's packages and the rospy
//! robot driver `tests/ros/robot_node.py`. A five-point calibration runs through the server's
//! REST API on it, and another survives the driver being stopped and started again in the
//! middle of the session. ROS 1 itself checks the generated messages' MD5 sums on every
//! connection, so poses arriving at all proves the definitions in `ros/msg` match.
//!
//! `.ci/run` starts roscore and one driver (namespace in `UFRAME_ROS_ROBOT_NS`); without it a
//! test starts its own driver. See `common::ros` for when these tests skip.

use std::time::Duration;

use crate::common::ros::{RobotNode, graph};
use crate::common::ros_graph::{
    calibrate_and_verify, server_with, survive_driver_restart, wait_connected,
};
use nalgebra::{Rotation3, Vector3};
use uframe::config::{BackendKind, RobotSettings};

fn ros_robot(name: &str, master_uri: &str, ns: &str) -> RobotSettings {
    RobotSettings {
        name: name.into(),
        backend: BackendKind::Ros1,
        master_uri: Some(master_uri.into()),
        pose_topic: Some(format!("{ns}/tcp_pose")),
        goal_topic: Some(format!("{ns}/goal")),
        probe_topic: Some(format!("{ns}/probe")),
        ..RobotSettings::default_sim()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn five_point_calibration_through_a_real_ros_graph() {
    let Some(master) = graph("five_point_calibration_through_a_real_ros_graph") else {
        return;
    };
    // The driver `.ci/run` started, or our own.
    let (ns, _node) = match std::env::var("UFRAME_ROS_ROBOT_NS") {
        Ok(ns) => (ns, None),
        Err(_) => {
            let ns = format!("/uframe_test_{}_a", std::process::id());
            let node = RobotNode::start(&master, &ns);
            (ns, Some(node))
        }
    };
    calibrate_and_verify(ros_robot("cobot-1", &master, &ns)).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_session_survives_the_robot_driver_restarting() {
    let Some(master) = graph("a_session_survives_the_robot_driver_restarting") else {
        return;
    };
    let ns = format!("/uframe_test_{}_b", std::process::id());
    let node = RobotNode::start(&master, &ns);
    survive_driver_restart(ros_robot("cobot-2", &master, &ns), node, || {
        RobotNode::start(&master, &ns)
    })
    .await;
}

/// The landmark topic on the real graph: the driver's detector publishes the landmark's pose
/// while the camera is above it, and nothing otherwise; uframe reads it in mm and refuses a
/// stale one with what to do.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_landmark_is_detected_through_the_landmark_topic() {
    let Some(master) = graph("a_landmark_is_detected_through_the_landmark_topic") else {
        return;
    };
    let ns = format!("/uframe_test_{}_l", std::process::id());
    let _node = RobotNode::start(&master, &ns);
    let dir = tempfile::tempdir().unwrap();
    let settings = RobotSettings {
        landmark_topic: Some(format!("{ns}/landmark_pose")),
        ..ros_robot("cobot-3", &master, &ns)
    };
    let (_server, _api, fleet) = server_with(&dir, settings).await;
    let robot = fleet.get("cobot-3").unwrap().backend.clone();
    wait_connected(robot.as_ref(), Duration::from_secs(20)).await;
    assert!(robot.capabilities().landmarks);

    // The driver's landmark: (500, 100, 0) mm, turned 0.3 rad about z.
    let landmark_mm = Vector3::new(500.0, 100.0, 0.0);
    robot
        .move_linear(landmark_mm + Vector3::new(0.0, 0.0, 200.0), 250.0)
        .await
        .unwrap();
    tokio::time::sleep(Duration::from_millis(300)).await;
    let seen = robot.detect_landmark().await.unwrap();
    assert!((seen.position_mm - landmark_mm).norm() < 0.1, "{seen:?}");
    let turned = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3);
    assert!((seen.rotation - turned.matrix()).norm() < 1e-4, "{seen:?}");

    // Away from it the detector falls silent, and the detection is refused as stale.
    robot
        .move_linear(landmark_mm + Vector3::new(300.0, 0.0, 200.0), 250.0)
        .await
        .unwrap();
    tokio::time::sleep(Duration::from_millis(800)).await;
    let stale = robot.detect_landmark().await.unwrap_err().to_string();
    assert!(stale.contains("has not seen a landmark for"), "{stale}");
}
