//! Every REST API route through the real server: credentials (401, 403, CSRF), malformed and
//! oversized bodies (400, 413), invalid geometry (422), unknown things (404), state conflicts
//! (409), all as RFC 9457 problem documents; tokens from the admin page and from the CLI.

use std::sync::Arc;

use crate::common::api::{Api, Reply, assert_problem, create_token};
use crate::common::{self, Browser, FakeRobot, field, signed_in, uframe};
use async_trait::async_trait;
use nalgebra::Vector3;
use reqwest::{Method, StatusCode};
use serde_json::{Value, json};
use tokio::sync::watch;
use uframe::config::RobotSettings;
use uframe::fleet::{Fleet, FleetRobot};
use uframe::robot::{
    BurstSpec, Capabilities, Capture, RobotBackend, RobotError, RobotState, TcpReading,
};

struct Fixture {
    server: common::TestServer,
    admin: Browser,
    read: Api,
    write: Api,
    anonymous: Api,
}

async fn fixture(dir: &tempfile::TempDir) -> Fixture {
    let server = common::start(&common::db_path(dir), Arc::new(FakeRobot::new())).await;
    let admin = signed_in(&server.base).await;
    let read = Api::new(
        &server.base,
        Some(&create_token(&admin, "reader", "read").await),
    );
    let write = Api::new(
        &server.base,
        Some(&create_token(&admin, "writer", "write").await),
    );
    let anonymous = Api::new(&server.base, None);
    Fixture {
        admin,
        read,
        write,
        anonymous,
        server,
    }
}

fn five_point_solve() -> Value {
    json!({"method": "best_fit", "points": [
        {"name": "P1", "user": [0.0, 0.0, 0.0], "robot": [400.0, 100.0, 20.0]},
        {"name": "P2", "user": [200.0, 0.0, 0.0], "robot": [600.0, 100.0, 20.0]},
        {"name": "P3", "user": [200.0, 150.0, 0.0], "robot": [600.0, 250.0, 20.0]},
        {"name": "P4", "user": [0.0, 150.0, 0.0], "robot": [400.0, 250.0, 20.0]},
        {"name": "P5", "user": [100.0, 75.0, 0.0], "robot": [500.0, 175.0, 20.0]}
    ]})
}

async fn new_session(api: &Api, layout: &str) -> i64 {
    let r = api
        .post(
            "/api/v1/sessions",
            json!({"robot": "sim-1", "station": "station-1", "frame_name": "table-A", "layout": layout}),
        )
        .await;
    assert_eq!(r.status, StatusCode::CREATED, "{}", r.json);
    r.json["id"].as_i64().unwrap()
}

/// Three manual captures of the three-point layout, a rotation of 0 about z, offset (400, 100, 20).
async fn capture_three(api: &Api, id: i64) {
    for (marker, robot) in [
        ("P1", [400.0, 100.0, 20.0]),
        ("P2", [600.0, 100.0, 20.0]),
        ("P3", [400.0, 250.0, 20.0]),
    ] {
        let r = api
            .post(
                &format!("/api/v1/sessions/{id}/captures"),
                json!({"marker": marker, "robot": robot}),
            )
            .await;
        assert_eq!(r.status, StatusCode::CREATED, "{}", r.json);
    }
}

#[tokio::test]
async fn only_healthz_and_the_openapi_document_are_open() {
    let dir = tempfile::tempdir().unwrap();
    let f = fixture(&dir).await;
    assert_eq!(f.anonymous.get("/healthz").await.status, StatusCode::OK);
    let doc = f.anonymous.get("/api/v1/openapi.json").await;
    assert_eq!(doc.status, StatusCode::OK);
    assert_eq!(doc.json["openapi"].as_str().unwrap().get(..3), Some("3.1"));

    for (method, path) in [
        (Method::GET, "/api/v1/robots"),
        (Method::GET, "/api/v1/stations"),
        (Method::GET, "/api/v1/layouts"),
        (Method::GET, "/api/v1/sessions"),
        (Method::GET, "/api/v1/sessions/1"),
        (Method::GET, "/api/v1/frames"),
        (Method::GET, "/api/v1/frames/1"),
        (Method::GET, "/api/v1/frames/1/versions"),
        (Method::GET, "/api/v1/webhooks/deliveries"),
        (Method::POST, "/api/v1/solve"),
        (Method::POST, "/api/v1/convert"),
        (Method::POST, "/api/v1/repeatability"),
        (Method::POST, "/api/v1/sessions"),
        (Method::POST, "/api/v1/sessions/1/captures"),
        (Method::POST, "/api/v1/sessions/1/sim/guide"),
        (Method::POST, "/api/v1/sessions/1/solve"),
        (Method::POST, "/api/v1/sessions/1/accept"),
        (Method::POST, "/api/v1/sessions/1/discard"),
        (Method::POST, "/api/v1/frames/1/transform"),
        (Method::GET, "/metrics"),
    ] {
        let r = f
            .anonymous
            .send(f.anonymous.request(method.clone(), path).json(&json!({})))
            .await;
        assert_problem(&r, StatusCode::UNAUTHORIZED, "unauthorized");
        assert_eq!(r.headers["www-authenticate"], "Bearer", "{method} {path}");
    }
    let forged = Api::new(&f.server.base, Some("uft_not-a-token"));
    assert_problem(
        &forged.get("/api/v1/robots").await,
        StatusCode::UNAUTHORIZED,
        "unauthorized",
    );
    // Metrics with a token.
    let metrics = f.read.get("/metrics").await;
    assert_eq!(metrics.status, StatusCode::OK);
    assert!(
        metrics
            .json
            .as_str()
            .unwrap()
            .contains("uframe_http_requests_total")
    );
    f.server.server.stop().await.unwrap();
}

