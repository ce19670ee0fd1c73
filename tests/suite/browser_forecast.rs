//! The expected error before the first capture as the operator sees it at tablet size
//! (800 × 1280): the heat maps on the Start screen and the session's on the placement screen,
//! legible (the smallest label on screen) and within the screen's width, and a station's
//! target advised at placement and from the fourth capture, with the marker to add or the
//! touch that helps most, with screenshots `heat-map-start`, `heat-map-placement`, `target-advice-placement`,
//! `target-advice-capture`, `touch-advice-capture`, `add-marker-capture` and `add-marker-added`
//! (PNG) under `target/tmp/screenshots/`.
//! Skipped (or failed under `CI`) without Chromium, as `browser_wizard`.

use fantoccini::Client;
use reqwest::StatusCode;
use serde_json::json;

use crate::browser_wizard::{
    choose, find, open_browser, screenshot, sign_in, start_driver, tap, text_of,
};
use crate::common::api::{Api, create_session, guide_and_capture, set_target};
use crate::common::{self, FIVE, field, signed_in};

/// The heat map `testid` scrolled into view: its width on screen and the smallest label on it,
/// CSS px.
async fn shown(client: &Client, testid: &str) -> serde_json::Value {
    let script = format!(
        "const box = document.querySelector(\"[data-testid='{testid}']\");
         box.scrollIntoView({{block: 'center'}});
         const svg = box.querySelector('svg');
         const texts = Array.from(svg.querySelectorAll('text')).filter(t => t.textContent.trim());
         const smallest = Math.min(...texts.map(t => t.getBoundingClientRect().height));
         return {{width: svg.getBoundingClientRect().width, right: svg.getBoundingClientRect().right,
                 screen: window.innerWidth, smallest, labels: texts.length}};"
    );
    client
        .execute(&script, vec![])
        .await
        .expect("the script runs")
}

