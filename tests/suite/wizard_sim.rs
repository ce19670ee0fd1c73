//! The wizard end to end on the real simulator, as `uframe serve` runs it.

use crate::common::{self, FIVE, signed_in};
use reqwest::StatusCode;

async fn calibrate_on_simulator(layout: &str, markers: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let browser = signed_in(&base).await;
    let id = browser.start_session(layout, "table-A").await;
    browser.action(id, "placement").await;
    let mut result = None;
    for (i, marker) in markers.iter().enumerate() {
        let page = browser.guide_and_capture(id, marker, marker).await;
        assert_eq!(page.status, StatusCode::OK, "{}", page.html);
        if i + 1 == markers.len() {
            // The last capture computes the frame.
            assert!(page.url.ends_with("/result"), "{}", page.url);
            result = Some(page);
            break;
        }
        assert!(
            page.html
                .contains(&format!("{} of {}", i + 1, markers.len()))
        );
        assert!(
            !page.html.contains("distance-check-failed"),
            "{}",
            page.html
        );
    }
    let result = result.expect("the last capture shows the result");
    assert!(
        result.html.contains("data-testid=\"verdict\""),
        "{}",
        result.html
    );
    assert!(result.html.contains("data-testid=\"rms\""));
    let done = browser.action(id, "accept").await;
    assert!(
        done.html.contains("data-testid=\"frame-version\">1<"),
        "{}",
        done.html
    );
    server.stop().await.unwrap();
}

#[tokio::test]
async fn five_point_calibration_on_the_simulator() {
    calibrate_on_simulator("iso5-close", &FIVE).await;
}

#[tokio::test]
async fn three_point_calibration_on_the_simulator() {
    calibrate_on_simulator("three-point", &["P1", "P2", "P3"]).await;
}
