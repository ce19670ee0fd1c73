//! The ROS 1 backend against a real ROS graph: roscore from Debian's packages and the rospy
//! robot driver `tests/ros/robot_node.py`. A five-point calibration runs through the server's
//! REST API on it, and another survives the driver being stopped and started again in the
//! middle of the session. ROS 1 itself checks the generated messages' MD5 sums on every
//! connection, so poses arriving at all proves the definitions in `ros/msg` match.
//!
//! `.ci/run` starts roscore and one driver (namespace in `UFRAME_ROS_ROBOT_NS`); without it a
//! test starts its own driver. See `common::ros` for when these tests skip.

use std::time::{Duration, Instant};

use crate::common::api::{Api, capture_refused_offline, create_session, create_token};
use crate::common::ros::{RobotNode, graph};
use crate::common::{self, FIVE, signed_in};
use nalgebra::{Rotation3, Vector3};
use reqwest::StatusCode;
use serde_json::{Value, json};
use uframe::calib::Frame;
use uframe::config::{BackendKind, RobotSettings};
use uframe::fleet::Fleet;
use uframe::robot::{ConnectionState, RobotBackend};

/// Where the markers really are: the user frame the driver's table defines, robot frame.
fn true_frame() -> Frame {
    Frame::new(
        Rotation3::from_axis_angle(&Vector3::z_axis(), 30f64.to_radians()).into_inner(),
        Vector3::new(420.0, -110.0, 0.0),
    )
    .expect("a rotation")
}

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

async fn server_with(
    dir: &tempfile::TempDir,
    robot: RobotSettings,
) -> (uframe::server::RunningServer, Api, Fleet) {
    let mut settings = common::settings(&common::db_path(dir));
    settings.robots = vec![robot];
    let (server, base, fleet) = common::start_with(settings).await;
    let browser = signed_in(&base).await;
    let token = create_token(&browser, "mes", "write").await;
    (server, Api::new(&base, Some(&token)), fleet)
}