fn assert_legible(screen: &str, seen: &serde_json::Value) {
    eprintln!("{screen}: {seen}");
    let number = |key: &str| seen[key].as_f64().unwrap();
    assert!(
        number("right") <= number("screen"),
        "{screen}: wider than the screen: {seen}"
    );
    assert!(
        number("width") >= 480.0,
        "{screen}: too small to read: {seen}"
    );
    assert!(
        number("smallest") >= 12.0,
        "{screen}: a label is too small: {seen}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn heat_maps_on_start_and_placement_at_tablet_size() {
    let Some(driver) = start_driver().await else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let client = open_browser(&driver, 800, 1280).await;
    client.goto(&format!("{base}/login")).await.unwrap();
    sign_in(&client).await;
    client.goto(&format!("{base}/wizard/new")).await.unwrap();
    find(&client, "heat-map-iso5-wide").await;
    let seen = shown(&client, "heat-map-iso5-wide").await;
    assert_legible("start", &seen);
    screenshot(&client, "heat-map-start").await;

    // Tapping a layout's map chooses that layout.
    find(&client, "heat-map-iso5-wide")
        .await
        .click()
        .await
        .unwrap();
    tap(&client, "start").await;
    find(&client, "placement-heat-map").await;
    let seen = shown(&client, "placement-heat-map").await;
    assert_legible("placement", &seen);
    assert!(seen["labels"].as_u64() >= Some(5), "{seen}");
    let title = find(&client, "placement-heat-map")
        .await
        .text()
        .await
        .unwrap();
    assert!(title.contains("iso5-wide"), "{title}");
    screenshot(&client, "heat-map-placement").await;
    server.stop().await.unwrap();
}

/// Scrolls `testid` to the middle of the screen.
async fn scroll_to(client: &Client, testid: &str) {
    let script = format!(
        "document.querySelector(\"[data-testid='{testid}']\").scrollIntoView({{block: 'center'}});"
    );
    client
        .execute(&script, vec![])
        .await
        .expect("the script runs");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stations_target_is_advised_at_placement_and_from_the_fourth_capture() {
    let Some(driver) = start_driver().await else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    // The supervisor (the admin here) sets a target the wide five reach and the close do not.
    let supervisor = signed_in(&base).await;
    let page = supervisor.get("/stations/station-1/target").await;
    let csrf = field(&page.html, "csrf");
    supervisor
        .post(
            "/stations/station-1/target",
            &[("csrf", &csrf), ("accuracy", "0.2")],
        )
        .await;

    let client = open_browser(&driver, 800, 1280).await;
    client.goto(&format!("{base}/login")).await.unwrap();
    sign_in(&client).await;
    client.goto(&format!("{base}/wizard/new")).await.unwrap();
    choose(&client, "layout-iso5-close").await;
    tap(&client, "start").await;
    let advice = text_of(&client, "target-advice").await;
    assert!(advice.contains("iso5-close does not reach it"), "{advice}");
    assert!(advice.contains("iso5-wide (5 touches"), "{advice}");
    scroll_to(&client, "target-advice").await;
    screenshot(&client, "target-advice-placement").await;
    tap(&client, "confirm-placement").await;

    // Four guided captures over the API, then the capture screen as the operator sees it.
    let api = Api::of_browser(&supervisor).await;
    let id: i64 = client
        .current_url()
        .await
        .unwrap()
        .path_segments()
        .and_then(|mut s| s.nth(1).and_then(|id| id.parse().ok()))
        .expect("the session's id in the address");
    guide_and_capture(&api, id, &FIVE[..4]).await;
    client
        .goto(&format!("{base}/wizard/{id}/capture"))
        .await
        .unwrap();
    let status = text_of(&client, "target-status").await;
    assert!(status.starts_with("Target not reached:"), "{status}");
    scroll_to(&client, "expected-now").await;
    screenshot(&client, "target-advice-capture").await;

    // The close five's corners touched, on the table the wide layouts span: the advice is a
    // marker the layout does not have, at the far corner; the form adds it (prefilled, as the
    // operator would correct it) and the screen goes to it.
    let advice = text_of(&client, "advice").await;
    assert!(
        advice.contains("Target 0.200 mm not reached yet"),
        "{advice}"
    );
    assert!(
        advice.contains("Add a marker near (600, 400) mm"),
        "{advice}"
    );
    scroll_to(&client, "advice").await;
    screenshot(&client, "add-marker-capture").await;
    tap(&client, "add-marker").await;
    let current = find(&client, "current-marker")
        .await
        .attr("data-marker")
        .await
        .unwrap();
    assert_eq!(current.as_deref(), Some("A1"));
    find(&client, "row-A1").await;
    screenshot(&client, "add-marker-added").await;

    // The wide five over the table it spans, with a target nothing reaches: the advice names
    // the touch that helps most; its button goes to that marker.
    let discarded = api
        .post(&format!("/api/v1/sessions/{id}/discard"), json!({}))
        .await;
    assert_eq!(discarded.status, StatusCode::OK, "{}", discarded.json);
    set_target(&api, 0.01).await;
    let (id, _) = create_session(&api, "sim-1", "iso5-wide", "wide-advice").await;
    guide_and_capture(&api, id, &FIVE[..4]).await;
    client
        .goto(&format!("{base}/wizard/{id}/capture"))
        .await
        .unwrap();
    let advice = text_of(&client, "advice").await;
    assert!(
        advice.contains("lowers the expected RP over the table most"),
        "{advice}"
    );
    scroll_to(&client, "advice").await;
    screenshot(&client, "touch-advice-capture").await;
    let marker = find(&client, "advice-marker").await.text().await.unwrap();
    tap(&client, "advice-marker").await;
    let current = find(&client, "current-marker")
        .await
        .attr("data-marker")
        .await
        .unwrap()
        .unwrap();
    assert_eq!(format!("Go to {current}"), marker);
    server.stop().await.unwrap();
}
