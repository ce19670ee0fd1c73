//! Verification runs through the real server (issue 6): reference and frame-fixed runs on the
//! simulator, cancel and resume, a restart mid-run, a robot without a probe, CSRF.

use std::sync::Arc;
use std::time::Duration;

use crate::common::{self, Browser, FIVE, FakeRobot, Page, signed_in, start_on_simulator_at};
use reqwest::StatusCode;

/// Calibrates and accepts a five-point frame through the wizard; returns the session id and
/// the frame version id from the done screen's "Verify this frame" link.
async fn accept_five_point_frame(browser: &Browser) -> (i64, i64) {
    let id = browser.start_session("iso5-close", "table-A").await;
    browser.action(id, "placement").await;
    for marker in FIVE {
        let page = browser.guide_and_capture(id, marker, marker).await;
        assert_eq!(page.status, StatusCode::OK, "{}", page.html);
    }
    let result = browser.action(id, "finish").await;
    assert_eq!(result.status, StatusCode::OK, "{}", result.html);
    let done = browser.action(id, "accept").await;
    let frame = between(&done.html, "href=\"/frames/", "/verify\"")
        .parse()
        .expect("the done screen links to the frame's verification page");
    (id, frame)
}

fn between<'a>(html: &'a str, start: &str, end: &str) -> &'a str {
    let from = html
        .find(start)
        .unwrap_or_else(|| panic!("no {start:?} in\n{html}"))
        + start.len();
    let to = html[from..].find(end).expect("closing text") + from;
    &html[from..to]
}

/// The text of the element with `data-testid="{id}"`.
fn testid<'a>(html: &'a str, id: &str) -> &'a str {
    let from = between(html, &format!("data-testid=\"{id}\""), "<");
    from.split_once('>').map_or(from, |(_, text)| text).trim()
}

fn mm_of(text: &str) -> f64 {
    text.trim_end_matches(" mm")
        .parse()
        .expect("a number of mm")
}

fn run_id(page: &Page) -> i64 {
    page.url
        .rsplit('/')
        .next()
        .and_then(|id| id.parse().ok())
        .unwrap_or_else(|| panic!("not a run page: {}", page.url))
}

fn state_of(html: &str) -> String {
    between(html, "data-state=\"", "\"").to_owned()
}

