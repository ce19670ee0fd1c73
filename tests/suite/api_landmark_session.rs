//! Landmark calibration sessions over the REST API on the simulator with its wrist camera:
//! four landmarks at the corners of the work area recover the simulator's true frame, one
//! landmark gives the RPS frame, and every wrong step is refused with a reason.

use std::sync::Arc;

use nalgebra::{Vector2, Vector3};
use reqwest::StatusCode;
use serde_json::{Value, json};
use uframe::config::RobotSettings;
use uframe::fleet::{Fleet, FleetRobot};
use uframe::robot::sim::SimRobot;
use uframe::server;

use crate::common::api::{Api, assert_problem, create_session, until_stopped, writer};
use crate::common::{self, simulator::seeded};

/// The server on the simulator `robot`, kept by the test for its truth.
async fn server_on(
    dir: &tempfile::TempDir,
    robot: Arc<SimRobot>,
) -> (server::RunningServer, String) {
    let fleet = Fleet::new([FleetRobot {
        settings: RobotSettings::default_sim(),
        backend: robot,
    }]);
    let server = server::start(common::settings(&common::db_path(dir)), fleet)
        .await
        .unwrap();
    let base = format!("http://{}", server.addr);
    (server, base)
}

/// Brings the simulated camera above `landmark` and captures it from the camera.
async fn guide_and_detect(api: &Api, id: i64, landmark: &str) -> Value {
    let guided = api
        .post(
            &format!("/api/v1/sessions/{id}/sim/camera-guide"),
            json!({"marker": landmark}),
        )
        .await;
    assert_eq!(guided.status, StatusCode::OK, "{}", guided.json);
    let captured = api
        .post(
            &format!("/api/v1/sessions/{id}/landmark-captures"),
            json!({"landmark": landmark}),
        )
        .await;
    assert_eq!(captured.status, StatusCode::CREATED, "{}", captured.json);
    captured.json
}

/// Solves and accepts session `id`; returns the solution and the frame version.
async fn solve_and_accept(api: &Api, id: i64) -> (Value, Value) {
    let solved = api
        .post(&format!("/api/v1/sessions/{id}/solve"), json!({}))
        .await;
    assert_eq!(solved.status, StatusCode::OK, "{}", solved.json);
    let accepted = api
        .post(&format!("/api/v1/sessions/{id}/accept"), json!({}))
        .await;
    assert_eq!(accepted.status, StatusCode::CREATED, "{}", accepted.json);
    (solved.json, accepted.json)
}

fn matrix(frame: &Value) -> [[f64; 4]; 4] {
    serde_json::from_value(frame["matrix"].clone()).unwrap()
}

/// Where the tip physically lands when sent to user (x, y) through `m`, against where that
/// point of the (bowed) table really is, mm.
fn miss_mm(robot: &SimRobot, m: &[[f64; 4]; 4], x: f64, y: f64) -> f64 {
    let sent = Vector3::from_fn(|i, _| m[i][0] * x + m[i][1] * y + m[i][3]);
    let reached = robot.truth_reached(&sent);
    let real = robot.truth_surface_point(&Vector2::new(x, y), 0.0);
    (reached - real).norm()
}

#[tokio::test]
async fn four_landmarks_through_the_api_recover_the_true_frame() {
    let dir = tempfile::tempdir().unwrap();
    let robot = Arc::new(seeded(5));
    let (server, base) = server_on(&dir, robot.clone()).await;
    let api = writer(&base).await;

    let (id, created) = create_session(&api, "sim-1", "landmarks4", "table-L").await;
    assert_eq!(created["method"], "multi_landmark");
    assert_eq!(created["step"], "capture");
    assert_eq!(created["landmarks"], json!([]));
    for (i, landmark) in ["L1", "L2", "L3", "L4"].iter().enumerate() {
        let s = guide_and_detect(&api, id, landmark).await;
        let seen = s["landmarks"].as_array().unwrap();
        assert_eq!(seen.len(), i + 1, "{s}");
        let last = &seen[i];
        assert_eq!(last["landmark"], *landmark);
        assert_eq!(last["seen_id"], *landmark);
        // The camera at its 200 mm standoff, looking almost square onto the landmark.
        let distance = last["distance_mm"].as_f64().unwrap();
        assert!((distance - 200.0).abs() < 10.0, "{distance} mm");
        assert!(last["view_angle_deg"].as_f64().unwrap() < 5.0, "{last}");
    }
    // A recapture replaces the landmark's capture.
    let again = guide_and_detect(&api, id, "L2").await;
    assert_eq!(again["landmarks"].as_array().unwrap().len(), 4);

    let (solved, frame) = solve_and_accept(&api, id).await;
    let quality = &solved["solution"]["quality"];
    assert_eq!(solved["solution"]["method"], "multi_landmark");
    assert_eq!(solved["evidence"], "fitted");
    assert_eq!(quality["residuals_mm"].as_array().unwrap().len(), 4);
    assert_eq!(quality["loo_mm"].as_array().unwrap().len(), 4);
    let tilts = quality["rotation_residuals_deg"].as_array().unwrap();
    assert_eq!(tilts.len(), 4);
    assert!(tilts.iter().all(|t| t.as_f64().unwrap() < 1.0), "{tilts:?}");
    assert_eq!(frame["method"], "multi_landmark");
    assert_eq!(frame["points"], 4);

    // Tolerance: the study's three touched points reach RP 0.33 mm, and four landmarks must
    // do at least as well (issue 18). The whole error of the frame (the camera's, the bowed
    // table's and the arm's own kinematic error) stays within that over the work area.
    let m = matrix(&frame);
    for (x, y) in [
        (0.0, 0.0),
        (200.0, 0.0),
        (200.0, 150.0),
        (0.0, 150.0),
        (100.0, 75.0),
    ] {
        let miss = miss_mm(&robot, &m, x, y);
        println!("four landmarks: ({x}, {y}) mm missed by {miss:.3} mm");
        assert!(miss < 0.33, "({x}, {y}): {miss} mm");
    }

    // Verified as a touched frame is, and re-taught the way it was taught: by the camera.
    let frame_id = frame["id"].as_i64().unwrap();
    for mode in ["fixed", "reteach"] {
        let started = api
            .post(
                &format!("/api/v1/frames/{frame_id}/verifications"),
                json!({"cycles": 2, "mode": mode}),
            )
            .await;
        assert_eq!(
            started.status,
            StatusCode::ACCEPTED,
            "{mode}: {}",
            started.json
        );
        let run = until_stopped(&api, started.json["id"].as_i64().unwrap()).await;
        assert_eq!(run["state"], "completed", "{mode}: {run}");
    }
    server.stop().await.unwrap();
}

