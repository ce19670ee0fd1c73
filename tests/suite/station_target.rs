//! A station's target accuracy: set by a supervisor on its page and over the API (append-only,
//! with who and when), refused with the reason when it is not a sensible number of mm, and
//! what the wizard says about it at placement and from the fourth capture.

use reqwest::StatusCode;
use serde_json::{Value, json};

use crate::common::api::{Api, assert_problem, capture_at, create_session, create_token};
use crate::common::{self, Browser, field, signed_in};

async fn put(api: &Api, station: &str, body: Value) -> common::api::Reply {
    let request = api.request(
        reqwest::Method::PUT,
        &format!("/api/v1/stations/{station}/target"),
    );
    api.send(request.json(&body)).await
}

async fn set_on_page(browser: &Browser, accuracy: &str) -> common::Page {
    let page = browser.get("/stations/station-1/target").await;
    assert_eq!(page.status, StatusCode::OK, "{}", page.html);
    let csrf = field(&page.html, "csrf");
    browser
        .post(
            "/stations/station-1/target",
            &[("csrf", &csrf), ("accuracy", accuracy)],
        )
        .await
}

#[tokio::test]
async fn a_supervisor_sets_a_stations_target_on_the_page_and_the_api() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let browser = signed_in(&base).await;
    let writer = Api::new(&base, Some(&create_token(&browser, "mes", "write").await));
    let reader = Api::new(&base, Some(&create_token(&browser, "view", "read").await));

    let none = reader.get("/api/v1/stations/station-1/target").await;
    assert_eq!(none.status, StatusCode::OK, "{}", none.json);
    assert_eq!(none.json["accuracy_mm"], Value::Null, "{}", none.json);
    assert_eq!(none.json["set_by"], Value::Null, "{}", none.json);

    let set = put(&writer, "station-1", json!({"accuracy_mm": 0.5})).await;
    assert_eq!(set.status, StatusCode::OK, "{}", set.json);
    assert_eq!(set.json["accuracy_mm"], 0.5, "{}", set.json);
    assert_eq!(set.json["set_by"], "admin", "{}", set.json);
    let read = reader.get("/api/v1/stations/station-1/target").await;
    assert_eq!(read.json, set.json);

    for bad in [
        json!({"accuracy_mm": 0.0}),
        json!({"accuracy_mm": 60.0}),
        json!({"accuracy_mm": -1}),
    ] {
        let refused = put(&writer, "station-1", bad).await;
        assert_problem(&refused, StatusCode::UNPROCESSABLE_ENTITY, "bad_target");
        assert!(
            refused.json["detail"]
                .as_str()
                .unwrap()
                .contains("above 0 and at most 50")
        );
    }
    assert_problem(
        &put(&writer, "nowhere", json!({"accuracy_mm": 0.5})).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "unknown_station",
    );
    let read_only = put(&reader, "station-1", json!({"accuracy_mm": 0.5})).await;
    assert_eq!(
        read_only.status,
        StatusCode::FORBIDDEN,
        "{}",
        read_only.json
    );

    // The page: a comma is a decimal point; a word is refused with the reason.
    let refused = set_on_page(&browser, "fine").await;
    assert_eq!(
        refused.status,
        StatusCode::UNPROCESSABLE_ENTITY,
        "{}",
        refused.html
    );
    assert!(
        refused.html.contains("must be a number of mm"),
        "{}",
        refused.html
    );
    let saved = set_on_page(&browser, "0,12").await;
    assert_eq!(saved.status, StatusCode::OK, "{}", saved.html);
    assert!(
        saved.html.contains("In force: 0.12 mm by admin"),
        "{}",
        saved.html
    );
    assert_eq!(
        reader.get("/api/v1/stations/station-1/target").await.json["accuracy_mm"],
        0.12
    );

    // Empty clears it; the clearing is kept with who and when.
    let cleared = put(&writer, "station-1", json!({"accuracy_mm": null})).await;
    assert_eq!(cleared.json["accuracy_mm"], Value::Null, "{}", cleared.json);
    assert_eq!(cleared.json["set_by"], "admin", "{}", cleared.json);
    server.stop().await.unwrap();
}