#[tokio::test]
async fn a_read_token_reads_and_computes_but_cannot_write() {
    let dir = tempfile::tempdir().unwrap();
    let f = fixture(&dir).await;
    let id = new_session(&f.write, "iso5-close").await;
    for path in [
        "/api/v1/sessions".to_owned(),
        format!("/api/v1/sessions/{id}/captures"),
        format!("/api/v1/sessions/{id}/sim/guide"),
        format!("/api/v1/sessions/{id}/solve"),
        format!("/api/v1/sessions/{id}/accept"),
        format!("/api/v1/sessions/{id}/discard"),
    ] {
        let r = f.read.post(&path, json!({"marker": "P1"})).await;
        assert_problem(&r, StatusCode::FORBIDDEN, "forbidden");
    }
    assert_problem(
        &f.read.get("/api/v1/webhooks/deliveries").await,
        StatusCode::FORBIDDEN,
        "forbidden",
    );
    assert_eq!(
        f.write.get("/api/v1/webhooks/deliveries").await.status,
        StatusCode::OK
    );
    assert_eq!(
        f.read
            .post("/api/v1/solve", five_point_solve())
            .await
            .status,
        StatusCode::OK
    );
    assert_eq!(
        f.read.get(&format!("/api/v1/sessions/{id}")).await.status,
        StatusCode::OK
    );

    // A revoked token is refused from then on.
    let page = f.admin.get("/admin/tokens").await;
    let csrf = field(&page.html, "csrf");
    assert!(
        page.html.contains("data-testid=\"revoke-1\""),
        "{}",
        page.html
    );
    // Token 1 is the reader (created first).
    let revoked = f
        .admin
        .post("/admin/tokens/1/revoke", &[("csrf", &csrf)])
        .await;
    assert_eq!(revoked.status, StatusCode::OK);
    assert!(revoked.html.contains("revoked"));
    assert_problem(
        &f.read.get("/api/v1/robots").await,
        StatusCode::UNAUTHORIZED,
        "unauthorized",
    );
    f.server.server.stop().await.unwrap();
}

#[tokio::test]
async fn browser_sessions_work_with_the_csrf_header() {
    let dir = tempfile::tempdir().unwrap();
    let f = fixture(&dir).await;
    let url = format!("{}/api/v1/sessions", f.server.base);
    let body = json!({"robot": "sim-1", "station": "station-1", "frame_name": "t", "layout": "three-point"});
    let get = f.admin.client.get(&url).send().await.unwrap();
    assert_eq!(get.status(), StatusCode::OK);
    let without = f.admin.client.post(&url).json(&body).send().await.unwrap();
    assert_eq!(without.status(), StatusCode::FORBIDDEN);
    assert_eq!(
        without.headers()["content-type"],
        "application/problem+json"
    );
    let refused: Value = without.json().await.unwrap();
    assert_eq!(refused["code"], "forbidden", "{refused}");
    assert!(
        refused["detail"]
            .as_str()
            .unwrap()
            .contains("must send its CSRF token in X-CSRF-Token"),
        "{refused}"
    );
    let csrf = f.admin.csrf().await;
    let with = f
        .admin
        .client
        .post(&url)
        .header("X-CSRF-Token", csrf)
        .json(&body)
        .send()
        .await
        .unwrap();
    assert_eq!(with.status(), StatusCode::CREATED);
    let created: Value = with.json().await.unwrap();
    assert_eq!(created["operator"], "admin");

    // The docs page is for signed-in users, and served from the binary.
    let docs = f.admin.get("/api/docs").await;
    assert_eq!(docs.status, StatusCode::OK);
    assert!(docs.html.contains("/static/api-docs.js"));
    assert!(
        !docs.html.contains("src=\"http") && !docs.html.contains("href=\"http"),
        "no CDN"
    );
    assert_eq!(
        f.admin.get("/static/api-docs.js").await.status,
        StatusCode::OK
    );
    let anonymous = Browser::new(&f.server.base).get("/api/docs").await;
    assert!(anonymous.url.ends_with("/login"), "{}", anonymous.url);
    f.server.server.stop().await.unwrap();
}

