//! The API's hot path: verified tokens come from memory, yet a revocation is refused on the
//! very next request; liveness answers without the database, readiness with it.

use std::sync::Arc;

use crate::common::api::{Api, assert_problem, create_token};
use crate::common::{self, FakeRobot, field, signed_in};
use reqwest::StatusCode;

#[tokio::test]
async fn a_revoked_token_is_refused_on_the_very_next_request() {
    let dir = tempfile::tempdir().unwrap();
    let server = common::start(&common::db_path(&dir), Arc::new(FakeRobot::new())).await;
    let admin = signed_in(&server.base).await;
    let kept = Api::new(
        &server.base,
        Some(&create_token(&admin, "kept", "read").await),
    );
    let revoked = Api::new(
        &server.base,
        Some(&create_token(&admin, "gone", "read").await),
    );
    // Both are verified, so both are now in memory.
    for _ in 0..3 {
        assert_eq!(kept.get("/api/v1/robots").await.status, StatusCode::OK);
        assert_eq!(revoked.get("/api/v1/robots").await.status, StatusCode::OK);
    }

    let csrf = field(&admin.get("/admin/tokens").await.html, "csrf");
    // Token 2 is "gone" (created second).
    let page = admin
        .post("/admin/tokens/2/revoke", &[("csrf", &csrf)])
        .await;
    assert_eq!(page.status, StatusCode::OK, "{}", page.html);

    assert_problem(
        &revoked.get("/api/v1/robots").await,
        StatusCode::UNAUTHORIZED,
        "unauthorized",
    );
    assert_eq!(kept.get("/api/v1/robots").await.status, StatusCode::OK);
    // Revoking it again is a conflict, and the token stays refused.
    let again = admin
        .post("/admin/tokens/2/revoke", &[("csrf", &csrf)])
        .await;
    assert_eq!(again.status, StatusCode::CONFLICT, "{}", again.html);
    assert_problem(
        &revoked.get("/api/v1/robots").await,
        StatusCode::UNAUTHORIZED,
        "unauthorized",
    );
    server.server.stop().await.unwrap();
}

#[tokio::test]
async fn a_token_that_was_never_issued_is_refused_every_time() {
    let dir = tempfile::tempdir().unwrap();
    let server = common::start(&common::db_path(&dir), Arc::new(FakeRobot::new())).await;
    let stranger = Api::new(&server.base, Some("uft_not-a-token"));
    for _ in 0..2 {
        assert_problem(
            &stranger.get("/api/v1/robots").await,
            StatusCode::UNAUTHORIZED,
            "unauthorized",
        );
    }
    server.server.stop().await.unwrap();
}

#[tokio::test]
async fn liveness_says_ok_and_readiness_reports_the_database_and_the_robots() {
    let dir = tempfile::tempdir().unwrap();
    let server = common::start(&common::db_path(&dir), Arc::new(FakeRobot::new())).await;
    let anonymous = reqwest::Client::new();
    let live = anonymous
        .get(format!("{}/livez", server.base))
        .send()
        .await
        .unwrap();
    assert_eq!(live.status(), StatusCode::OK);
    assert_eq!(live.text().await.unwrap(), "ok");

    let ready = Api::new(&server.base, None).get("/healthz").await;
    assert_eq!(ready.status, StatusCode::OK);
    assert_eq!(ready.json["database"], "ok", "{}", ready.json);
    assert_eq!(ready.json["robots"]["sim-1"], "connected", "{}", ready.json);

    server.server.stop().await.unwrap();
}
