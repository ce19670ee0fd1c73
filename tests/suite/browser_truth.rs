//! "No silent mistakes" as a tablet shows it, in headless Chromium at 800 × 1280 and
//! 1280 × 800: two windows on one session (the stale one is told what changed), browser Back
//! (the page is fetched again, the live panel runs), a capture at another marker's place, a
//! capture far from the marker's prediction, a decimal comma and a refused entry that keeps
//! what was typed, and a robot busy with a verification run. Screenshots of each under
//! `target/tmp/screenshots/truth-*.png`. Skips or fails without Chromium as the wizard walk
//! does.

use std::time::Duration;

use crate::browser_wizard::{
    Driver, find, open_browser, screenshot, start_driver, tap, text_of, wait_until_still,
};
use crate::common::api::{Api, accept_guided, create_token};
use crate::common::{self, signed_in};
use fantoccini::{Client, Locator};
use serde_json::json;

const SIZES: [(u32, u32); 2] = [(800, 1280), (1280, 800)];

async fn sign_in(driver: &Driver, base: &str) -> Client {
    let client = open_browser(driver, SIZES[0].0, SIZES[0].1).await;
    client.goto(&format!("{base}/login")).await.unwrap();
    find(&client, "login-name")
        .await
        .send_keys("admin")
        .await
        .unwrap();
    find(&client, "login-secret")
        .await
        .send_keys(common::ADMIN_PASSWORD)
        .await
        .unwrap();
    tap(&client, "login-submit").await;
    client
}

/// At both tablet sizes: the element is in view when the page is at its top, and a
/// screenshot is taken.
async fn in_view_at_both_sizes(client: &Client, testid: &str, name: &str) {
    for (width, height) in SIZES {
        client.set_window_size(width, height).await.unwrap();
        let shown = client
            .execute(
                "window.scrollTo(0, 0);
                 const e = document.querySelector(`[data-testid='${arguments[0]}']`);
                 if (!e) { return 'missing'; }
                 const r = e.getBoundingClientRect();
                 return r.top >= 0 && r.bottom <= window.innerHeight && r.height > 0;",
                vec![json!(testid)],
            )
            .await
            .unwrap();
        assert_eq!(
            shown,
            json!(true),
            "{testid} not in view at {width} × {height}"
        );
        screenshot(client, &format!("truth-{name}-{width}x{height}")).await;
    }
    client
        .set_window_size(SIZES[0].0, SIZES[0].1)
        .await
        .unwrap();
}