#[tokio::test]
async fn one_landmark_gives_the_rps_frame_with_nothing_to_check_it() {
    let dir = tempfile::tempdir().unwrap();
    let robot = Arc::new(seeded(5));
    let (server, base) = server_on(&dir, robot.clone()).await;
    let api = writer(&base).await;
    let (id, created) = create_session(&api, "sim-1", "landmark-one", "table-R").await;
    assert_eq!(created["method"], "single_landmark");
    guide_and_detect(&api, id, "L1").await;
    let (solved, frame) = solve_and_accept(&api, id).await;
    assert_eq!(solved["evidence"], "exact");
    assert_eq!(solved["verdict"]["level"], "amber");
    assert_eq!(
        solved["summary"],
        "one landmark's pose (1 point): nothing checks it"
    );
    let why = solved["verdict"]["explanation"].as_str().unwrap();
    assert!(
        why.contains("grows with the distance from the landmark"),
        "{why}"
    );
    assert_eq!(frame["method"], "single_landmark");
    let notes = solved["solution"]["quality"]["notes"].to_string();
    assert!(notes.contains("grows with the distance"), "{notes}");
    let m = matrix(&frame);
    let near = miss_mm(&robot, &m, 100.0, 150.0);
    let far = miss_mm(&robot, &m, 0.0, 0.0).max(miss_mm(&robot, &m, 200.0, 0.0));
    println!("one landmark: {near:.3} mm next to it, {far:.3} mm at the far corners");
    assert!(near < 0.3, "{near} mm next to the landmark");
    server.stop().await.unwrap();
}

/// `/methods` and `/api/v1/stats/methods` show the landmark methods beside the touched ones.
#[tokio::test]
async fn methods_compares_the_landmark_methods_with_the_touched_ones() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = server_on(&dir, Arc::new(seeded(5))).await;
    let api = writer(&base).await;
    for (layout, frame, landmarks) in [
        ("landmarks4", "table-M4", &["L1", "L2", "L3", "L4"][..]),
        ("landmark-one", "table-M1", &["L1"][..]),
    ] {
        let (id, _) = create_session(&api, "sim-1", layout, frame).await;
        for landmark in landmarks {
            guide_and_detect(&api, id, landmark).await;
        }
        solve_and_accept(&api, id).await;
    }
    crate::common::api::accept_guided(&api, "iso5-close", "table-M5").await;

    let stats = api.get("/api/v1/stats/methods").await;
    assert_eq!(stats.status, StatusCode::OK, "{}", stats.json);
    let method_of = |layout: &str| -> Value {
        let found = stats
            .json
            .as_array()
            .unwrap()
            .iter()
            .find(|l| l["layout"] == layout);
        found.unwrap_or_else(|| panic!("no {layout}: {}", stats.json))["rows"][0]["method"].clone()
    };
    assert_eq!(
        method_of("landmarks4"),
        json!({"method": "multi_landmark", "points": 4})
    );
    assert_eq!(
        method_of("landmark-one"),
        json!({"method": "single_landmark", "points": 1})
    );
    assert_eq!(
        method_of("iso5-close"),
        json!({"method": "best_fit", "points": 5})
    );

    let page = common::signed_in(&base).await.get("/methods").await;
    assert_eq!(page.status, StatusCode::OK);
    for words in [
        "data-testid=\"layout-landmarks4\"",
        "multi-landmark fit · 4 landmarks",
        "single landmark (RPS) · 1 landmark",
        "best_fit · 5 points",
    ] {
        assert!(page.html.contains(words), "no {words} on /methods");
    }
    server.stop().await.unwrap();
}

