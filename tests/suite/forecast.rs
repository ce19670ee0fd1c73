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
