//! The expected error before the first capture as the operator sees it at tablet size
//! (800 × 1280): the heat maps on the Start screen and the session's on the placement screen,
//! legible (the smallest label on screen) and within the screen's width, with screenshots
//! `heat-map-start.png` and `heat-map-placement.png` under `target/tmp/screenshots/`.
//! Skipped (or failed under `CI`) without Chromium, as `browser_wizard`.

use fantoccini::Client;

use crate::browser_wizard::{find, open_browser, screenshot, sign_in, start_driver, tap};
use crate::common;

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