/// Polls the run page until the run has stopped (completed, cancelled, interrupted).
async fn until_stopped(browser: &Browser, id: i64) -> Page {
    for _ in 0..600 {
        let page = browser.get(&format!("/verifications/{id}")).await;
        assert_eq!(page.status, StatusCode::OK, "{}", page.html);
        if !matches!(state_of(&page.html).as_str(), "running" | "paused") {
            return page;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    panic!("run {id} did not stop");
}

async fn start_reference(browser: &Browser, cycles: &str) -> i64 {
    let page = browser.get("/robots/sim-1/reference").await;
    let csrf = common::field(&page.html, "csrf");
    let started = browser
        .post(
            "/robots/sim-1/reference",
            &[("csrf", &csrf), ("cycles", cycles)],
        )
        .await;
    assert_eq!(started.status, StatusCode::OK, "{}", started.html);
    run_id(&started)
}

async fn start_frame_fixed(browser: &Browser, frame: i64, cycles: &str) -> i64 {
    start_verification(browser, frame, "frame_fixed", cycles).await
}

async fn start_verification(browser: &Browser, frame: i64, mode: &str, cycles: &str) -> i64 {
    let csrf = browser.csrf().await;
    let started = browser
        .post(
            &format!("/frames/{frame}/verify"),
            &[("csrf", &csrf), ("mode", mode), ("cycles", cycles)],
        )
        .await;
    assert_eq!(started.status, StatusCode::OK, "{}", started.html);
    run_id(&started)
}

/// Filled box rectangles (q1 to q3) per series colour; legend swatches are opaque and the
/// legend's background is white.
fn boxes_per_colour(svg: &str) -> std::collections::BTreeMap<String, usize> {
    let doc = roxmltree::Document::parse(svg).expect("the box plot parses as SVG");
    let mut counts = std::collections::BTreeMap::new();
    for n in doc
        .descendants()
        .filter(|n| n.has_tag_name("rect") && n.attribute("opacity").is_some_and(|o| o != "1"))
        .filter(|n| n.attribute("fill") != Some("#FFFFFF"))
    {
        *counts
            .entry(n.attribute("fill").unwrap_or_default().to_owned())
            .or_default() += 1;
    }
    counts
}

#[tokio::test]
async fn a_reference_run_measures_the_simulators_repeatability_and_keeps_its_date() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = start_on_simulator_at(&common::db_path(&dir), 0.0).await;
    let browser = signed_in(&base).await;
    accept_five_point_frame(&browser).await;

    let before = browser.get("/robots/sim-1/reference").await;
    assert!(
        before
            .html
            .contains("no reference run yet; using the configured 0.08 mm"),
        "{}",
        before.html
    );
    let id = start_reference(&browser, "30").await;
    let done = until_stopped(&browser, id).await;
    assert_eq!(state_of(&done.html), "completed", "{}", done.html);
    let rp_all = mm_of(testid(&done.html, "rp-all"));
    println!("reference RP_all over the wizard's iso5-close layout: {rp_all:.3} mm");
    // The simulator's σ grows with the distance from its sweet spot; over this layout the
    // 1-D RP of |N(0, σ)| (≈ 2.6 σ) comes to about a tenth of a millimetre or two.
    assert!((0.04..=0.30).contains(&rp_all), "RP_all {rp_all} mm");
    assert_eq!(testid(&done.html, "cycles-done"), "30");
    let today = chrono::Utc::now().format("%Y-%m-%d").to_string();
    assert_eq!(testid(&done.html, "run-date"), today);

    let after = browser.get("/robots/sim-1/reference").await;
    assert_eq!(testid(&after.html, "reference-date"), today);
    assert_eq!(mm_of(testid(&after.html, "reference-rp")), rp_all);

    // From now on the wizard's verdict compares with the measured reference, and says so.
    let next = browser.start_session("iso5-close", "table-B").await;
    browser.action(next, "placement").await;
    for marker in FIVE {
        browser.guide_and_capture(next, marker, marker).await;
    }
    let result = browser.action(next, "finish").await;
    assert_eq!(mm_of(testid(&result.html, "reference-rp")), rp_all);
    let source = testid(&result.html, "reference-source");
    assert_eq!(
        source,
        format!("(measured by reference run #{id} on {today})")
    );
    server.stop().await.unwrap();
}

#[tokio::test]
async fn a_frame_fixed_verification_shows_its_figures_next_to_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = start_on_simulator_at(&common::db_path(&dir), 0.0).await;
    let browser = signed_in(&base).await;
    let (session, frame) = accept_five_point_frame(&browser).await;

    let offered = browser.get(&format!("/frames/{frame}/verify")).await;
    assert!(
        offered.html.contains("data-testid=\"mode-reteach\""),
        "the simulator can re-teach"
    );
    assert!(offered.html.contains("using the configured 0.08 mm"));
    let reference = start_reference(&browser, "5").await;
    let reference_rp = mm_of(testid(
        &until_stopped(&browser, reference).await.html,
        "rp-all",
    ));

    let id = start_frame_fixed(&browser, frame, "5").await;
    let page = until_stopped(&browser, id).await;
    assert_eq!(state_of(&page.html), "completed", "{}", page.html);
    for pose in FIVE {
        assert!(mm_of(testid(&page.html, &format!("rp-{pose}"))) > 0.0);
    }
    let rp_all = mm_of(testid(&page.html, "rp-all"));
    let ratio: f64 = testid(&page.html, "ratio").parse().unwrap();
    println!("frame fixed RP_all {rp_all:.3} mm, reference {reference_rp:.3} mm, ratio {ratio:.2}");
    // Both figures are shown to 0.01 mm, so their quotient agrees to a few hundredths.
    let shown = rp_all / reference_rp;
    assert!(
        (ratio - shown).abs() <= 0.06 * shown,
        "{ratio} against {shown}"
    );
    // The frame fixed commands the same robot points every cycle as the reference does.
    assert!((0.3..3.0).contains(&ratio), "ratio {ratio}");
    assert!(testid(&page.html, "reference-used").contains(&format!("reference run #{reference}")));
    assert!(page.html.contains("data-testid=\"run-verdict\""));

    let svg = between(&page.html, "data-testid=\"box-plot\">", "</div>");
    let boxes = boxes_per_colour(svg);
    assert_eq!(boxes.len(), 2, "reference and this frame: {boxes:?}");
    assert!(boxes.values().all(|n| *n == FIVE.len()), "{boxes:?}");

    // The session's done screen shows the verification, from verification_results.
    let done = browser.get(&format!("/wizard/{session}/done")).await;
    assert!(
        testid(&done.html, "latest-verification").contains("RP_all"),
        "{}",
        done.html
    );
    assert!(done.html.contains(&format!("/verifications/{id}")));
    // And so does the frame's page.
    let frame_page = browser.get(&format!("/frames/{frame}")).await;
    assert_eq!(frame_page.status, StatusCode::OK, "{}", frame_page.html);
    assert!(
        frame_page.html.contains("data-testid=\"verified\""),
        "{}",
        frame_page.html
    );
    assert!(frame_page.html.contains(&format!("/verifications/{id}")));

    // A hold-out check on a marker the fit has not seen, guided by the simulator.
    let csrf = browser.csrf().await;
    let checked = browser
        .post(
            &format!("/frames/{frame}/holdout"),
            &[
                ("csrf", &csrf),
                ("marker", "H1"),
                ("x", "50"),
                ("y", "40"),
                ("z", "0"),
                ("guide", "on"),
            ],
        )
        .await;
    assert_eq!(checked.status, StatusCode::OK, "{}", checked.html);
    let error = mm_of(testid(&checked.html, "holdout-error"));
    println!("hold-out target error {error:.3} mm");
    assert!(error < 0.5, "hold-out error {error} mm");
    let refused = browser
        .post(
            &format!("/frames/{frame}/holdout"),
            &[("csrf", &csrf), ("marker", "P5"), ("x", "100"), ("y", "75")],
        )
        .await;
    assert_eq!(
        refused.status,
        StatusCode::UNPROCESSABLE_ENTITY,
        "{}",
        refused.html
    );
    assert!(refused.html.contains("used in the fit"));
    server.stop().await.unwrap();
}