#[tokio::test]
async fn compute_routes_speak_the_cli_documents() {
    let dir = tempfile::tempdir().unwrap();
    let f = fixture(&dir).await;
    let api = &f.read;
    let solved = api.post("/api/v1/solve", five_point_solve()).await;
    assert_eq!(solved.status, StatusCode::OK, "{}", solved.json);
    assert_eq!(solved.json["frame"]["matrix"][0][3], 400.0);
    assert!(solved.json["formats"]["kuka"].is_array());

    let mut collinear = five_point_solve();
    for (i, p) in collinear["points"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .enumerate()
    {
        let x = i as f64 * 50.0;
        p["user"] = json!([x, 0.0, 0.0]);
        p["robot"] = json!([400.0 + x, 100.0, 20.0]);
    }
    let r = api.post("/api/v1/solve", collinear).await;
    assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "collinear_points");
    assert!(r.json["detail"].as_str().unwrap().contains("line"));

    let malformed = api
        .send(
            api.request(Method::POST, "/api/v1/solve")
                .header("content-type", "application/json")
                .body("{\"method\": "),
        )
        .await;
    assert_problem(&malformed, StatusCode::BAD_REQUEST, "invalid_json");
    let wrong_shape = api
        .post("/api/v1/solve", json!({"method": "magic", "points": []}))
        .await;
    assert_problem(&wrong_shape, StatusCode::BAD_REQUEST, "invalid_json");
    let not_json = api
        .send(
            api.request(Method::POST, "/api/v1/solve")
                .body("method=best_fit"),
        )
        .await;
    assert_problem(
        &not_json,
        StatusCode::UNSUPPORTED_MEDIA_TYPE,
        "unsupported_media_type",
    );
    let huge = format!(
        "{{\"method\": \"best_fit\", \"points\": [], \"pad\": \"{}\"}}",
        "x".repeat(300 * 1024)
    );
    let too_large = api
        .send(
            api.request(Method::POST, "/api/v1/solve")
                .header("content-type", "application/json")
                .body(huge.clone()),
        )
        .await;
    assert_problem(
        &too_large,
        StatusCode::PAYLOAD_TOO_LARGE,
        "payload_too_large",
    );
    // With an Idempotency-Key the body is read by the key's layer: the same 413.
    let too_large = api
        .send(
            api.request(Method::POST, "/api/v1/solve")
                .header("content-type", "application/json")
                .header("Idempotency-Key", "big")
                .body(huge),
        )
        .await;
    assert_problem(
        &too_large,
        StatusCode::PAYLOAD_TOO_LARGE,
        "payload_too_large",
    );

    let converted = api
        .post(
            "/api/v1/convert",
            json!({"from": "kuka", "pose": [400.0, 100.0, 20.0, 90.0, 0.0, 0.0]}),
        )
        .await;
    assert_eq!(converted.status, StatusCode::OK, "{}", converted.json);
    assert!((converted.json["formats"]["kuka"][3].as_f64().unwrap() - 90.0).abs() < 1e-9);
    let bad_pose = api
        .post(
            "/api/v1/convert",
            json!({"from": "kuka", "pose": [1.0, 2.0]}),
        )
        .await;
    assert_problem(&bad_pose, StatusCode::UNPROCESSABLE_ENTITY, "invalid_pose");

    let samples: Vec<f64> = (0..30).map(|k| 10.0 + 0.01 * f64::from(k % 5)).collect();
    let rp = api
        .post(
            "/api/v1/repeatability",
            json!({"kind": "1d", "poses": [{"name": "A", "samples": samples}]}),
        )
        .await;
    assert_eq!(rp.status, StatusCode::OK, "{}", rp.json);
    assert!(rp.json["rp_all_mm"].as_f64().unwrap() > 0.0);
    let none = api
        .post("/api/v1/repeatability", json!({"kind": "1d", "poses": []}))
        .await;
    assert_problem(&none, StatusCode::UNPROCESSABLE_ENTITY, "invalid_input");
    f.server.server.stop().await.unwrap();
}

