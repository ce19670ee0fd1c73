//! The whole five-point calibration driven through the REST API on the real simulator, then
//! the frame read in every format, points transformed, ETags, and Idempotency-Key replays.

use crate::common::api::{Api, create_token, writer};
use crate::common::{self, FIVE, signed_in};
use reqwest::{Method, StatusCode};
use serde_json::{Value, json};

fn vec3(v: &Value) -> [f64; 3] {
    let a = v.as_array().expect("an [x, y, z] array");
    [
        a[0].as_f64().unwrap(),
        a[1].as_f64().unwrap(),
        a[2].as_f64().unwrap(),
    ]
}

/// Runs a session to its accepted frame; returns the frame document. `previous`: the frame
/// has an accepted version already, which predicts every marker from the start.
async fn calibrate(api: &Api, frame_name: &str, previous: bool) -> Value {
    let created = api
        .post(
            "/api/v1/sessions",
            json!({"robot": "sim-1", "station": "station-1", "frame_name": frame_name, "layout": "iso5-close"}),
        )
        .await;
    assert_eq!(created.status, StatusCode::CREATED, "{}", created.json);
    assert_eq!(created.json["step"], "capture");
    assert_eq!(created.json["markers"].as_array().unwrap().len(), 5);
    assert_eq!(created.json["next_marker"], "P1");
    let id = created.json["id"].as_i64().unwrap();
    for (i, marker) in FIVE.iter().enumerate() {
        let guided = api
            .post(
                &format!("/api/v1/sessions/{id}/sim/guide"),
                json!({"marker": marker}),
            )
            .await;
        assert_eq!(guided.status, StatusCode::OK, "{}", guided.json);
        let captured = api
            .post(
                &format!("/api/v1/sessions/{id}/captures"),
                json!({"marker": marker}),
            )
            .await;
        assert_eq!(captured.status, StatusCode::CREATED, "{}", captured.json);
        let s = &captured.json;
        assert_eq!(
            s["distance_check"].as_array().unwrap().len(),
            i * (i + 1) / 2
        );
        assert!(s["wrong_marker"].is_null(), "{s}");
        let predicted: Vec<&Value> = s["markers"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|m| !m["predicted_robot_mm"].is_null())
            .collect();
        // From three captures on (from the first with a previous version), every remaining
        // marker has a predicted robot position.
        let expected = if i >= 2 || previous { 4 - i } else { 0 };
        assert_eq!(predicted.len(), expected, "{s}");
        if i == 2 {
            // The prediction of P4 lies within a millimetre of where the robot then finds it.
            let p4 = vec3(&predicted[0]["predicted_robot_mm"]);
            let guided = api
                .post(
                    &format!("/api/v1/sessions/{id}/sim/guide"),
                    json!({"marker": "P4"}),
                )
                .await;
            let tcp = vec3(&guided.json["tcp_mm"]);
            let d = (0..3).map(|k| (p4[k] - tcp[k]).powi(2)).sum::<f64>().sqrt();
            assert!(d < 1.0, "prediction off by {d} mm");
        }
    }
    let solved = api
        .post(&format!("/api/v1/sessions/{id}/solve"), json!({}))
        .await;
    assert_eq!(solved.status, StatusCode::OK, "{}", solved.json);
    assert_eq!(solved.json["solution"]["method"], "best_fit");
    assert!(
        solved.json["solution"]["quality"]["rms_mm"]
            .as_f64()
            .unwrap()
            < 0.5
    );
    assert!(solved.json["verdict"]["level"].is_string());
    assert_eq!(solved.json["session"]["step"], "result");
    let accepted = api
        .post(&format!("/api/v1/sessions/{id}/accept"), json!({}))
        .await;
    assert_eq!(accepted.status, StatusCode::CREATED, "{}", accepted.json);
    let session = api.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(session.json["status"], "accepted");
    assert_eq!(session.json["frame_version_id"], accepted.json["id"]);
    accepted.json
}