#[tokio::test]
async fn a_cancelled_run_keeps_its_samples_and_resumes_to_exactly_cycles_times_poses() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = start_on_simulator_at(&common::db_path(&dir), 0.02).await;
    let browser = signed_in(&base).await;
    let (_, frame) = accept_five_point_frame(&browser).await;
    let id = start_frame_fixed(&browser, frame, "5").await;

    // Pause and cancel are form posts with the session's CSRF token; without it, refused.
    for action in ["pause", "cancel"] {
        let forged = browser
            .post(
                &format!("/verifications/{id}/{action}"),
                &[("csrf", "forged")],
            )
            .await;
        assert_eq!(forged.status, StatusCode::FORBIDDEN, "{}", forged.html);
        assert!(
            forged
                .html
                .contains("its security token does not match your session"),
            "{}",
            forged.html
        );
    }
    let csrf = browser.csrf().await;
    let paused = browser
        .post(&format!("/verifications/{id}/pause"), &[("csrf", &csrf)])
        .await;
    assert_eq!(paused.status, StatusCode::OK, "{}", paused.html);
    assert_eq!(state_of(&paused.html), "paused", "{}", paused.html);
    let cancelled = browser
        .post(&format!("/verifications/{id}/cancel"), &[("csrf", &csrf)])
        .await;
    assert_eq!(state_of(&cancelled.html), "cancelled", "{}", cancelled.html);
    let kept: usize = between(&cancelled.html, "data-testid=\"stopped\">", " of ")
        .parse()
        .unwrap();
    assert!(kept < 25, "{kept} samples kept: the cancel came mid-run");

    let resumed = browser
        .post(&format!("/verifications/{id}/resume"), &[("csrf", &csrf)])
        .await;
    assert_eq!(resumed.status, StatusCode::OK, "{}", resumed.html);
    let done = until_stopped(&browser, id).await;
    assert_eq!(state_of(&done.html), "completed", "{}", done.html);
    assert_eq!(testid(&done.html, "samples"), "25 of 25");
    for pose in FIVE {
        assert!(
            done.html
                .contains(&format!("data-testid=\"pose-{pose}\"><td>{pose}</td>")),
            "{}",
            done.html
        );
    }
    server.stop().await.unwrap();
}