#[tokio::test]
async fn catalog_routes_list_robots_stations_and_layouts() {
    let dir = tempfile::tempdir().unwrap();
    let f = fixture(&dir).await;
    let robots = f.read.get("/api/v1/robots").await;
    assert_eq!(robots.status, StatusCode::OK);
    assert_eq!(robots.json[0]["name"], "sim-1");
    assert_eq!(robots.json[0]["capabilities"]["simulated"], true);
    assert_eq!(robots.json[0]["connection"]["state"], "connected");
    let stations = f.read.get("/api/v1/stations").await;
    assert_eq!(stations.json[0]["name"], "station-1");
    let layouts = f.read.get("/api/v1/layouts").await;
    let names: Vec<&str> = layouts
        .json
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["name"].as_str().unwrap())
        .collect();
    assert!(
        names.contains(&"iso5-close") && names.contains(&"three-point"),
        "{names:?}"
    );
    assert_problem(
        &f.read.get("/api/v1/nothing-here").await,
        StatusCode::NOT_FOUND,
        "not_found",
    );
    let wrong_method = f
        .read
        .send(f.read.request(Method::DELETE, "/api/v1/robots"))
        .await;
    assert_problem(
        &wrong_method,
        StatusCode::METHOD_NOT_ALLOWED,
        "method_not_allowed",
    );
    f.server.server.stop().await.unwrap();
}

