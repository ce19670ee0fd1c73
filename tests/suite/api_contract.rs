//! What schemathesis found against the API's contract (issue 14, point 10), each pinned
//! without it: axum's own refusals answer problem+json, the document names every status and
//! bound the server enforces, and requests the schema allows are not refused as malformed.

use reqwest::{Method, StatusCode};
use serde_json::{Value, json};

use crate::common::api::{Api, assert_problem, create_session, guide_and_capture, writer};
use crate::common::{self, FIVE};
use uframe::server::RunningServer;

/// The server on the simulator (kept running while the first two are held) and a writer.
async fn on_simulator() -> (tempfile::TempDir, RunningServer, Api) {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let api = writer(&base).await;
    (dir, server, api)
}

#[tokio::test]
async fn a_bad_path_or_query_is_a_problem_document_not_plain_text() {
    let (_dir, _server, api) = on_simulator().await;
    for (path, code) in [
        ("/api/v1/sessions/9223372036854775808", "invalid_path"),
        ("/api/v1/frames/x/versions", "invalid_path"),
        ("/api/v1/frames/1?format=AAA", "invalid_query"),
        ("/api/v1/webhooks/deliveries?limit=1e99", "invalid_query"),
        ("/api/v1/sessions?outcome=finished", "invalid_query"),
        // Left out means any; given blank it is refused rather than read as "any".
        ("/api/v1/sessions?outcome=", "invalid_query"),
        ("/api/v1/frames?robot=%20", "invalid_query"),
    ] {
        let reply = api.get(path).await;
        assert_problem(&reply, StatusCode::BAD_REQUEST, code);
        assert!(
            reply.json["detail"].as_str().unwrap().len() > 10,
            "{path}: {}",
            reply.json
        );
    }
}

#[tokio::test]
async fn an_idempotency_key_is_visible_ascii_without_spaces() {
    let (_dir, _server, api) = on_simulator().await;
    let with_key = |key: &str| {
        api.request(Method::POST, "/api/v1/solve")
            .header("idempotency-key", key)
            .json(&json!({"method": "best_fit", "points": []}))
    };
    assert_problem(
        &api.send(with_key("two words")).await,
        StatusCode::BAD_REQUEST,
        "invalid_idempotency_key",
    );
    let accepted = api.send(with_key("retry-7f3a")).await;
    assert_eq!(accepted.code(), "point_count", "{}", accepted.json);
}

#[tokio::test]
async fn a_whole_number_written_with_a_decimal_point_is_a_number_of_cycles() {
    let (_dir, _server, api) = on_simulator().await;
    // No frame yet: the well-formed request reaches the domain, which refuses the run.
    let whole = api
        .post(
            "/api/v1/robots/sim-1/reference-runs",
            json!({"cycles": 30.0}),
        )
        .await;
    assert_problem(&whole, StatusCode::UNPROCESSABLE_ENTITY, "no_frame");
    let fraction = api
        .post(
            "/api/v1/robots/sim-1/reference-runs",
            json!({"cycles": 30.5}),
        )
        .await;
    assert_problem(&fraction, StatusCode::BAD_REQUEST, "invalid_json");
}

#[tokio::test]
async fn an_accept_with_a_null_body_accepts_without_a_reason() {
    let (_dir, _server, api) = on_simulator().await;
    let (id, _) = create_session(&api, "sim-1", "iso5-close", "table-A").await;
    guide_and_capture(&api, id, &FIVE).await;
    let solved = api
        .post(&format!("/api/v1/sessions/{id}/solve"), json!({}))
        .await;
    assert_eq!(solved.status, StatusCode::OK, "{}", solved.json);
    let accepted = api
        .post(&format!("/api/v1/sessions/{id}/accept"), Value::Null)
        .await;
    assert_eq!(accepted.status, StatusCode::CREATED, "{}", accepted.json);
}

#[tokio::test]
async fn a_cursor_the_server_did_not_give_is_unusable_not_malformed() {
    let (_dir, _server, api) = on_simulator().await;
    assert_problem(
        &api.get("/api/v1/sessions?cursor=abc").await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "invalid_cursor",
    );
}

/// The shared answers and bounds, in the document itself.
#[tokio::test]
async fn every_operation_documents_its_shared_answers_and_bounds() {
    let (_dir, _server, api) = on_simulator().await;
    let doc = api.get("/api/v1/openapi.json").await.json;
    for (path, item) in doc["paths"].as_object().unwrap() {
        for (method, operation) in item.as_object().unwrap() {
            let documents = |status: &str| operation["responses"].get(status).is_some();
            let at = format!("{method} {path}");
            assert!(documents("500") && documents("503"), "{at}");
            if operation.get("requestBody").is_some() {
                for status in ["400", "413", "415"] {
                    assert!(documents(status), "{at} {status}");
                }
            }
            let parameters = operation["parameters"]
                .as_array()
                .cloned()
                .unwrap_or_default();
            if !parameters.is_empty() {
                assert!(documents("400"), "{at}");
            }
            if method == "post" {
                let key = parameters
                    .iter()
                    .find(|p| p["name"] == "Idempotency-Key")
                    .unwrap_or_else(|| panic!("{at}: no Idempotency-Key"));
                assert_eq!(key["schema"]["maxLength"], 255, "{at}");
                assert_eq!(key["schema"]["pattern"], "^[!-~]+$", "{at}");
                assert!(documents("409") && documents("422"), "{at}");
            }
            for id in parameters
                .iter()
                .filter(|p| p["in"] == "path" && p["schema"]["type"] == "integer")
            {
                assert_eq!(id["schema"]["minimum"], 1, "{at}");
            }
        }
    }
    let limit = |path: &str| {
        doc["paths"][path]["get"]["parameters"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["name"] == "limit")
            .unwrap()["schema"]
            .clone()
    };
    assert_eq!(limit("/api/v1/sessions")["maximum"], 200);
    assert_eq!(limit("/api/v1/webhooks/deliveries")["maximum"], 500);
    let cycles = &doc["components"]["schemas"]["NewVerification"]["properties"]["cycles"];
    assert_eq!(
        (cycles["minimum"].clone(), cycles["maximum"].clone()),
        (json!(2), json!(1000))
    );
}