async fn wait_connected(robot: &dyn RobotBackend, within: Duration) {
    let deadline = Instant::now() + within;
    loop {
        let state = robot.watch().borrow().connection.clone();
        if state == ConnectionState::Connected && robot.tcp().await.is_ok() {
            return;
        }
        assert!(
            Instant::now() < deadline,
            "robot {} did not connect within {within:?}: {state:?}",
            robot.name()
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

async fn robot_connection(api: &Api, name: &str) -> Value {
    let robots = api.get("/api/v1/robots").await;
    assert_eq!(robots.status, StatusCode::OK, "{}", robots.json);
    robots
        .json
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["name"] == name)
        .unwrap()["connection"]
        .clone()
}

fn marker_robot_mm(session: &Value, marker: &str) -> Vector3<f64> {
    let m = session["markers"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == marker)
        .unwrap();
    let u: Vec<f64> = m["user_mm"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    true_frame().to_robot(&Vector3::new(u[0], u[1], u[2]))
}

/// Plays the operator: puts the tip on the marker (through the robot's goal topic), then
/// captures it through the API.
async fn capture(api: &Api, robot: &dyn RobotBackend, id: i64, session: &Value, marker: &str) {
    robot
        .move_linear(marker_robot_mm(session, marker), 100.0)
        .await
        .unwrap_or_else(|e| panic!("moving onto {marker}: {e}"));
    let captured = api
        .post(
            &format!("/api/v1/sessions/{id}/captures"),
            json!({"marker": marker}),
        )
        .await;
    assert_eq!(
        captured.status,
        StatusCode::CREATED,
        "{marker}: {}",
        captured.json
    );
}

/// Solves and accepts; checks the frame found is the driver's table frame. Returns the
/// accepted frame version's id.
async fn solve_and_accept(api: &Api, id: i64) -> i64 {
    let solved = api
        .post(&format!("/api/v1/sessions/{id}/solve"), json!({}))
        .await;
    assert_eq!(solved.status, StatusCode::OK, "{}", solved.json);
    let frame: Frame = serde_json::from_value(solved.json["solution"]["frame"].clone()).unwrap();
    let delta = true_frame().difference(&frame);
    assert!(
        delta.translation_mm < 0.1 && delta.rotation_deg < 0.02,
        "the fit is {delta:?} away from the true frame: {}",
        solved.json
    );
    let rms = solved.json["solution"]["quality"]["rms_mm"]
        .as_f64()
        .unwrap();
    assert!(rms < 0.05, "rms {rms} mm");
    let accepted = api
        .post(&format!("/api/v1/sessions/{id}/accept"), json!({}))
        .await;
    assert_eq!(accepted.status, StatusCode::CREATED, "{}", accepted.json);
    accepted.json["id"]
        .as_i64()
        .expect("the frame version's id")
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
    let dir = tempfile::tempdir().unwrap();
    let (_server, api, fleet) = server_with(&dir, ros_robot("cobot-1", &master, &ns)).await;
    let robot = fleet.get("cobot-1").unwrap().backend.clone();
    wait_connected(robot.as_ref(), Duration::from_secs(20)).await;
    assert_eq!(
        robot_connection(&api, "cobot-1").await["state"],
        "connected"
    );
    let caps = robot.capabilities();
    assert!(caps.can_move && caps.has_probe && !caps.simulated);

    let (id, session) = create_session(&api, "cobot-1", "iso5-close", "fixture").await;
    for marker in FIVE {
        capture(&api, robot.as_ref(), id, &session, marker).await;
    }
    let frame = solve_and_accept(&api, id).await;

    // An ISO 9283 verification of the new frame runs on the real robot too: goals out, poses
    // and probe readings in.
    let started = api
        .post(
            &format!("/api/v1/frames/{frame}/verifications"),
            json!({"cycles": 2, "mode": "fixed"}),
        )
        .await;
    assert_eq!(started.status, StatusCode::ACCEPTED, "{}", started.json);
    let run = started.json["id"].as_i64().unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    let done = loop {
        let r = api.get(&format!("/api/v1/verifications/{run}")).await;
        if !matches!(r.json["state"].as_str(), Some("running" | "paused")) {
            break r.json;
        }
        assert!(
            Instant::now() < deadline,
            "the run did not finish: {}",
            r.json
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    };
    assert_eq!(done["state"], "completed", "{done}");
    let rp_all = done["result"]["rp_all_mm"].as_f64().unwrap();
    // The driver goes exactly where it is sent; its probe reads with 0.01 mm noise.
    assert!(rp_all > 0.0 && rp_all < 0.1, "RP_all {rp_all} mm: {done}");
    // The probe stands off the table by the runner's standoff: AP is near zero.
    for pose in done["result"]["poses"].as_array().unwrap() {
        let ap = pose["ap_mm"].as_f64().unwrap();
        assert!(ap.abs() < 0.1, "AP {ap} mm: {pose}");
    }

    // The probe reads the tip's height above the table, metres on the wire, mm here.
    let z = robot.tcp().await.unwrap().position_mm.z;
    let probe = robot.read_probe().await.unwrap();
    assert!((probe - z).abs() < 0.1, "probe {probe} mm at z {z} mm");
    assert!(probe > 0.5, "the tip is above the table: {probe} mm");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_session_survives_the_robot_driver_restarting() {
    let Some(master) = graph("a_session_survives_the_robot_driver_restarting") else {
        return;
    };
    let ns = format!("/uframe_test_{}_b", std::process::id());
    let node = RobotNode::start(&master, &ns);
    let dir = tempfile::tempdir().unwrap();
    let (_server, api, fleet) = server_with(&dir, ros_robot("cobot-2", &master, &ns)).await;
    let robot = fleet.get("cobot-2").unwrap().backend.clone();
    wait_connected(robot.as_ref(), Duration::from_secs(20)).await;

    let (id, session) = create_session(&api, "cobot-2", "iso5-close", "fixture").await;
    for marker in &FIVE[..2] {
        capture(&api, robot.as_ref(), id, &session, marker).await;
    }

    // The driver goes away in the middle of the session.
    node.stop();
    tokio::time::sleep(Duration::from_secs(1)).await;
    capture_refused_offline(&api, id, "P3").await;
    let connection = robot_connection(&api, "cobot-2").await;
    assert_ne!(connection["state"], "connected", "{connection}");
    assert!(
        connection["reason"]
            .as_str()
            .is_some_and(|r| r.contains("tcp_pose")),
        "{connection}"
    );

    // Nothing was lost: the two captures are still there.
    let kept = api.get(&format!("/api/v1/sessions/{id}")).await;
    let captured = kept.json["markers"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|m| !m["capture"].is_null())
        .count();
    assert_eq!(captured, 2, "{}", kept.json);

    // It comes back; the backend reconnects by itself and the session goes on.
    let _node = RobotNode::start(&master, &ns);
    wait_connected(robot.as_ref(), Duration::from_secs(30)).await;
    for marker in &FIVE[2..] {
        capture(&api, robot.as_ref(), id, &session, marker).await;
    }
    solve_and_accept(&api, id).await;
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
