//! `POST /api/v1/solve/landmarks` on the simulator's wrist camera: the landmarks a line's own
//! vision system detects, fitted into a frame over the API, and every bad landmark refused
//! with a reason.

use nalgebra::{Matrix3, UnitQuaternion, Vector2, Vector3};
use reqwest::StatusCode;
use serde_json::{Value, json};
use uframe::calib::landmark::PlacedLandmark;
use uframe::robot::RobotBackend;
use uframe::robot::sim::SimRobot;
use uframe::study::Layout;

use crate::common::api::{Reply, assert_problem, writer};
use crate::common::{self, simulator::seeded};

/// What the simulator's camera sees of `landmarks`, as the API's landmark inputs, and the
/// simulator (for its truth).
async fn detected(landmarks: &[PlacedLandmark]) -> (Vec<Value>, SimRobot) {
    let robot = seeded(3);
    let sim = robot.sim().unwrap();
    let mut inputs = Vec::new();
    for placed in landmarks {
        sim.place_landmark(placed);
        sim.guide_camera_above(placed.user_mm).await.unwrap();
        let seen = robot.detect_landmark().await.unwrap();
        assert_eq!(seen.id.as_deref(), Some(placed.id.as_str()));
        let q = UnitQuaternion::from_matrix(&seen.rotation);
        inputs.push(json!({
            "id": placed.id,
            "user": [placed.user_mm.x, placed.user_mm.y, placed.user_mm.z],
            "yaw_deg": placed.yaw_deg,
            "position": [seen.position_mm.x, seen.position_mm.y, seen.position_mm.z],
            "orientation_xyzw": [q.i, q.j, q.k, q.w],
        }));
    }
    (inputs, robot)
}

/// A 422 problem with `code`, whose detail says `words`.
fn refused_for(reply: &Reply, code: &str, words: &str) {
    assert_problem(reply, StatusCode::UNPROCESSABLE_ENTITY, code);
    let detail = reply.json["detail"].as_str().unwrap();
    assert!(detail.contains(words), "{detail}");
}

fn matrix(v: &Value) -> [[f64; 4]; 4] {
    serde_json::from_value(v["frame"]["matrix"].clone()).unwrap()
}

#[tokio::test]
async fn four_detected_landmarks_give_the_true_frame_over_the_api() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let api = writer(&base).await;

    let (four, robot) = detected(&Layout::Close.four_landmarks()).await;
    let fit = api
        .post(
            "/api/v1/solve/landmarks",
            json!({"method": "multi_landmark", "landmarks": four}),
        )
        .await;
    assert_eq!(fit.status, StatusCode::OK, "{}", fit.json);
    let m = matrix(&fit.json);
    // Against the simulator's truth: the tip sent to a point of the layout lands within 0.2 mm of the real
    // (bowed) table there, and the axes within 0.05° of the true frame's.
    for (x, y) in [(200.0, 125.0), (400.0, 275.0), (300.0, 200.0)] {
        let sent = Vector3::new(
            m[0][0] * x + m[0][1] * y + m[0][3],
            m[1][0] * x + m[1][1] * y + m[1][3],
            m[2][0] * x + m[2][1] * y + m[2][3],
        );
        // Where the tip physically goes when sent there (the arm's own kinematic error
        // included), against where that point of the table really is.
        let reached = robot.truth_reached(&sent);
        let real = robot.truth_surface_point(&Vector2::new(x, y), 0.0);
        assert!(
            (reached - real).norm() < 0.2,
            "({x}, {y}): {reached} vs {real}"
        );
    }
    let rotation = robot.sim().unwrap().truth().rotation;
    let r = Matrix3::from_fn(|i, j| m[i][j]);
    let angle = ((((rotation.transpose() * r).trace() - 1.0) / 2.0).clamp(-1.0, 1.0))
        .acos()
        .to_degrees();
    assert!(angle < 0.05, "{angle}°");
    assert_eq!(fit.json["residuals"].as_array().unwrap().len(), 4);
    assert_eq!(fit.json["leave_one_out_mm"].as_array().unwrap().len(), 4);
    assert_eq!(fit.json["formats"]["ur"].as_array().map(Vec::len), Some(6));

    let (one, _) = detected(&Layout::Close.one_landmark()).await;
    let single = api
        .post(
            "/api/v1/solve/landmarks",
            json!({"method": "single_landmark", "landmarks": one}),
        )
        .await;
    assert_eq!(single.status, StatusCode::OK, "{}", single.json);
    assert!(single.json.get("leave_one_out_mm").is_none());
    server.stop().await.unwrap();
}

#[tokio::test]
async fn bad_landmarks_are_refused_with_a_reason() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let api = writer(&base).await;
    let (four, _) = detected(&Layout::Close.four_landmarks()).await;
    let path = "/api/v1/solve/landmarks";

    let two_for_one = api
        .post(
            path,
            json!({"method": "single_landmark", "landmarks": &four[..2]}),
        )
        .await;
    refused_for(&two_for_one, "point_count", "exactly 1 landmark");

    let mut twice = four.clone();
    twice[1]["id"] = json!("L1");
    let refused = api
        .post(
            path,
            json!({"method": "multi_landmark", "landmarks": twice}),
        )
        .await;
    refused_for(&refused, "duplicate_name", "both named L1");

    let mut skewed = four.clone();
    skewed[2]["orientation_xyzw"] = json!([0.0, 0.0, 0.0, 0.0]);
    let refused = api
        .post(
            path,
            json!({"method": "multi_landmark", "landmarks": skewed}),
        )
        .await;
    refused_for(&refused, "invalid_input", "not a unit quaternion");

    let refused = api
        .post(
            path,
            json!({"method": "multi_landmark", "landmarks": &four[..1]}),
        )
        .await;
    refused_for(&refused, "point_count", "at least 2 landmarks");
    server.stop().await.unwrap();
}
