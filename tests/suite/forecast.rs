//! The error before the first capture: every layout's forecast on a robot, over the API and
//! on the Start screen, from the robot's repeatability and touch noise.

use crate::common::api::{Api, assert_problem, create_token};
use crate::common::{self, signed_in};
use reqwest::StatusCode;

#[tokio::test]
async fn each_layout_is_forecast_before_the_first_capture() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let browser = signed_in(&base).await;
    let api = Api::new(&base, Some(&create_token(&browser, "mes", "read").await));
    let ratio = |layout: &'static str| {
        let api = &api;
        async move {
            let reply = api
                .get(&format!("/api/v1/layouts/{layout}/forecast?robot=sim-1"))
                .await;
            assert_eq!(reply.status, StatusCode::OK, "{}", reply.json);
            assert_eq!(reply.json["reference_rp_mm"], 0.08, "{}", reply.json);
            reply.json["ratio_to_reference"].as_f64().unwrap()
        }
    };
    let (three, five, nine) = (
        ratio("three-point").await,
        ratio("iso5-close").await,
        ratio("grid9").await,
    );
    // More touches, closer to the robot's own repeatability; five points near the study's 1.5.
    assert!(
        three > five && five > nine && nine > 1.0,
        "{three} {five} {nine}"
    );
    assert!((1.3..1.7).contains(&five), "{five}");

    assert_problem(
        &api.get("/api/v1/layouts/nope/forecast?robot=sim-1").await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "unknown_layout",
    );
    assert_problem(
        &api.get("/api/v1/layouts/grid9/forecast?robot=robot-9")
            .await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "unknown_robot",
    );

    let start = browser.get("/wizard/new").await;
    for layout in ["three-point", "iso5-close", "grid9"] {
        assert!(
            start
                .html
                .contains(&format!("data-testid=\"expected-{layout}\"")),
            "{layout}: {}",
            start.html
        );
    }
    assert!(
        start.html.contains(&format!(
            "<strong>{five:.1} ×</strong> the robot's own repeatability"
        )),
        "{}",
        start.html
    );
    server.stop().await.unwrap();
}

/// The heat map: the expected RP over the work area round the markers, least inside them and
/// growing beyond, over the API and drawn on the Start and placement screens.
#[tokio::test]
async fn the_expected_error_is_mapped_over_the_work_area() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let browser = signed_in(&base).await;
    let api = Api::new(&base, Some(&create_token(&browser, "mes", "read").await));
    let map = |layout: &'static str| {
        let api = &api;
        async move {
            let reply = api
                .get(&format!("/api/v1/layouts/{layout}/forecast?robot=sim-1"))
                .await;
            assert_eq!(reply.status, StatusCode::OK, "{}", reply.json);
            reply.json["map"].clone()
        }
    };
    let (three, five) = (map("three-point").await, map("iso5-close").await);
    // Every map covers the one work area the built-in layouts span (600 × 400 mm), with a
    // 60 mm margin, in 30 mm cells: layouts compare on the same table.
    for m in [&three, &five] {
        assert_eq!(m["area"]["x_min_mm"], -60.0, "{m}");
        assert_eq!(m["area"]["y_max_mm"], 460.0, "{m}");
        let rows = m["rp_mm"].as_array().unwrap();
        assert_eq!((rows.len(), rows[0].as_array().unwrap().len()), (17, 24));
    }
    let value = |m: &serde_json::Value, key: &str| m[key].as_f64().unwrap();
    // Never better than the robot itself (RP 0.08 mm); three points scatter most in the corner
    // opposite their origin, farther from the robot's own figure than five points anywhere.
    assert!(value(&five, "min_rp_mm") > 0.08, "{five}");
    assert!(
        value(&five, "max_rp_mm") > value(&five, "min_rp_mm"),
        "{five}"
    );
    assert!(
        value(&three, "max_rp_mm") > value(&five, "max_rp_mm"),
        "{three}"
    );

    let start = browser.get("/wizard/new").await;
    for layout in ["three-point", "iso5-close", "grid9"] {
        let testid = format!("data-testid=\"heat-map-{layout}\"><svg");
        assert!(start.html.contains(&testid), "{layout}: {}", start.html);
    }
    assert!(start.html.contains("expected RP (mm)"), "{}", start.html);

    let id = browser.start_session("iso5-wide", "heat-map").await;
    let placement = browser.get(&format!("/wizard/{id}/placement")).await;
    let html = &placement.html;
    assert!(
        html.contains("data-testid=\"placement-heat-map\"><svg"),
        "{html}"
    );
    assert!(
        html.contains("Expected error over the table · iso5-wide"),
        "{html}"
    );
    for marker in ["P1", "P5"] {
        assert!(html.contains(&format!("\n{marker}\n")), "{marker}: {html}");
    }
    server.stop().await.unwrap();
}