#[tokio::test]
async fn five_point_calibration_through_the_api_on_the_simulator() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let api = writer(&base).await;

    let frame = calibrate(&api, "table-A", false).await;
    assert_eq!(frame["version"], 1);
    assert_eq!(frame["active"], true);
    assert!(
        frame["convention"]
            .as_str()
            .unwrap()
            .contains("P_robot = M · P_user")
    );
    let id = frame["id"].as_i64().unwrap();

    // Every format, each stating the convention.
    for format in ["matrix", "ur", "abb", "kuka", "fanuc", "ros"] {
        let export = api
            .get(&format!("/api/v1/frames/{id}?format={format}"))
            .await;
        assert_eq!(export.status, StatusCode::OK, "{format}: {}", export.json);
        assert_eq!(export.json["format"], format);
        let n = export.json["values"].as_array().unwrap().len();
        assert_eq!(n, export.json["fields"].as_array().unwrap().len());
        assert_eq!(
            n,
            match format {
                "matrix" => 16,
                "abb" | "ros" => 7,
                _ => 6,
            }
        );
        assert!(export.json["convention"].is_string());
    }
    let kuka = api.get(&format!("/api/v1/frames/{id}?format=kuka")).await;
    assert_eq!(kuka.json["values"], frame["formats"]["kuka"]);
    let bad = api
        .get(&format!("/api/v1/frames/{id}?format=yaskawa"))
        .await;
    assert_eq!(bad.status, StatusCode::BAD_REQUEST);

    // The user origin maps to the translation of M; and back again.
    let matrix = &frame["matrix"];
    let there = api
        .post(
            &format!("/api/v1/frames/{id}/transform"),
            json!({"points": [[0.0, 0.0, 0.0], [100.0, 50.0, 0.0]], "from": "user"}),
        )
        .await;
    assert_eq!(there.status, StatusCode::OK, "{}", there.json);
    assert_eq!(there.json["to"], "robot");
    let origin = vec3(&there.json["points"][0]);
    for k in 0..3 {
        assert!((origin[k] - matrix[k][3].as_f64().unwrap()).abs() < 1e-9);
    }
    let back = api
        .post(
            &format!("/api/v1/frames/{id}/transform"),
            json!({"points": [there.json["points"][1]], "from": "robot"}),
        )
        .await;
    let p = vec3(&back.json["points"][0]);
    assert!((p[0] - 100.0).abs() < 1e-9 && (p[1] - 50.0).abs() < 1e-9 && p[2].abs() < 1e-9);

    // A second calibration makes version 2 active at once, though version 1 was read (and
    // is kept in memory) as active; version 1 stays readable.
    let read = api.get(&format!("/api/v1/frames/{id}")).await;
    assert_eq!(read.json["active"], true);
    let second = calibrate(&api, "table-A", true).await;
    assert_eq!(second["version"], 2);
    let active = api
        .get("/api/v1/frames?robot=sim-1&station=station-1&name=table-A")
        .await;
    assert_eq!(active.json.as_array().unwrap().len(), 1);
    assert_eq!(active.json[0]["id"], second["id"]);
    let old = api.get(&format!("/api/v1/frames/{id}")).await;
    assert_eq!(old.json["active"], false);
    let versions = api.get(&format!("/api/v1/frames/{id}/versions")).await;
    let numbers: Vec<i64> = versions
        .json
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["version"].as_i64().unwrap())
        .collect();
    assert_eq!(numbers, [2, 1]);
    server.stop().await.unwrap();
}

#[tokio::test]
async fn frame_reads_answer_304_to_a_matching_etag() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let api = writer(&base).await;
    let frame = calibrate(&api, "table-A", false).await;
    let id = frame["id"].as_i64().unwrap();
    for path in [
        format!("/api/v1/frames/{id}"),
        format!("/api/v1/frames/{id}?format=ur"),
        "/api/v1/frames?robot=sim-1".to_owned(),
    ] {
        let first = api.get(&path).await;
        assert_eq!(first.status, StatusCode::OK);
        let etag = first.headers["etag"].to_str().unwrap().to_owned();
        let again = api
            .send(
                api.request(Method::GET, &path)
                    .header("If-None-Match", &etag),
            )
            .await;
        assert_eq!(again.status, StatusCode::NOT_MODIFIED, "{path}");
        assert_eq!(again.headers["etag"].to_str().unwrap(), etag);
        assert!(again.json.is_null(), "a 304 has no body");
        let other = api
            .send(
                api.request(Method::GET, &path)
                    .header("If-None-Match", "\"stale\""),
            )
            .await;
        assert_eq!(other.status, StatusCode::OK);
    }
    // A new version changes the active list's ETag and the old version's (it is no longer active).
    let list = api.get("/api/v1/frames?robot=sim-1").await;
    let old = api.get(&format!("/api/v1/frames/{id}")).await;
    calibrate(&api, "table-A", true).await;
    for (path, before) in [
        ("/api/v1/frames?robot=sim-1".to_owned(), list),
        (format!("/api/v1/frames/{id}"), old),
    ] {
        let etag = before.headers["etag"].to_str().unwrap().to_owned();
        let after = api
            .send(
                api.request(Method::GET, &path)
                    .header("If-None-Match", &etag),
            )
            .await;
        assert_eq!(after.status, StatusCode::OK, "{path}");
    }
    server.stop().await.unwrap();
}