#[tokio::test]
async fn session_routes_refuse_what_does_not_fit_the_state() {
    let dir = tempfile::tempdir().unwrap();
    let f = fixture(&dir).await;
    let api = &f.write;
    for (body, code) in [
        (
            json!({"robot": "nope", "station": "station-1", "frame_name": "t", "layout": "iso5-close"}),
            "unknown_robot",
        ),
        (
            json!({"robot": "sim-1", "station": "nope", "frame_name": "t", "layout": "iso5-close"}),
            "unknown_station",
        ),
        (
            json!({"robot": "sim-1", "station": "station-1", "frame_name": "t", "layout": "nope"}),
            "unknown_layout",
        ),
        (
            json!({"robot": "sim-1", "station": "station-1", "frame_name": "a b", "layout": "iso5-close"}),
            "bad_frame_name",
        ),
    ] {
        assert_problem(
            &api.post("/api/v1/sessions", body).await,
            StatusCode::UNPROCESSABLE_ENTITY,
            code,
        );
    }
    assert_problem(
        &api.post("/api/v1/sessions", json!({"robot": "sim-1"}))
            .await,
        StatusCode::BAD_REQUEST,
        "invalid_json",
    );
    assert_problem(
        &api.get("/api/v1/sessions/999").await,
        StatusCode::NOT_FOUND,
        "session_not_found",
    );
    assert_problem(
        &api.post("/api/v1/sessions/999/captures", json!({"marker": "P1"}))
            .await,
        StatusCode::NOT_FOUND,
        "session_not_found",
    );
    assert_problem(
        &api.post("/api/v1/sessions/999/sim/guide", json!({"marker": "P1"}))
            .await,
        StatusCode::NOT_FOUND,
        "session_not_found",
    );

    let id = new_session(api, "three-point").await;
    let captures = format!("/api/v1/sessions/{id}/captures");
    assert_problem(
        &api.post(&captures, json!({"marker": "P9"})).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "unknown_marker",
    );
    assert_problem(
        &api.post(&format!("/api/v1/sessions/{id}/solve"), json!({}))
            .await,
        StatusCode::CONFLICT,
        "incomplete",
    );
    assert_problem(
        &api.post(&format!("/api/v1/sessions/{id}/accept"), json!({}))
            .await,
        StatusCode::CONFLICT,
        "wrong_step",
    );
    // The robot moving: the capture is refused, nothing is stored.
    f.server.robot.set_moving(true);
    assert_problem(
        &api.post(&captures, json!({"marker": "P1"})).await,
        StatusCode::CONFLICT,
        "robot_moving",
    );
    f.server.robot.set_moving(false);
    let guided = api
        .post(
            &format!("/api/v1/sessions/{id}/sim/guide"),
            json!({"marker": "P1"}),
        )
        .await;
    assert_eq!(guided.status, StatusCode::OK, "{}", guided.json);
    let captured = api.post(&captures, json!({"marker": "P1"})).await;
    assert_eq!(captured.status, StatusCode::CREATED);
    assert_eq!(captured.json["markers"][0]["capture"]["source"], "backend");
    assert_eq!(captured.json["next_marker"], "P2");

    // A wrong point is flagged at capture time by the distance check.
    let wrong = api
        .post(&captures, json!({"marker": "P2", "robot": [0.0, 0.0, 0.0]}))
        .await;
    assert_eq!(wrong.status, StatusCode::CREATED);
    assert_eq!(wrong.json["wrong_marker"]["failing"][0]["ok"], false);

    // Discard: once, then a conflict (and the robot is free for the next session).
    let discarded = api
        .post(&format!("/api/v1/sessions/{id}/discard"), json!({}))
        .await;
    assert_eq!(discarded.status, StatusCode::OK);
    assert_eq!(discarded.json["status"], "discarded");
    let again = api
        .post(&format!("/api/v1/sessions/{id}/discard"), json!({}))
        .await;
    assert_problem(&again, StatusCode::CONFLICT, "session_closed");
    let detail = again.json["detail"].as_str().unwrap();
    assert!(
        detail.contains("was already discarded"),
        "says which: {detail}"
    );

    // Collinear captures: solving is refused with the geometry's message.
    let line = new_session(api, "three-point").await;
    for (marker, robot) in [
        ("P1", [400.0, 100.0, 20.0]),
        ("P2", [600.0, 100.0, 20.0]),
        ("P3", [500.0, 100.0, 20.0]),
    ] {
        api.post(
            &format!("/api/v1/sessions/{line}/captures"),
            json!({"marker": marker, "robot": robot}),
        )
        .await;
    }
    let r = api
        .post(&format!("/api/v1/sessions/{line}/solve"), json!({}))
        .await;
    assert_eq!(r.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", r.json);
    api.post(&format!("/api/v1/sessions/{line}/discard"), json!({}))
        .await;

    // Solve twice is the same fit; accept, then nothing more.
    let good = new_session(api, "three-point").await;
    capture_three(api, good).await;
    let once = api
        .post(&format!("/api/v1/sessions/{good}/solve"), json!({}))
        .await;
    assert_eq!(once.status, StatusCode::OK, "{}", once.json);
    let twice = api
        .post(&format!("/api/v1/sessions/{good}/solve"), json!({}))
        .await;
    assert_eq!(twice.json["solution"], once.json["solution"]);
    let accepted = api
        .post(&format!("/api/v1/sessions/{good}/accept"), json!({}))
        .await;
    assert_eq!(accepted.status, StatusCode::CREATED);
    let frame = accepted.json["id"].as_i64().unwrap();
    assert_problem(
        &api.post(&format!("/api/v1/sessions/{good}/accept"), json!({}))
            .await,
        StatusCode::CONFLICT,
        "session_closed",
    );
    assert_problem(
        &api.post(
            &format!("/api/v1/sessions/{good}/captures"),
            json!({"marker": "P1", "robot": [1.0, 2.0, 3.0]}),
        )
        .await,
        StatusCode::CONFLICT,
        "session_closed",
    );
    assert_problem(
        &api.post("/api/v1/sessions/999/discard", json!({})).await,
        StatusCode::NOT_FOUND,
        "session_not_found",
    );

    // Frames: 404s, and a transform of an implausible point is a 422.
    assert_problem(
        &api.get("/api/v1/frames/999").await,
        StatusCode::NOT_FOUND,
        "not_found",
    );
    assert_problem(
        &api.get("/api/v1/frames/999/versions").await,
        StatusCode::NOT_FOUND,
        "not_found",
    );
    assert_problem(
        &api.post(
            "/api/v1/frames/999/transform",
            json!({"points": [], "from": "user"}),
        )
        .await,
        StatusCode::NOT_FOUND,
        "not_found",
    );
    let far = api
        .post(
            &format!("/api/v1/frames/{frame}/transform"),
            json!({"points": [[1e300, 0.0, 0.0]], "from": "user"}),
        )
        .await;
    assert_eq!(far.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", far.json);
    let bad_space = api
        .post(
            &format!("/api/v1/frames/{frame}/transform"),
            json!({"points": [], "from": "tool"}),
        )
        .await;
    assert_problem(&bad_space, StatusCode::BAD_REQUEST, "invalid_json");
    f.server.server.stop().await.unwrap();
}

#[tokio::test]
async fn the_session_list_filters_and_pages_with_a_cursor() {
    let dir = tempfile::tempdir().unwrap();
    let f = fixture(&dir).await;
    let api = &f.write;
    // One open session per robot: each is discarded before the next starts, but the last.
    let mut ids = Vec::new();
    for layout in ["three-point", "iso5-close", "three-point"] {
        if let Some(open) = ids.last() {
            api.post(&format!("/api/v1/sessions/{open}/discard"), json!({}))
                .await;
        }
        ids.push(new_session(api, layout).await);
    }

    let first = f.read.get("/api/v1/sessions?limit=2").await;
    assert_eq!(first.status, StatusCode::OK);
    let page: Vec<i64> = first.json["items"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["id"].as_i64().unwrap())
        .collect();
    assert_eq!(page, [ids[2], ids[1]]);
    let cursor = first.json["next_cursor"].as_str().unwrap();
    let second = f
        .read
        .get(&format!("/api/v1/sessions?limit=2&cursor={cursor}"))
        .await;
    assert_eq!(second.json["items"][0]["id"], ids[0]);
    assert!(second.json["next_cursor"].is_null());

    let count = |reply: Reply| reply.json["items"].as_array().unwrap().len();
    assert_eq!(
        count(f.read.get("/api/v1/sessions?outcome=discarded").await),
        2
    );
    assert_eq!(
        count(f.read.get("/api/v1/sessions?method=best_fit").await),
        1
    );
    assert_eq!(count(f.read.get("/api/v1/sessions?operator=admin&robot=sim-1&station=station-1&frame_name=table-A").await), 3);
    assert_eq!(
        count(f.read.get("/api/v1/sessions?operator=nobody").await),
        0
    );
    let today = chrono::Utc::now().format("%Y-%m-%d").to_string();
    assert_eq!(
        count(
            f.read
                .get(&format!("/api/v1/sessions?from={today}&to={today}"))
                .await
        ),
        3
    );
    assert_eq!(count(f.read.get("/api/v1/sessions?to=2000-01-01").await), 0);
    assert_eq!(
        count(
            f.read
                .get("/api/v1/sessions?from=2000-01-01T00:00:00Z")
                .await
        ),
        3
    );
    assert_problem(
        &f.read.get("/api/v1/sessions?cursor=abc").await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "invalid_cursor",
    );
    assert_problem(
        &f.read.get("/api/v1/sessions?limit=0").await,
        StatusCode::BAD_REQUEST,
        "invalid_query",
    );
    assert_problem(
        &f.read.get("/api/v1/sessions?from=yesterday").await,
        StatusCode::BAD_REQUEST,
        "invalid_query",
    );
    f.server.server.stop().await.unwrap();
}

/// The fake robot without its simulator controls: a real robot, as far as the API can tell.
struct RealRobot(FakeRobot);

#[async_trait]
impl RobotBackend for RealRobot {
    fn name(&self) -> &str {
        self.0.name()
    }
    fn capabilities(&self) -> Capabilities {
        Capabilities {
            simulated: false,
            ..self.0.capabilities()
        }
    }
    fn watch(&self) -> watch::Receiver<RobotState> {
        self.0.watch()
    }
    async fn tcp(&self) -> Result<TcpReading, RobotError> {
        self.0.tcp().await
    }
    async fn is_still(&self) -> Result<bool, RobotError> {
        self.0.is_still().await
    }
    async fn capture(&self, burst: BurstSpec) -> Result<Capture, RobotError> {
        self.0.capture(burst).await
    }
    async fn move_linear(&self, target: Vector3<f64>, speed: f64) -> Result<(), RobotError> {
        self.0.move_linear(target, speed).await
    }
    async fn jog(&self, delta: Vector3<f64>) -> Result<(), RobotError> {
        self.0.jog(delta).await
    }
    async fn read_probe(&self) -> Result<f64, RobotError> {
        self.0.read_probe().await
    }
}

#[tokio::test]
async fn sim_guide_is_404_on_a_real_robot_on_the_api_and_the_page() {
    let dir = tempfile::tempdir().unwrap();
    let fleet = Fleet::new([FleetRobot {
        settings: RobotSettings::default_sim(),
        backend: Arc::new(RealRobot(FakeRobot::new())),
    }]);
    let server = uframe::server::start(common::settings(&common::db_path(&dir)), fleet)
        .await
        .unwrap();
    let base = format!("http://{}", server.addr);
    let browser = signed_in(&base).await;
    let api = Api::new(&base, Some(&create_token(&browser, "w", "write").await));
    let id = new_session(&api, "three-point").await;
    let r = api
        .post(
            &format!("/api/v1/sessions/{id}/sim/guide"),
            json!({"marker": "P1"}),
        )
        .await;
    assert_problem(&r, StatusCode::NOT_FOUND, "not_simulated");
    // The wizard's guide button refuses it with the same status, on the capture screen.
    let csrf = browser.csrf().await;
    let page = browser
        .post(
            &format!("/wizard/{id}/guide"),
            &[("csrf", csrf.as_str()), ("marker", "P1")],
        )
        .await;
    assert_eq!(page.status, StatusCode::NOT_FOUND, "{}", page.html);
    assert!(page.html.contains("is not the simulator"), "{}", page.html);
    server.stop().await.unwrap();
}

#[tokio::test]
async fn the_cli_creates_a_token_that_the_server_accepts() {
    let dir = tempfile::tempdir().unwrap();
    let db = common::db_path(&dir);
    let server = common::start(&db, Arc::new(FakeRobot::new())).await;
    let output = uframe()
        .args([
            "admin",
            "create-token",
            "--name",
            "plc-gateway",
            "--scope",
            "read",
            "--database",
        ])
        .arg(&db)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let token = String::from_utf8(output.stdout).unwrap().trim().to_owned();
    assert!(token.starts_with("uft_"), "{token}");
    let api = Api::new(&server.base, Some(&token));
    assert_eq!(api.get("/api/v1/frames").await.status, StatusCode::OK);
    assert_problem(
        &api.post("/api/v1/sessions", json!({"robot": "sim-1", "station": "station-1", "frame_name": "t", "layout": "three-point"})).await,
        StatusCode::FORBIDDEN,
        "forbidden",
    );
    let refused = uframe()
        .args([
            "admin",
            "create-token",
            "--name",
            "x",
            "--scope",
            "write",
            "--created-by",
            "nobody",
            "--database",
        ])
        .arg(&db)
        .output()
        .unwrap();
    assert_eq!(refused.status.code(), Some(2));
    server.server.stop().await.unwrap();
}

/// Names and texts take one rule wherever they come in: the shell's create-user refuses
/// HTML, a formula prefix and a direction override ("\u{202E}nimda" shows as "admin"), and the
/// admin page refuses a token name with one.
#[tokio::test]
async fn names_with_markup_formulas_or_hidden_characters_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let db = common::db_path(&dir);
    let server = common::start(&db, Arc::new(FakeRobot::new())).await;
    for name in [
        "<b>boss</b>",
        "=HYPERLINK(\"x\")",
        "\u{202E}nimda",
        "anna meier",
    ] {
        let refused = uframe()
            .args(["admin", "create-user", name, "--role", "operator"])
            .args(["--password", "long enough", "--database"])
            .arg(&db)
            .output()
            .unwrap();
        assert!(!refused.status.success(), "{name:?} was created");
        let stderr = String::from_utf8_lossy(&refused.stderr);
        assert!(
            stderr.contains("is not valid: use 1 to 40 letters"),
            "{stderr}"
        );
    }
    let created = uframe()
        .args(["admin", "create-user", "anna.meier", "--role", "operator"])
        .args(["--password", "long enough", "--database"])
        .arg(&db)
        .output()
        .unwrap();
    assert!(
        created.status.success(),
        "{}",
        String::from_utf8_lossy(&created.stderr)
    );

    let admin = common::signed_in(&server.base).await;
    let csrf = admin.csrf().await;
    let page = admin
        .post(
            "/admin/tokens",
            &[("csrf", &csrf), ("name", "mes\u{202E}"), ("scope", "read")],
        )
        .await;
    assert_eq!(page.status, StatusCode::BAD_REQUEST, "{}", page.html);
    assert!(
        page.html.contains("invisible character U+202E"),
        "{}",
        page.html
    );
    server.server.stop().await.unwrap();
}

#[tokio::test]
async fn a_revoked_token_cannot_replay_an_idempotent_answer() {
    let dir = tempfile::tempdir().unwrap();
    let f = fixture(&dir).await;
    let create = || {
        f.write
            .request(Method::POST, "/api/v1/sessions")
            .header("Idempotency-Key", "start-1")
            .json(&json!({"robot": "sim-1", "station": "station-1", "frame_name": "t", "layout": "three-point"}))
    };
    let first = f.write.send(create()).await;
    assert_eq!(first.status, StatusCode::CREATED, "{}", first.json);
    let replayed = f.write.send(create()).await;
    assert_eq!(replayed.headers["idempotent-replayed"], "true");
    assert_eq!(replayed.json, first.json);

    // Token 2 is the writer (created second).
    let csrf = field(&f.admin.get("/admin/tokens").await.html, "csrf");
    let revoked = f
        .admin
        .post("/admin/tokens/2/revoke", &[("csrf", &csrf)])
        .await;
    assert_eq!(revoked.status, StatusCode::OK);
    let after = f.write.send(create()).await;
    assert_problem(&after, StatusCode::UNAUTHORIZED, "unauthorized");
    assert!(after.headers.get("idempotent-replayed").is_none());
    f.server.server.stop().await.unwrap();
}

/// The code an error page shows (`code: unknown_robot`), empty when the page has none.
fn page_code(html: &str) -> &str {
    html.split("data-testid=\"error-code\">code: ")
        .nth(1)
        .and_then(|rest| rest.split('<').next())
        .unwrap_or("")
}

/// The page and the API refused the same domain error with the same status and code.
fn assert_same_refusal(page: &common::Page, reply: &Reply, status: StatusCode, code: &str) {
    assert_problem(reply, status, code);
    assert_eq!(page.status, status, "{code}: {}", page.html);
    assert_eq!(page_code(&page.html), code, "{}", page.html);
}

#[tokio::test]
async fn the_same_domain_error_has_the_same_status_and_code_on_a_page_and_on_the_api() {
    let dir = tempfile::tempdir().unwrap();
    let f = fixture(&dir).await;
    let csrf = f.admin.csrf().await;
    let start = |robot: &'static str, station: &'static str| {
        let csrf = csrf.clone();
        let f = &f;
        async move {
            let page = f
                .admin
                .post(
                    "/wizard",
                    &[
                        ("csrf", csrf.as_str()),
                        ("robot", robot),
                        ("station", station),
                        ("frame_name", "table-A"),
                        ("layout", "three-point"),
                    ],
                )
                .await;
            let reply = f
                .write
                .post(
                    "/api/v1/sessions",
                    json!({"robot": robot, "station": station, "frame_name": "table-A", "layout": "three-point"}),
                )
                .await;
            (page, reply)
        }
    };
    let (page, reply) = start("robot-9", "station-1").await;
    assert_same_refusal(
        &page,
        &reply,
        StatusCode::UNPROCESSABLE_ENTITY,
        "unknown_robot",
    );
    let (page, reply) = start("sim-1", "nowhere").await;
    assert_same_refusal(
        &page,
        &reply,
        StatusCode::UNPROCESSABLE_ENTITY,
        "unknown_station",
    );

    let page = f.admin.get("/wizard/999999").await;
    let reply = f.read.get("/api/v1/sessions/999999").await;
    assert_same_refusal(&page, &reply, StatusCode::NOT_FOUND, "session_not_found");

    // Accepting a session that stands at Capture: the wrong step, then a closed session.
    let id = new_session(&f.write, "three-point").await;
    let accept = format!("/wizard/{id}/accept");
    let api_accept = format!("/api/v1/sessions/{id}/accept");
    let page = f.admin.post(&accept, &[("csrf", &csrf)]).await;
    let reply = f.write.post(&api_accept, json!({})).await;
    assert_same_refusal(&page, &reply, StatusCode::CONFLICT, reply.code());
    let discarded = f
        .write
        .post(&format!("/api/v1/sessions/{id}/discard"), json!({}))
        .await;
    assert_eq!(discarded.status, StatusCode::OK, "{}", discarded.json);
    let page = f.admin.post(&accept, &[("csrf", &csrf)]).await;
    let reply = f.write.post(&api_accept, json!({})).await;
    assert_same_refusal(&page, &reply, StatusCode::CONFLICT, "session_closed");

    // A reference run before any frame was accepted (or on a robot without a probe).
    let page = f
        .admin
        .post(
            "/robots/sim-1/reference",
            &[("csrf", csrf.as_str()), ("cycles", "5")],
        )
        .await;
    let reply = f
        .write
        .post("/api/v1/robots/sim-1/reference-runs", json!({"cycles": 5}))
        .await;
    assert!(
        ["no_frame", "robot_unable"].contains(&reply.code()),
        "{}",
        reply.json
    );
    assert_same_refusal(
        &page,
        &reply,
        StatusCode::UNPROCESSABLE_ENTITY,
        reply.code(),
    );
    f.server.server.stop().await.unwrap();
}
