//! Webhooks end to end: a frame accepted through the API is announced to a receiver on
//! loopback, signed with HMAC-SHA256. The receiver is down at first; the delivery is retried
//! with backoff, survives a restart of uframe, and arrives once the receiver is up.

use std::sync::Arc;
use std::time::Duration;

use crate::common::api::{Api, create_token};
use crate::common::{self, FakeRobot, signed_in};
use axum::http::HeaderMap;
use axum::routing::post;
use hmac::{Hmac, Mac};
use reqwest::StatusCode;
use serde_json::{Value, json};
use sha2::Sha256;
use tokio::sync::mpsc;
use uframe::config::{RobotSettings, Settings, WebhookRetry, WebhookSettings};
use uframe::fleet::{Fleet, FleetRobot};

const SECRET: &str = "a-webhook-secret-of-the-test";

fn settings(db: &std::path::Path, url: &str) -> Settings {
    let mut settings = common::settings(db);
    settings.webhooks = vec![WebhookSettings {
        url: url.to_owned(),
        secret: SECRET.into(),
    }];
    settings.webhook_retry = WebhookRetry {
        first_delay_ms: 100,
        max_delay_ms: 400,
        poll_interval_ms: 50,
        timeout_ms: 2_000,
        ..WebhookRetry::default()
    };
    // Every frame is due at once, so the test sees a frame.due event too.
    settings.thresholds.max_frame_age_days = 0;
    settings
}

async fn start(settings: Settings) -> (uframe::server::RunningServer, String) {
    let fleet = Fleet::new([FleetRobot {
        settings: RobotSettings::default_sim(),
        backend: Arc::new(FakeRobot::new()),
    }]);
    let server = uframe::server::start(settings, fleet).await.unwrap();
    let base = format!("http://{}", server.addr);
    (server, base)
}

/// A receiver that hands every POST (headers, body) to the test.
async fn receiver(
    listener: tokio::net::TcpListener,
) -> mpsc::UnboundedReceiver<(HeaderMap, String)> {
    let (tx, rx) = mpsc::unbounded_channel();
    let app = axum::Router::new().route(
        "/hook",
        post(move |headers: HeaderMap, body: String| {
            let tx = tx.clone();
            async move {
                let _ = tx.send((headers, body));
                StatusCode::NO_CONTENT
            }
        }),
    );
    tokio::spawn(async move { axum::serve(listener, app).await });
    rx
}

async fn deliveries(api: &Api) -> Vec<Value> {
    let r = api.get("/api/v1/webhooks/deliveries").await;
    assert_eq!(r.status, StatusCode::OK, "{}", r.json);
    r.json.as_array().unwrap().clone()
}

