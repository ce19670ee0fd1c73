//! A four-landmark calibration on the simulator with its wrist camera, by taps in headless
//! Chromium at tablet size (800 × 1280): place, guide the camera above the first landmark,
//! capture; the robot then brings the camera above each next landmark by itself, so the
//! operator only captures; the same result screen; accept. Screenshots of every step under
//! `target/tmp/screenshots/landmarks-*.png`. Skipped without Chromium unless `CI` (or
//! `UFRAME_REQUIRE_BROWSER`) is set, as `browser_wizard` is.

use std::time::Duration;

use fantoccini::Locator;

use crate::browser_wizard::{
    choose, find, open_browser, screenshot, sign_in, start_driver, tap, text_of, wait_until_still,
};
use crate::common;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn four_landmark_calibration_by_taps_at_tablet_size() {
    let Some(driver) = start_driver().await else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let client = open_browser(&driver, 800, 1280).await;

    client.goto(&format!("{base}/")).await.unwrap();
    sign_in(&client).await;
    tap(&client, "new-calibration").await;
    choose(&client, "layout-landmarks4").await;
    screenshot(&client, "landmarks-1-start").await;
    tap(&client, "start").await;

    assert!(
        text_of(&client, "landmark-placement")
            .await
            .contains("printed landmark")
    );
    screenshot(&client, "landmarks-2-placement").await;
    tap(&client, "confirm-placement").await;

    let mut taps_beyond_guide = 0;
    for (i, landmark) in ["L1", "L2", "L3", "L4"].iter().enumerate() {
        let current = client
            .wait()
            .at_most(Duration::from_secs(10))
            .for_element(Locator::Css("[data-testid='current-marker']"))
            .await
            .unwrap();
        assert_eq!(
            current.attr("data-marker").await.unwrap().as_deref(),
            Some(*landmark)
        );
        if i == 0 {
            // Nothing places the first landmark yet: the operator guides the camera there.
            find(&client, "guide-by-hand").await;
            screenshot(&client, "landmarks-3-first").await;
            tap(&client, "camera-guide").await;
        } else {
            // The robot brought the camera above this one by itself after the last capture.
            find(&client, "robot-places").await;
            let seen = text_of(&client, "last-seen").await;
            assert!(seen.contains("mm from the landmark"), "{seen}");
            assert_eq!(text_of(&client, "seen-id").await, ["L1", "L2", "L3"][i - 1]);
        }
        wait_until_still(&client).await;
        if i == 1 {
            screenshot(&client, "landmarks-4-seen").await;
        }
        tap(&client, "capture").await;
        taps_beyond_guide += 1;
    }
    // The last capture computes the frame: the same result screen as touched markers.
    let verdict = client
        .wait()
        .at_most(Duration::from_secs(10))
        .for_element(Locator::Css("[data-testid='verdict']"))
        .await
        .unwrap();
    let level = verdict
        .attr("data-level")
        .await
        .unwrap()
        .unwrap_or_default();
    assert!(text_of(&client, "rms").await.ends_with("mm"));
    let tilt = text_of(&client, "tilt-L3").await;
    assert!(tilt.parse::<f64>().is_ok(), "{tilt}");
    screenshot(&client, "landmarks-5-result").await;
    if level == "red" {
        find(&client, "reason")
            .await
            .send_keys("the browser walk accepts whatever the simulator gives")
            .await
            .unwrap();
        tap(&client, "accept-red").await;
    } else {
        tap(&client, "accept").await;
    }
    assert_eq!(text_of(&client, "frame-version").await, "1");
    screenshot(&client, "landmarks-6-accepted").await;
    println!("four landmarks: {taps_beyond_guide} captures, one camera guide, verdict {level}");

    // Re-taught: the accepted frame places L1 too, so no landmark is guided to by hand.
    tap(&client, "new-calibration").await;
    choose(&client, "layout-landmarks4").await;
    tap(&client, "start").await;
    tap(&client, "confirm-placement").await;
    for landmark in ["L1", "L2", "L3", "L4"] {
        let current = find(&client, "current-marker").await;
        assert_eq!(
            current.attr("data-marker").await.unwrap().as_deref(),
            Some(landmark)
        );
        find(&client, "robot-places").await;
        wait_until_still(&client).await;
        if landmark == "L1" {
            screenshot(&client, "landmarks-7-reteach-first").await;
        }
        tap(&client, "capture").await;
    }
    find(&client, "verdict").await;
    println!("re-taught by four captures alone");
    client.close().await.unwrap();
    server.stop().await.unwrap();
}