#[tokio::test]
async fn a_retried_capture_with_the_same_idempotency_key_does_not_capture_twice() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let api = writer(&base).await;
    let created = api
        .post(
            "/api/v1/sessions",
            json!({"robot": "sim-1", "station": "station-1", "frame_name": "t", "layout": "iso5-close"}),
        )
        .await;
    let id = created.json["id"].as_i64().unwrap();
    let path = format!("/api/v1/sessions/{id}/captures");
    let body = json!({"marker": "P1", "robot": [400.0, 100.0, 20.0]});
    let first = api
        .send(
            api.request(Method::POST, &path)
                .header("Idempotency-Key", "k-1")
                .json(&body),
        )
        .await;
    assert_eq!(first.status, StatusCode::CREATED, "{}", first.json);
    let captured_at = first.json["markers"][0]["capture"]["captured_at"].clone();

    let retry = api
        .send(
            api.request(Method::POST, &path)
                .header("Idempotency-Key", "k-1")
                .json(&body),
        )
        .await;
    assert_eq!(retry.status, StatusCode::CREATED);
    assert_eq!(retry.headers["idempotent-replayed"], "true");
    assert_eq!(retry.json, first.json);
    assert!(
        retry.headers["content-type"]
            .to_str()
            .unwrap()
            .starts_with("application/json")
    );

    // The same key with another body is refused; a new key captures anew.
    let other = api
        .send(
            api.request(Method::POST, &path)
                .header("Idempotency-Key", "k-1")
                .json(&json!({"marker": "P1", "robot": [401.0, 100.0, 20.0]})),
        )
        .await;
    assert_eq!(other.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(other.code(), "idempotency_key_reused");
    let session = api.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(
        session.json["markers"][0]["capture"]["captured_at"],
        captured_at
    );
    assert_eq!(
        session.json["markers"][0]["capture"]["robot_mm"],
        json!([400.0, 100.0, 20.0])
    );

    // An error answer is kept too: a retried create with a bad layout is the same 422.
    let bad =
        json!({"robot": "sim-1", "station": "station-1", "frame_name": "t", "layout": "nope"});
    for _ in 0..2 {
        let r = api
            .send(
                api.request(Method::POST, "/api/v1/sessions")
                    .header("Idempotency-Key", "k-2")
                    .json(&bad),
            )
            .await;
        assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY);
    }
    // Another caller's identical key is its own.
    let browser = signed_in(&base).await;
    let second = Api::new(&base, Some(&create_token(&browser, "mes-2", "write").await));
    let theirs = second
        .send(
            second
                .request(Method::POST, &path)
                .header("Idempotency-Key", "k-1")
                .json(&json!({"marker": "P2", "robot": [600.0, 100.0, 20.0]})),
        )
        .await;
    assert_eq!(theirs.status, StatusCode::CREATED);
    assert!(theirs.headers.get("idempotent-replayed").is_none());
    let metrics = api.send(api.request(Method::GET, "/metrics")).await;
    let text = metrics.json.as_str().unwrap();
    assert!(
        text.contains("uframe_captures{source=\"manual\"} 2"),
        "{text}"
    );
    assert!(
        text.contains("route=\"/api/v1/sessions/{id}/captures\""),
        "{text}"
    );
    server.stop().await.unwrap();
}