#[tokio::test]
async fn wrong_landmark_steps_are_refused_with_a_reason() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = server_on(&dir, Arc::new(seeded(5))).await;
    let api = writer(&base).await;
    let forecast = api
        .get("/api/v1/layouts/landmarks4/forecast?robot=sim-1")
        .await;
    assert_problem(&forecast, StatusCode::UNPROCESSABLE_ENTITY, "invalid_input");
    assert!(forecast.json["detail"].as_str().unwrap().contains("tilts"));
    let layouts = api.get("/api/v1/layouts").await;
    let kinds: Vec<(&str, &str)> = layouts
        .json
        .as_array()
        .unwrap()
        .iter()
        .map(|l| (l["name"].as_str().unwrap(), l["kind"].as_str().unwrap()))
        .collect();
    assert!(kinds.contains(&("landmarks4", "landmarks")), "{kinds:?}");
    assert!(kinds.contains(&("iso5-close", "touched")), "{kinds:?}");
    let (id, _) = create_session(&api, "sim-1", "landmarks4", "table-W").await;
    let path = format!("/api/v1/sessions/{id}/landmark-captures");

    // The camera above L2 while L1 is captured.
    let guided = api
        .post(
            &format!("/api/v1/sessions/{id}/sim/camera-guide"),
            json!({"marker": "L2"}),
        )
        .await;
    assert_eq!(guided.status, StatusCode::OK, "{}", guided.json);
    let wrong = api.post(&path, json!({"landmark": "L1"})).await;
    assert_problem(&wrong, StatusCode::CONFLICT, "wrong_landmark");
    assert!(
        wrong.json["detail"]
            .as_str()
            .unwrap()
            .contains("sees landmark L2, not L1")
    );

    let touched = api
        .post(
            &format!("/api/v1/sessions/{id}/captures"),
            json!({"marker": "L1", "robot": [500.0, 0.0, 0.0]}),
        )
        .await;
    assert_problem(
        &touched,
        StatusCode::UNPROCESSABLE_ENTITY,
        "landmark_session",
    );

    let not_a_rotation = api
        .post(
            &path,
            json!({"landmark": "L1", "detection": {"position": [500.0, 0.0, 0.0], "orientation_xyzw": [0.0, 0.0, 0.0, 2.0]}}),
        )
        .await;
    assert_problem(
        &not_a_rotation,
        StatusCode::UNPROCESSABLE_ENTITY,
        "invalid_input",
    );
    let unknown = api.post(&path, json!({"landmark": "L9"})).await;
    assert_problem(&unknown, StatusCode::UNPROCESSABLE_ENTITY, "unknown_marker");

    // A detection sent by the line's own vision system is taken as the camera's.
    let sent = api
        .post(
            &path,
            json!({"landmark": "L1", "detection": {"id": "L1", "position": [500.0, 0.0, 0.0], "orientation_xyzw": [0.0, 0.0, 0.0, 1.0]}}),
        )
        .await;
    assert_eq!(sent.status, StatusCode::CREATED, "{}", sent.json);
    assert_eq!(sent.json["markers"][0]["capture"]["source"], "manual");
    assert!(sent.json["landmarks"][0]["distance_mm"].is_null());
    let solve_early = api
        .post(&format!("/api/v1/sessions/{id}/solve"), json!({}))
        .await;
    assert_problem(&solve_early, StatusCode::CONFLICT, "incomplete");

    let discarded = api
        .post(&format!("/api/v1/sessions/{id}/discard"), json!({}))
        .await;
    assert!(discarded.status.is_success(), "{}", discarded.json);
    let (touched_id, _) = create_session(&api, "sim-1", "iso5-close", "table-T").await;
    let on_touched = api
        .post(
            &format!("/api/v1/sessions/{touched_id}/landmark-captures"),
            json!({"landmark": "P1"}),
        )
        .await;
    assert_problem(
        &on_touched,
        StatusCode::UNPROCESSABLE_ENTITY,
        "touched_session",
    );
    server.stop().await.unwrap();
}

#[tokio::test]
async fn a_landmark_layout_on_a_robot_without_a_camera_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut settings = common::settings(&common::db_path(&dir));
    settings.robots[0].sim.has_camera = false;
    settings.robots[0].sim.time_scale = 0.0;
    let (server, base, _) = common::start_with(settings).await;
    let api = writer(&base).await;
    let refused = api
        .post(
            "/api/v1/sessions",
            json!({"robot": "sim-1", "station": "station-1", "frame_name": "table-N", "layout": "landmarks4"}),
        )
        .await;
    assert_problem(&refused, StatusCode::UNPROCESSABLE_ENTITY, "no_camera");
    let detail = refused.json["detail"].as_str().unwrap();
    assert!(detail.contains("has no landmark camera"), "{detail}");
    server.stop().await.unwrap();
}
