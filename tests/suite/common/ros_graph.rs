//! What the tests on a real ROS graph share, ROS 1 or ROS 2, native or through rosbridge: the
//! drivers' table frame, a server with one ROS robot, playing the operator through the REST
//! API, solving against the true frame, and a verification run.

use std::time::{Duration, Instant};

use nalgebra::{Rotation3, Vector3};
use reqwest::StatusCode;
use serde_json::{Value, json};
use uframe::calib::Frame;
use uframe::config::RobotSettings;
use uframe::fleet::Fleet;
use uframe::robot::{ConnectionState, RobotBackend};

use super::api::{Api, capture_refused_offline, create_session, create_token};
use super::{self as common, FIVE, signed_in};

/// Where the markers really are: the user frame the driver's table defines, robot frame.
pub fn true_frame() -> Frame {
    Frame::new(
        Rotation3::from_axis_angle(&Vector3::z_axis(), 30f64.to_radians()).into_inner(),
        Vector3::new(420.0, -110.0, 0.0),
    )
    .expect("a rotation")
}

pub async fn server_with(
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

pub async fn wait_connected(robot: &dyn RobotBackend, within: Duration) {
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

pub async fn robot_connection(api: &Api, name: &str) -> Value {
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

pub fn marker_robot_mm(session: &Value, marker: &str) -> Vector3<f64> {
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
pub async fn capture(api: &Api, robot: &dyn RobotBackend, id: i64, session: &Value, marker: &str) {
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
pub async fn solve_and_accept(api: &Api, id: i64) -> i64 {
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

/// Runs an ISO 9283 verification of frame version `frame` on the real robot (goals out, poses
/// and probe readings in) and checks that it completes with the driver's figures.
pub async fn verify(api: &Api, frame: i64) {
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
}

/// How many of the session's markers are captured.
pub async fn captured(api: &Api, id: i64) -> usize {
    let kept = api.get(&format!("/api/v1/sessions/{id}")).await;
    kept.json["markers"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|m| !m["capture"].is_null())
        .count()
}

/// A five-point calibration through the REST API on the robot `robot` configures, the fit
/// checked against the driver's true frame; an ISO 9283 verification of the accepted frame;
/// and the probe reading the tip's height above the table.
pub async fn calibrate_and_verify(robot: RobotSettings) {
    let name = robot.name.clone();
    let dir = tempfile::tempdir().unwrap();
    let (_server, api, fleet) = server_with(&dir, robot).await;
    let robot = fleet.get(&name).unwrap().backend.clone();
    wait_connected(robot.as_ref(), Duration::from_secs(20)).await;
    assert_eq!(robot_connection(&api, &name).await["state"], "connected");
    let caps = robot.capabilities();
    assert!(caps.can_move && caps.has_probe && !caps.simulated);

    let (id, session) = create_session(&api, &name, "iso5-close", "fixture").await;
    for marker in FIVE {
        capture(&api, robot.as_ref(), id, &session, marker).await;
    }
    let frame = solve_and_accept(&api, id).await;
    verify(&api, frame).await;

    // The probe reads the tip's height above the table, metres on the wire, mm here.
    let z = robot.tcp().await.unwrap().position_mm.z;
    let probe = robot.read_probe().await.unwrap();
    assert!((probe - z).abs() < 0.1, "probe {probe} mm at z {z} mm");
    assert!(probe > 0.5, "the tip is above the table: {probe} mm");
}

/// A session on the robot `robot` configures, whose driver `driver` goes away after two
/// captures: captures are refused with the pose topic named, nothing is lost, and once
/// `restart` has started the driver again the backend reconnects by itself and the session
/// finishes.
pub async fn survive_driver_restart<D>(
    robot: RobotSettings,
    driver: D,
    restart: impl FnOnce() -> D,
) {
    let name = robot.name.clone();
    let dir = tempfile::tempdir().unwrap();
    let (_server, api, fleet) = server_with(&dir, robot).await;
    let robot = fleet.get(&name).unwrap().backend.clone();
    wait_connected(robot.as_ref(), Duration::from_secs(20)).await;

    let (id, session) = create_session(&api, &name, "iso5-close", "fixture").await;
    for marker in &FIVE[..2] {
        capture(&api, robot.as_ref(), id, &session, marker).await;
    }

    // The driver goes away in the middle of the session.
    drop(driver);
    tokio::time::sleep(Duration::from_secs(1)).await;
    capture_refused_offline(&api, id, "P3").await;
    let connection = robot_connection(&api, &name).await;
    assert_ne!(connection["state"], "connected", "{connection}");
    assert!(
        connection["reason"]
            .as_str()
            .is_some_and(|r| r.contains("tcp_pose")),
        "{connection}"
    );

    // Nothing was lost: the two captures are still there.
    assert_eq!(captured(&api, id).await, 2);

    // It comes back; the backend reconnects by itself and the session goes on.
    let _driver = restart();
    wait_connected(robot.as_ref(), Duration::from_secs(30)).await;
    for marker in &FIVE[2..] {
        capture(&api, robot.as_ref(), id, &session, marker).await;
    }
    solve_and_accept(&api, id).await;
}