/// Starts a five-cycle run of `mode` on a fresh five-point frame, restarts the server in the
/// middle of it, and checks that the run is interrupted and resumes to all 25 samples.
async fn interrupted_by_a_restart_then_resumed(mode: &str) {
    let dir = tempfile::tempdir().unwrap();
    let db = common::db_path(&dir);
    let (server, base) = start_on_simulator_at(&db, 0.02).await;
    let browser = signed_in(&base).await;
    let (_, frame) = accept_five_point_frame(&browser).await;
    let id = start_verification(&browser, frame, mode, "5").await;
    server.stop().await.unwrap();

    let (server, base) = start_on_simulator_at(&db, 0.0).await;
    let browser = signed_in(&base).await;
    let page = browser.get(&format!("/verifications/{id}")).await;
    assert_eq!(state_of(&page.html), "interrupted", "{}", page.html);
    let csrf = browser.csrf().await;
    browser
        .post(&format!("/verifications/{id}/resume"), &[("csrf", &csrf)])
        .await;
    let done = until_stopped(&browser, id).await;
    assert_eq!(state_of(&done.html), "completed", "{}", done.html);
    assert_eq!(testid(&done.html, "samples"), "25 of 25");
    server.stop().await.unwrap();
}

/// Re-teach per cycle guides to every marker each cycle, so it finds them after a restart.
#[tokio::test]
async fn a_restart_mid_run_marks_it_interrupted_and_it_resumes() {
    interrupted_by_a_restart_then_resumed("reteach").await;
}

/// A frame-fixed run goes to M · u without guiding: after a restart it resumes on the markers
/// the simulated table kept (before, the resumed run read the bare table and stopped).
#[tokio::test]
async fn a_frame_fixed_run_interrupted_by_a_restart_resumes_on_the_kept_markers() {
    interrupted_by_a_restart_then_resumed("frame_fixed").await;
}

#[tokio::test]
async fn a_robot_without_a_probe_gets_a_clear_message_instead_of_a_run() {
    let dir = tempfile::tempdir().unwrap();
    let server = common::start(&common::db_path(&dir), Arc::new(FakeRobot::new())).await;
    let browser = signed_in(&server.base).await;
    let (_, frame) = accept_five_point_frame(&browser).await;

    let page = browser.get(&format!("/frames/{frame}/verify")).await;
    assert_eq!(page.status, StatusCode::OK, "{}", page.html);
    assert!(
        testid(&page.html, "cannot-verify").contains("no proximity probe"),
        "{}",
        page.html
    );
    assert!(!page.html.contains("data-testid=\"start-verification\""));
    let csrf = browser.csrf().await;
    let refused = browser
        .post(
            &format!("/frames/{frame}/verify"),
            &[("csrf", &csrf), ("mode", "frame_fixed"), ("cycles", "5")],
        )
        .await;
    // What the robot cannot do is a 422 with the API's code.
    assert_eq!(
        refused.status,
        StatusCode::UNPROCESSABLE_ENTITY,
        "{}",
        refused.html
    );
    assert!(
        refused.html.contains("code: robot_unable"),
        "{}",
        refused.html
    );
    assert!(
        refused.html.contains("no proximity probe"),
        "{}",
        refused.html
    );
    let reference = browser.get("/robots/sim-1/reference").await;
    assert!(
        reference.html.contains("data-testid=\"cannot-verify\""),
        "{}",
        reference.html
    );
    server.server.stop().await.unwrap();
}