/// Polls until `done` holds for the deliveries, for at most 10 s.
async fn wait_for(api: &Api, done: impl Fn(&[Value]) -> bool) -> Vec<Value> {
    for _ in 0..200 {
        let list = deliveries(api).await;
        if done(&list) {
            return list;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    panic!("deliveries never got there: {:#?}", deliveries(api).await);
}

async fn accept_a_frame(api: &Api) -> i64 {
    let r = api
        .post(
            "/api/v1/sessions",
            json!({"robot": "sim-1", "station": "station-1", "frame_name": "table-A", "layout": "three-point"}),
        )
        .await;
    let id = r.json["id"].as_i64().unwrap();
    for (marker, robot) in [
        ("P1", [400.0, 100.0, 20.0]),
        ("P2", [600.0, 100.0, 20.0]),
        ("P3", [400.0, 250.0, 20.0]),
    ] {
        api.post(
            &format!("/api/v1/sessions/{id}/captures"),
            json!({"marker": marker, "robot": robot}),
        )
        .await;
    }
    api.post(&format!("/api/v1/sessions/{id}/solve"), json!({}))
        .await;
    let accepted = api
        .post(&format!("/api/v1/sessions/{id}/accept"), json!({}))
        .await;
    assert_eq!(accepted.status, StatusCode::CREATED, "{}", accepted.json);
    accepted.json["id"].as_i64().unwrap()
}

#[tokio::test]
async fn an_accepted_frame_reaches_a_receiver_that_was_down_signed_and_after_a_restart() {
    let dir = tempfile::tempdir().unwrap();
    let db = common::db_path(&dir);
    // A free port with nobody listening yet: the first attempts fail.
    let port = {
        let probe = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        probe.local_addr().unwrap().port()
    };
    let url = format!("http://127.0.0.1:{port}/hook");
    let (server, base) = start(settings(&db, &url)).await;
    let browser = signed_in(&base).await;
    let api = Api::new(&base, Some(&create_token(&browser, "ops", "write").await));
    let frame_id = accept_a_frame(&api).await;

    let failed = wait_for(&api, |list| {
        list.len() == 2 && list.iter().all(|d| d["attempts"].as_i64().unwrap() >= 2)
    })
    .await;
    for d in &failed {
        assert_eq!(d["status"], "pending", "{d}");
        assert_eq!(d["frame_version_id"], frame_id);
        assert!(d["attempt_log"][0]["http_status"].is_null());
        assert!(
            d["attempt_log"][0]["error"]
                .as_str()
                .unwrap()
                .contains("not delivered")
        );
    }
    // Backoff: the second attempt waited at least the first delay.
    let log = failed[0]["attempt_log"].as_array().unwrap();
    let at = |i: usize| {
        chrono::DateTime::parse_from_rfc3339(log[i]["attempted_at"].as_str().unwrap()).unwrap()
    };
    assert!(
        at(1) - at(0) >= chrono::Duration::milliseconds(90),
        "{log:?}"
    );

    // uframe restarts while the deliveries are pending; the receiver comes up meanwhile.
    server.stop().await.unwrap();
    let listener = tokio::net::TcpListener::bind(("127.0.0.1", port))
        .await
        .unwrap();
    let mut received = receiver(listener).await;
    let (server, base) = start(settings(&db, &url)).await;
    let api = Api::new(&base, api.token.as_deref());

    let mut kinds = Vec::new();
    for _ in 0..2 {
        let (headers, body) = tokio::time::timeout(Duration::from_secs(10), received.recv())
            .await
            .expect("a delivery arrives")
            .unwrap();
        let mut mac = Hmac::<Sha256>::new_from_slice(SECRET.as_bytes()).unwrap();
        mac.update(body.as_bytes());
        let expected = format!("sha256={}", hex::encode(mac.finalize().into_bytes()));
        assert_eq!(headers["x-uframe-signature"].to_str().unwrap(), expected);
        let event: Value = serde_json::from_str(&body).unwrap();
        assert_eq!(headers["x-uframe-event"].to_str().unwrap(), event["type"]);
        assert!(headers.contains_key("x-uframe-delivery"));
        assert_eq!(event["frame"]["id"], frame_id);
        assert!(
            event["frame"]["convention"]
                .as_str()
                .unwrap()
                .contains("P_robot = M · P_user")
        );
        kinds.push(event["type"].as_str().unwrap().to_owned());
    }
    kinds.sort();
    assert_eq!(kinds, ["frame.accepted", "frame.due"]);

    let delivered = wait_for(&api, |list| list.iter().all(|d| d["status"] == "delivered")).await;
    for d in &delivered {
        let log = d["attempt_log"].as_array().unwrap();
        assert_eq!(log.last().unwrap()["http_status"], 204);
        assert!(log.len() >= 3, "{d}");
        assert!(d["delivered_at"].is_string());
    }
    // Each event is announced once, however often the dispatcher looks.
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert_eq!(deliveries(&api).await.len(), 2);
    assert!(received.try_recv().is_err());
    let metrics = api.get("/metrics").await;
    let text = metrics.json.as_str().unwrap();
    assert!(
        text.contains("uframe_webhook_deliveries{status=\"delivered\"} 2"),
        "{text}"
    );
    assert!(
        text.contains("uframe_webhook_attempts_total{outcome=\"delivered\"} 2"),
        "{text}"
    );
    server.stop().await.unwrap();
}

#[tokio::test]
async fn metrics_listen_on_their_own_address_without_credentials() {
    let dir = tempfile::tempdir().unwrap();
    let mut settings = common::settings(&common::db_path(&dir));
    settings.metrics_bind = Some("127.0.0.1:0".parse().unwrap());
    let (server, _) = start(settings).await;
    let addr = server.metrics_addr.expect("a metrics listener");
    let text = reqwest::get(format!("http://{addr}/metrics"))
        .await
        .unwrap();
    assert_eq!(text.status(), StatusCode::OK);
    assert!(
        text.text()
            .await
            .unwrap()
            .contains("uframe_frame_versions 0")
    );
    let other = reqwest::get(format!("http://{addr}/api/v1/robots"))
        .await
        .unwrap();
    assert_eq!(other.status(), StatusCode::NOT_FOUND);
    server.stop().await.unwrap();
}

/// A failed check is announced as `frame.check_failed`, with the check, once per version.
#[tokio::test]
async fn a_failed_check_is_announced_once() {
    let dir = tempfile::tempdir().unwrap();
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let url = format!("http://{}/hook", listener.local_addr().unwrap());
    let mut received = receiver(listener).await;
    let (server, base) = start(settings(&common::db_path(&dir), &url)).await;
    let browser = signed_in(&base).await;
    let api = Api::new(&base, Some(&create_token(&browser, "ops", "write").await));
    let frame_id = accept_a_frame(&api).await;
    // P2 was captured at (600, 100, 20); 3 mm along robot z from there is 3 mm off.
    for _ in 0..2 {
        let failed = api
            .post(
                &format!("/api/v1/frames/{frame_id}/checks"),
                json!({"marker": "P2", "robot_mm": [600.0, 100.0, 23.0]}),
            )
            .await;
        assert_eq!(failed.status, StatusCode::CREATED, "{}", failed.json);
        assert_eq!(failed.json["passed"], false, "{}", failed.json);
    }
    let mut check_events = Vec::new();
    for _ in 0..3 {
        let (_, body) = tokio::time::timeout(Duration::from_secs(10), received.recv())
            .await
            .expect("a delivery arrives")
            .unwrap();
        let event: Value = serde_json::from_str(&body).unwrap();
        if event["type"] == "frame.check_failed" {
            check_events.push(event);
        }
    }
    assert_eq!(check_events.len(), 1, "{check_events:?}");
    let check = &check_events[0]["check"];
    assert_eq!(check["marker"], "P2");
    assert_eq!(check["frame_id"], frame_id);
    assert!(
        (check["deviation_mm"].as_f64().unwrap() - 3.0).abs() < 1e-6,
        "{check}"
    );
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert!(
        received.try_recv().is_err(),
        "the second failure is not announced again"
    );
    server.stop().await.unwrap();
}
