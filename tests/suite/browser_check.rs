//! Operator time on the simulator at time_scale 1, by taps in headless Chromium at 800 × 1280:
//! a full five-point calibration, a frame check in one touch, a bump, the failed check and the
//! re-teach it offers. Taps beyond guiding are counted and printed with each path's time (the
//! guide is the simulator's stand-in for the operator's hand guiding; in the re-teach the robot
//! approaches each marker by itself and the guide is only the final touch).

use std::time::{Duration, Instant};

use fantoccini::{Client, Locator};

use crate::browser_wizard::{
    assert_no_csp_violation, find, open_browser, screenshot, sign_in, start_driver, tap, text_of,
    wait_until_still,
};
use crate::common::{self, FIVE};

/// Taps the operator makes, apart from the guides that stand in for hand guiding.
#[derive(Default)]
struct Taps {
    taps: usize,
    guides: usize,
}

impl Taps {
    async fn tap(&mut self, client: &Client, testid: &str) {
        tap(client, testid).await;
        self.taps += 1;
    }

    async fn guide(&mut self, client: &Client, testid: &str) {
        tap(client, testid).await;
        self.guides += 1;
    }
}

/// Captures every marker of the capture screen in order: guide (hand guiding), capture. The
/// last capture computes the frame.
async fn capture_all(client: &Client, taps: &mut Taps) {
    for (i, _) in FIVE.iter().enumerate() {
        taps.guide(client, "guide").await;
        wait_until_still(client).await;
        taps.tap(client, "capture").await;
        if i + 1 < FIVE.len() {
            assert_eq!(
                text_of(client, "capture-count").await,
                format!("{} of 5", i + 1)
            );
        }
    }
}

/// Accepts the result (a red one as the admin, with a reason).
async fn accept(client: &Client, taps: &mut Taps) {
    let level = find(client, "verdict")
        .await
        .attr("data-level")
        .await
        .unwrap()
        .unwrap_or_default();
    if level == "red" {
        find(client, "reason")
            .await
            .send_keys("the browser walk accepts whatever the simulator gives")
            .await
            .unwrap();
        taps.tap(client, "accept-red").await;
    } else {
        taps.tap(client, "accept").await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_check_and_a_reteach_by_taps_at_tablet_size() {
    let Some(driver) = start_driver().await else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator_at(&common::db_path(&dir), 1.0).await;
    let client = open_browser(&driver, 800, 1280).await;
    client.goto(&format!("{base}/")).await.unwrap();
    sign_in(&client).await;

    // A full calibration, the baseline.
    let started = Instant::now();
    let mut full = Taps::default();
    full.tap(&client, "new-calibration").await;
    full.tap(&client, "start").await;
    full.tap(&client, "confirm-placement").await;
    capture_all(&client, &mut full).await;
    accept(&client, &mut full).await;
    let full_s = started.elapsed().as_secs_f64();
    let verify = find(&client, "verify-frame")
        .await
        .attr("href")
        .await
        .unwrap();
    let frame = verify
        .unwrap_or_default()
        .replace("/verify", "")
        .replace("/frames/", "");
    println!(
        "full calibration (5 points): {} taps beyond {} guides, {full_s:.1} s",
        full.taps, full.guides
    );
    // Start, placement, five captures (the last computes), accept.
    assert!(full.taps <= 9, "{} taps", full.taps);

    // A check in one touch, from the home screen.
    client.goto(&format!("{base}/")).await.unwrap();
    let started = Instant::now();
    let mut check = Taps::default();
    check.tap(&client, "check-frame").await;
    check.tap(&client, &format!("check-frame-{frame}")).await;
    screenshot(&client, "check-screen").await;
    check.guide(&client, "guide-P5").await;
    check.tap(&client, "check-P5").await;
    let check_s = started.elapsed().as_secs_f64();
    let verdict = find(&client, "check-verdict").await;
    assert_eq!(
        verdict.attr("data-passed").await.unwrap().as_deref(),
        Some("true"),
        "{}",
        verdict.text().await.unwrap()
    );
    screenshot(&client, "check-pass").await;
    println!(
        "check (untouched frame, pass, {}): {} taps beyond {} guide, {check_s:.1} s",
        text_of(&client, "deviation").await,
        check.taps,
        check.guides
    );
    assert!(check.taps <= 3, "{} taps", check.taps);
    // One guide (4 s on the simulator) and one capture burst (0.2 s), plus page loads.
    assert!(check_s < 4.2 + 3.0, "{check_s:.1} s");

    // A supervisor bumps the simulated table 2 mm along user +X.
    client.goto(&format!("{base}/robots/sim-1")).await.unwrap();
    let dx = find(&client, "bump-dx").await;
    dx.clear().await.unwrap();
    dx.send_keys("2").await.unwrap();
    tap(&client, "bump").await;
    client
        .wait()
        .at_most(Duration::from_secs(10))
        .for_element(Locator::Css("[data-testid='bumps']"))
        .await
        .unwrap();
    screenshot(&client, "bumped").await;

    // The check fails, says which way, and offers the re-teach at once.
    client.goto(&format!("{base}/")).await.unwrap();
    let started = Instant::now();
    let mut failed = Taps::default();
    failed.tap(&client, "check-frame").await;
    failed.tap(&client, &format!("check-frame-{frame}")).await;
    failed.guide(&client, "guide-P2").await;
    failed.tap(&client, "check-P2").await;
    let failed_s = started.elapsed().as_secs_f64();
    let verdict = find(&client, "check-verdict").await;
    assert_eq!(
        verdict.attr("data-passed").await.unwrap().as_deref(),
        Some("false")
    );
    let dx: f64 = text_of(&client, "deviation-dx").await.parse().unwrap();
    assert!((dx - 2.0).abs() < 0.3, "dx {dx}");
    find(&client, "calibration-due").await;
    screenshot(&client, "check-fail").await;
    println!(
        "check after a 2 mm bump (fail, dx {dx:+.2} mm): {} taps beyond {} guide, {failed_s:.1} s",
        failed.taps, failed.guides
    );

    let started = Instant::now();
    let mut reteach = Taps::default();
    // The check has just touched one of the layout's markers, so they are on the table: the
    // re-teach starts at the first capture.
    assert!(text_of(&client, "markers-in-place").await.contains("P2"));
    reteach.tap(&client, "reteach").await;
    // The old frame predicts every marker from the first capture on.
    assert!(text_of(&client, "predicted").await.contains("mm"));
    capture_all(&client, &mut reteach).await;
    accept(&client, &mut reteach).await;
    let reteach_s = started.elapsed().as_secs_f64();
    assert_eq!(text_of(&client, "frame-version").await, "2");
    // The robot approached each marker by itself; the guides are the final touches.
    println!(
        "re-teach (5 points, from the failed check, the robot approaching each marker): {} taps \
         beyond {} final touches, {reteach_s:.1} s",
        reteach.taps, reteach.guides
    );
    // The target: a five-point re-teach in at most 7 taps beyond the final touches.
    assert!(reteach.taps <= 7, "{} taps", reteach.taps);
    assert_no_csp_violation(&client, "the check and the re-teach").await;
    client.close().await.unwrap();
    server.stop().await.unwrap();
}
