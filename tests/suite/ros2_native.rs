//! The native ROS 2 backend (DDS, ros2-client on RustDDS) against a real ROS 2 graph: the
//! rclpy robot driver `tests/ros2/robot_node.py` on the ROS 2 wheels (Kilted, Fast DDS). A
//! five-point calibration and a verification run through the REST API, and a session that
//! survives the driver restarting. DDS itself matches the message types by name and layout,
//! so poses arriving and goals followed prove the ROS 2 layouts in `ros2_msgs.rs`.
//! See `common::ros2` for what they need and when they skip.

use std::time::Duration;

use crate::common::ros_graph::{
    calibrate_and_verify, robot_connection, server_with, survive_driver_restart, wait_connected,
};
use crate::common::ros2::{Ros2Graph, Ros2RobotNode, graph};
use uframe::config::{BackendKind, RobotSettings};

fn native_robot(name: &str, graph: &Ros2Graph, ns: &str) -> RobotSettings {
    RobotSettings {
        name: name.into(),
        backend: BackendKind::Ros2,
        domain_id: Some(graph.domain_id),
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
async fn five_point_calibration_natively_on_ros2() {
    let Some(graph) = graph("five_point_calibration_natively_on_ros2") else {
        return;
    };
    let ns = namespace("native_a");
    let _driver = Ros2RobotNode::start(&graph, &ns, "");
    calibrate_and_verify(native_robot("cobot-ros2", &graph, &ns)).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_session_survives_the_ros2_driver_restarting_natively() {
    let Some(graph) = graph("a_session_survives_the_ros2_driver_restarting_natively") else {
        return;
    };
    let ns = namespace("native_b");
    let driver = Ros2RobotNode::start(&graph, &ns, "");
    survive_driver_restart(native_robot("cobot-ros2-b", &graph, &ns), driver, || {
        Ros2RobotNode::start(&graph, &ns, "")
    })
    .await;
}

/// NaN travels in CDR as NaN: the probe reads out of range as "NaN mm", as on ROS 1.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_nan_probe_reads_out_of_range_natively_on_ros2() {
    let Some(graph) = graph("a_nan_probe_reads_out_of_range_natively_on_ros2") else {
        return;
    };
    let ns = namespace("native_nan");
    let _driver = Ros2RobotNode::start(&graph, &ns, "nan_probe");
    let dir = tempfile::tempdir().unwrap();
    let (_server, api, fleet) = server_with(&dir, native_robot("cobot-nan", &graph, &ns)).await;
    let robot = fleet.get("cobot-nan").unwrap().backend.clone();
    wait_connected(robot.as_ref(), Duration::from_secs(20)).await;
    assert_eq!(
        robot_connection(&api, "cobot-nan").await["state"],
        "connected"
    );
    let mut said = String::new();
    for _ in 0..100 {
        said = match robot.read_probe().await {
            Ok(mm) => format!("{mm} mm"),
            Err(e) => e.to_string(),
        };
        if said.contains("out of range") {
            break;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert!(said.contains("out of range (NaN mm)"), "{said}");
}