async fn count(client: &Client) -> String {
    text_of(client, "capture-count").await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_tablet_tells_the_truth_at_both_sizes() {
    let Some(driver) = start_driver().await else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let db = common::db_path(&dir);
    let (server, base) = common::start_on_simulator(&db).await;
    let admin = signed_in(&base).await;
    let api = Api::new(&base, Some(&create_token(&admin, "mes", "write").await));
    // Version 1 of table-A predicts every marker of the next session from the start.
    accept_guided(&api, "iso5-close", "table-A").await;

    let first = sign_in(&driver, &base).await;
    tap(&first, "new-calibration").await;
    tap(&first, "start").await;
    tap(&first, "confirm-placement").await;
    let capture_url = first.current_url().await.unwrap();
    assert_eq!(count(&first).await, "0 of 5");
    assert!(text_of(&first, "predicted").await.contains("mm"));
    assert!(
        first
            .source()
            .await
            .unwrap()
            .contains("version 1 of this frame")
    );

    // 4: the tip on P2 while the screen asks for P1: asked before it is stored.
    tap(&first, "guide").await; // onto P1
    wait_until_still(&first).await;
    let second = sign_in(&driver, &base).await;
    second.goto(capture_url.as_str()).await.unwrap();
    assert_eq!(count(&second).await, "0 of 5");
    api_guide(&api, &capture_url, "P2").await;
    wait_until_still(&first).await;
    tap(&first, "capture").await;
    let asked = text_of(&first, "action-error").await;
    assert!(asked.contains("P1 was not stored"), "{asked}");
    assert_eq!(count(&first).await, "0 of 5");
    in_view_at_both_sizes(&first, "capture-anyway", "far-from-prediction").await;

    // Back on P1 and captured; the second window still shows "0 of 5".
    api_guide(&api, &capture_url, "P1").await;
    wait_until_still(&first).await;
    tap(&first, "capture").await;
    assert_eq!(count(&first).await, "1 of 5");

    // 3: the second window taps Capture P1 on its old screen: refused, told what changed, on
    // the screen as it is now.
    tap(&second, "capture").await;
    let notice = text_of(&second, "stale-notice").await;
    assert!(
        notice.contains("P1 was captured on another screen by admin"),
        "{notice}"
    );
    assert_eq!(count(&second).await, "1 of 5");
    in_view_at_both_sizes(&second, "stale-notice", "stale-screen").await;

    // 4: the robot rests on P1 and the screen asks for P2 (the re-teach's own approach took
    // it on towards P2: the tip is put back on P1).
    api_guide(&api, &capture_url, "P1").await;
    wait_until_still(&first).await;
    tap(&first, "capture").await;
    let refused = text_of(&first, "action-error").await;
    assert!(
        refused.contains("You have not moved to P2 yet"),
        "{refused}"
    );
    in_view_at_both_sizes(&first, "action-error", "not-moved").await;

    // 9: a decimal comma is a decimal point; a refused entry keeps what was typed.
    first.goto(capture_url.as_str()).await.unwrap();
    manual_entry(&first, ["1,2.5", "17", "-3,25"]).await;
    let refused = text_of(&first, "action-error").await;
    assert!(refused.contains("type it like 499.4"), "{refused}");
    for (field, typed) in [
        ("manual-x", "1,2.5"),
        ("manual-y", "17"),
        ("manual-z", "-3,25"),
    ] {
        let value = find(&first, field).await.prop("value").await.unwrap();
        assert_eq!(value.as_deref(), Some(typed), "{field} kept");
    }
    in_view_at_both_sizes(&first, "action-error", "typed-refused").await;
    first
        .execute(
            "document.querySelector(\"[data-testid='manual-submit']\").scrollIntoView();",
            vec![],
        )
        .await
        .unwrap();
    screenshot(&first, "truth-typed-kept").await;
    let p2 = api_guide(&api, &capture_url, "P2").await;
    let typed = p2.map(|v| format!("{v:.1}").replace('.', ","));
    first.goto(capture_url.as_str()).await.unwrap();
    manual_entry(&first, [&typed[0], &typed[1], &typed[2]]).await;
    assert_eq!(count(&first).await, "2 of 5");

    // 3: browser Back after the capture: the page is fetched again (no-store), not the old
    // copy, and its live panel runs.
    first.back().await.unwrap();
    tokio::time::sleep(Duration::from_millis(300)).await;
    first
        .wait()
        .at_most(Duration::from_secs(10))
        .for_element(Locator::Css("[data-testid='capture-count']"))
        .await
        .unwrap();
    assert_eq!(count(&first).await, "2 of 5", "Back showed an old screen");
    wait_until_still(&first).await;

    // 9: a verification run beside the session (from before one robot, one job) is named.
    let store = uframe::store::Store::open(&db).await.unwrap();
    let run = common::live_run_beside(&store).await;
    first.refresh().await.unwrap();
    let busy = text_of(&first, "robot-busy").await;
    assert!(
        busy.contains(&format!(
            "busy with verification run #{run}, started by admin"
        )),
        "{busy}"
    );
    let motion = text_of(&first, "motion").await;
    assert!(motion.contains("Busy: verification run"), "{motion}");
    in_view_at_both_sizes(&first, "robot-busy", "robot-busy").await;

    first.close().await.unwrap();
    second.close().await.unwrap();
    server.stop().await.unwrap();
}

/// The session id in a capture screen's URL.
fn session_of(capture_url: &url::Url) -> i64 {
    capture_url
        .path()
        .trim_start_matches("/wizard/")
        .trim_end_matches("/capture")
        .parse()
        .unwrap()
}

/// The simulator's guide, as the other operator's hand would move the robot; where the tip
/// is then, mm.
async fn api_guide(api: &Api, capture_url: &url::Url, marker: &str) -> [f64; 3] {
    let id = session_of(capture_url);
    let guided = api
        .post(
            &format!("/api/v1/sessions/{id}/sim/guide"),
            json!({"marker": marker}),
        )
        .await;
    assert!(guided.status.is_success(), "{}", guided.json);
    let tcp = guided.json["tcp_mm"].as_array().unwrap();
    [0, 1, 2].map(|k| tcp[k].as_f64().unwrap())
}

async fn manual_entry(client: &Client, values: [&str; 3]) {
    first_open_manual(client).await;
    for (field, value) in ["manual-x", "manual-y", "manual-z"].iter().zip(values) {
        let input = find(client, field).await;
        input.clear().await.unwrap();
        input.send_keys(value).await.unwrap();
    }
    tap(client, "manual-submit").await;
}

/// Opens the "Enter the robot position by hand" section unless it is open already.
async fn first_open_manual(client: &Client) {
    client
        .execute(
            "document.querySelector('details.manual').open = true;",
            vec![],
        )
        .await
        .unwrap();
}
