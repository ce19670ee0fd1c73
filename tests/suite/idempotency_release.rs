//! An Idempotency-Key whose request ended without an answer is free again: a client that gave
//! up on a 4 s motion can retry with the same key at once instead of getting 409
//! `idempotency_in_flight` for a day. (A key left by a killed process lapses with its lease:
//! `store::idempotency`'s unit tests.)

use std::time::Duration;

use reqwest::{Method, StatusCode};
use serde_json::json;

use crate::common;
use crate::common::api::{Api, create_session, create_token};

#[tokio::test]
async fn a_request_whose_client_went_away_releases_its_key() {
    let dir = tempfile::tempdir().unwrap();
    // Real time: the simulator's hand guiding takes 4 s.
    let (server, base) = common::start_on_simulator_at(&common::db_path(&dir), 1.0).await;
    let admin = common::signed_in(&base).await;
    let api = Api::new(&base, Some(&create_token(&admin, "mes", "write").await));
    let (id, _) = create_session(&api, "sim-1", "iso5-close", "t").await;
    let guide = || {
        api.request(Method::POST, &format!("/api/v1/sessions/{id}/sim/guide"))
            .header("Idempotency-Key", "guide-1")
            .json(&json!({"marker": "P1"}))
    };

    let gave_up = guide().timeout(Duration::from_millis(300)).send().await;
    assert!(gave_up.unwrap_err().is_timeout());
    // The motion the first request started goes on; once the robot stands still, a retry
    // with the same key runs anew.
    tokio::time::sleep(Duration::from_millis(4500)).await;
    let retry = api.send(guide()).await;
    assert_eq!(retry.status, StatusCode::OK, "{}", retry.json);
    assert!(retry.headers.get("idempotent-replayed").is_none());

    // The retry's answer is kept as usual.
    let again = api.send(guide()).await;
    assert_eq!(again.status, StatusCode::OK);
    assert_eq!(again.headers["idempotent-replayed"], "true");
    server.stop().await.unwrap();
}