/// The worst expected RP over the work area of `layout` on sim-1, mm.
async fn worst(api: &Api, layout: &str) -> f64 {
    let f = api
        .get(&format!("/api/v1/layouts/{layout}/forecast?robot=sim-1"))
        .await
        .json;
    f["map"]["max_rp_mm"].as_f64().unwrap()
}

#[tokio::test]
async fn placement_says_whether_the_layout_reaches_the_target_and_which_layouts_do() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let browser = signed_in(&base).await;
    let api = Api::of_browser(&browser).await;
    let (close, wide, grid) = (
        worst(&api, "iso5-close").await,
        worst(&api, "iso5-wide").await,
        worst(&api, "grid9").await,
    );
    // Over the whole table, markers spread over it hold the frame best: five wide ones beat
    // nine over 400 × 300 mm, which beat five close ones by far.
    assert!(wide < grid && grid < close, "{wide} {grid} {close}");

    // Between the grid and the close five: the close five does not reach it.
    let target = (grid + close) / 2.0;
    set_on_page(&browser, &format!("{target:.4}")).await;
    let id = browser.start_session("iso5-close", "target-a").await;
    let html = browser.get(&format!("/wizard/{id}/placement")).await.html;
    assert!(html.contains("data-testid=\"target-advice\""), "{html}");
    assert!(
        html.contains(&format!(
            "iso5-close does not reach it: {close:.2} mm expected at worst with 5 touches"
        )),
        "{html}"
    );
    let wide_first = html
        .find("<strong>iso5-wide</strong> (5 touches")
        .expect(&html);
    let grid_after = html.find("<strong>grid9</strong> (9 touches").expect(&html);
    assert!(wide_first < grid_after, "{html}");
    assert!(!html.contains("<strong>iso5-close</strong>"), "{html}");
    let discarded = api
        .post(&format!("/api/v1/sessions/{id}/discard"), json!({}))
        .await;
    assert_eq!(discarded.status, StatusCode::OK, "{}", discarded.json);

    // Below the robot's own repeatability nothing reaches it.
    set_on_page(&browser, "0.05").await;
    let id = browser.start_session("grid9", "target-b").await;
    let html = browser.get(&format!("/wizard/{id}/placement")).await.html;
    assert!(
        html.contains("No layout reaches it with one touch per marker"),
        "{html}"
    );
    server.stop().await.unwrap();
}

#[tokio::test]
async fn from_the_fourth_capture_the_screen_says_whether_the_target_is_reached() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let browser = signed_in(&base).await;
    let api = Api::of_browser(&browser).await;
    let before = worst(&api, "iso5-close").await;
    set_on_page(&browser, &format!("{:.4}", before * 1.5)).await;

    // Exact captures: less scatter than assumed, the target is reached.
    let (id, _) = create_session(&api, "sim-1", "iso5-close", "target-c").await;
    for (marker, robot) in [
        ("P1", [0.0, 0.0, 0.0]),
        ("P2", [200.0, 0.0, 0.0]),
        ("P3", [200.0, 150.0, 0.0]),
        ("P4", [0.0, 150.0, 0.0]),
    ] {
        capture_at(&api, id, marker, robot).await;
    }
    let view = api.get(&format!("/api/v1/sessions/{id}")).await.json;
    let worst_now = view["expected"]["worst_rp_mm"].as_f64().unwrap();
    assert!(worst_now < before, "{worst_now} {before}");
    let html = browser.get(&format!("/wizard/{id}/capture")).await.html;
    assert!(html.contains("<strong>Target reached:</strong>"), "{html}");
    let discarded = api
        .post(&format!("/api/v1/sessions/{id}/discard"), json!({}))
        .await;
    assert_eq!(discarded.status, StatusCode::OK, "{}", discarded.json);

    // P4 0.4 mm high: the line scatters far more than assumed, the target is not reached.
    let (id, _) = create_session(&api, "sim-1", "iso5-close", "target-d").await;
    for (marker, robot) in [
        ("P1", [0.0, 0.0, 0.0]),
        ("P2", [200.0, 0.0, 0.0]),
        ("P3", [200.0, 150.0, 0.0]),
        ("P4", [0.0, 150.0, 0.4]),
    ] {
        capture_at(&api, id, marker, robot).await;
    }
    let html = browser.get(&format!("/wizard/{id}/capture")).await.html;
    assert!(
        html.contains("<strong>Target not reached:</strong>"),
        "{html}"
    );
    server.stop().await.unwrap();
}
