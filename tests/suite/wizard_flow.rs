//! The whole wizard over HTTP against the real server and a fresh SQLite database.

use std::sync::Arc;

use crate::common::{self, Browser, FIVE, FakeRobot, field, signed_in, start};
use reqwest::StatusCode;

/// Runs a session from Start to the Result screen.
async fn calibrate(browser: &Browser, layout: &str, markers: &[&str]) -> (i64, String) {
    let id = browser.start_session(layout, "table-A").await;
    let capture = browser.action(id, "placement").await;
    assert!(capture.url.ends_with("/capture"), "{}", capture.url);
    for (i, marker) in markers.iter().enumerate() {
        let page = browser.guide_and_capture(id, marker, marker).await;
        assert_eq!(page.status, StatusCode::OK, "{}", page.html);
        if i + 1 == markers.len() {
            // The last capture computes the frame.
            assert!(page.url.ends_with("/result"), "{}", page.url);
            break;
        }
        assert!(
            page.html
                .contains(&format!("{} of {}", i + 1, markers.len())),
            "{}",
            page.html
        );
        assert!(
            !page.html.contains("distance-check-failed"),
            "{}",
            page.html
        );
        if i >= 2 && i + 1 < markers.len() {
            assert!(
                page.html.contains("data-testid=\"predicted\""),
                "prediction from 3 on"
            );
            assert!(page.html.contains("data-testid=\"move-near\""));
        }
    }
    // "Compute the frame" from a screen that still shows it (a second tablet) shows the result.
    let result = browser.action(id, "finish").await;
    assert_eq!(result.status, StatusCode::OK, "{}", result.html);
    assert!(result.url.ends_with("/result"), "{}", result.url);
    (id, result.html)
}

#[tokio::test]
async fn five_point_calibration_accepts_a_new_frame_version() {
    let dir = tempfile::tempdir().unwrap();
    let server = start(&common::db_path(&dir), Arc::new(FakeRobot::new())).await;
    let browser = signed_in(&server.base).await;

    let (id, result) = calibrate(&browser, "iso5-close", &FIVE).await;
    assert!(result.contains("data-level=\"green\""), "{result}");
    // The figures it is judged by, large and with their units.
    for figure in ["key-expected-error", "key-ratio", "key-rms"] {
        assert!(
            result.contains(&format!("data-testid=\"{figure}\"")),
            "{result}"
        );
    }
    assert!(
        result.contains("<span class=\"unit\">mm</span>"),
        "{result}"
    );
    assert!(result.contains("P<sub>robot</sub> = M · P<sub>user</sub>"));
    assert!(result.contains("UR format"));
    assert!(result.contains("data-testid=\"total-time\""));
    assert!(
        !result.contains("data-testid=\"moved\""),
        "no active frame yet"
    );
    let done = browser.action(id, "accept").await;
    assert!(
        done.html.contains("data-testid=\"frame-version\">1<"),
        "{}",
        done.html
    );
    assert!(
        done.html.contains("data-testid=\"key-expected-error\""),
        "{}",
        done.html
    );

    // A second calibration of the same frame is compared with the active one.
    let (second, result) = calibrate(&browser, "iso5-close", &FIVE).await;
    assert!(result.contains("data-testid=\"moved\""), "{result}");
    assert!(result.contains("version 1"));
    let done = browser.action(second, "accept").await;
    assert!(
        done.html.contains("data-testid=\"frame-version\">2<"),
        "{}",
        done.html
    );

    // An accepted session cannot be accepted again or take captures.
    let again = browser.action(id, "accept").await;
    assert_eq!(again.status, StatusCode::CONFLICT, "{}", again.html);
    server.server.stop().await.unwrap();
}

#[tokio::test]
async fn three_point_calibration_says_nothing_checks_the_frame() {
    let dir = tempfile::tempdir().unwrap();
    let server = start(&common::db_path(&dir), Arc::new(FakeRobot::new())).await;
    let browser = signed_in(&server.base).await;

    let (id, result) = calibrate(&browser, "three-point", &["P1", "P2", "P3"]).await;
    assert!(result.contains("data-level=\"amber\""), "{result}");
    assert!(result.contains("nothing checks this frame"));
    assert!(result.contains("three_point"));
    let done = browser.action(id, "accept").await;
    assert!(
        done.html.contains("data-testid=\"accepted\""),
        "{}",
        done.html
    );
    server.server.stop().await.unwrap();
}

#[tokio::test]
async fn a_session_resumes_after_reload_and_after_a_server_restart() {
    let dir = tempfile::tempdir().unwrap();
    let db = common::db_path(&dir);
    let robot = Arc::new(FakeRobot::new());
    let server = start(&db, robot.clone()).await;
    let browser = signed_in(&server.base).await;

    let id = browser.start_session("iso5-close", "table-B").await;
    browser.action(id, "placement").await;
    browser.guide_and_capture(id, "P1", "P1").await;
    browser.guide_and_capture(id, "P2", "P2").await;

    let reloaded = browser.get(&format!("/wizard/{id}")).await;
    assert!(reloaded.url.ends_with("/capture"), "{}", reloaded.url);
    assert!(reloaded.html.contains("2 of 5"), "{}", reloaded.html);
    assert!(
        reloaded.html.contains("data-marker=\"P3\""),
        "next marker is P3"
    );

    server.server.stop().await.unwrap();
    let server = start(&db, robot).await;
    let browser = Browser {
        base: server.base.clone(),
        ..browser
    };
    let home = browser.get("/").await;
    assert!(home.html.contains(&format!("resume-{id}")), "{}", home.html);
    let resumed = browser.get(&format!("/wizard/{id}")).await;
    assert!(resumed.url.ends_with("/capture"), "{}", resumed.url);
    assert!(resumed.html.contains("2 of 5"), "{}", resumed.html);
    for marker in ["P3", "P4", "P5"] {
        browser.guide_and_capture(id, marker, marker).await;
    }
    let result = browser.action(id, "finish").await;
    assert!(result.url.ends_with("/result"), "{}", result.html);
    server.server.stop().await.unwrap();
}

#[tokio::test]
async fn a_wrong_marker_is_named_at_capture_time() {
    let dir = tempfile::tempdir().unwrap();
    let server = start(&common::db_path(&dir), Arc::new(FakeRobot::new())).await;
    let browser = signed_in(&server.base).await;

    let id = browser.start_session("iso5-close", "table-A").await;
    browser.action(id, "placement").await;
    browser.guide_and_capture(id, "P1", "P1").await;
    browser.guide_and_capture(id, "P2", "P2").await;
    // The operator touches P5 (the centre) but captures it as P3.
    let page = browser.guide_and_capture(id, "P5", "P3").await;
    assert!(page.html.contains("distance-check-failed"), "{}", page.html);
    assert!(page.html.contains("P1–P3"), "{}", page.html);
    assert!(page.html.contains("P2–P3"), "{}", page.html);
    assert!(
        page.html.contains("data-testid=\"redo-P3\""),
        "P3 is the suspect"
    );

    // Redo P3 on the right marker: the check passes again.
    let page = browser.guide_and_capture(id, "P3", "P3").await;
    assert!(
        !page.html.contains("distance-check-failed"),
        "{}",
        page.html
    );
    server.server.stop().await.unwrap();
}

#[tokio::test]
async fn a_capture_is_refused_while_the_robot_moves() {
    let dir = tempfile::tempdir().unwrap();
    let robot = Arc::new(FakeRobot::new());
    let server = start(&common::db_path(&dir), robot.clone()).await;
    let browser = signed_in(&server.base).await;

    let id = browser.start_session("iso5-close", "table-A").await;
    browser.action(id, "placement").await;
    robot.set_moving(true);
    let page = browser.guide_and_capture(id, "P1", "P1").await;
    assert_eq!(page.status, StatusCode::CONFLICT, "{}", page.html);
    assert!(page.html.contains("is moving"), "{}", page.html);
    assert!(page.html.contains("0 of 5"), "nothing was stored");
    robot.set_moving(false);
    let page = browser.guide_and_capture(id, "P1", "P1").await;
    assert!(page.html.contains("1 of 5"), "{}", page.html);
    server.server.stop().await.unwrap();
}

#[tokio::test]
async fn bad_input_gets_a_clear_4xx_reason() {
    let dir = tempfile::tempdir().unwrap();
    let server = start(&common::db_path(&dir), Arc::new(FakeRobot::new())).await;
    let anonymous = Browser::new(&server.base);
    let page = anonymous.get("/wizard/new").await;
    assert!(
        page.url.ends_with("/login"),
        "not signed in goes to the login page"
    );
    let wrong = anonymous.login("admin", "wrong").await;
    assert_eq!(wrong.status, StatusCode::UNAUTHORIZED);

    let browser = signed_in(&server.base).await;
    let csrf = browser.csrf().await;
    let start_with = |robot: &'static str, layout: &'static str, frame: &'static str| {
        let csrf = csrf.clone();
        let browser = &browser;
        async move {
            browser
                .post(
                    "/wizard",
                    &[
                        ("csrf", csrf.as_str()),
                        ("robot", robot),
                        ("station", "station-1"),
                        ("frame_name", frame),
                        ("layout", layout),
                    ],
                )
                .await
        }
    };
    // Unknown names and invalid values are 422, as on the API.
    let page = start_with("robot-9", "iso5-close", "table-A").await;
    assert_eq!(page.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(page.html.contains("code: unknown_robot"), "{}", page.html);
    assert!(page.html.contains("no robot named"), "{}", page.html);
    assert!(page.html.contains("robot-9"), "{}", page.html);
    let page = start_with("sim-1", "nope", "table-A").await;
    assert_eq!(page.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(page.html.contains("code: unknown_layout"), "{}", page.html);
    assert!(page.html.contains("no layout named"), "{}", page.html);
    let page = start_with("sim-1", "iso5-close", "bad name <script>").await;
    assert_eq!(page.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(!page.html.contains("<script>"), "escaped");
    // A refused frame name brings back the Start screen: the rule, what was typed, the choices.
    assert!(
        page.html.contains("data-testid=\"start-refused\""),
        "{}",
        page.html
    );
    assert!(
        page.html.contains("no spaces, e.g. table-A"),
        "{}",
        page.html
    );
    assert!(
        page.html.contains("value=\"bad name &#60;script&#62;\"")
            || page.html.contains("value=\"bad name &lt;script&gt;\""),
        "{}",
        page.html
    );
    assert!(
        page.html
            .contains("value=\"iso5-close\" data-testid=\"layout-iso5-close\" checked"),
        "{}",
        page.html
    );
    assert!(page.html.contains("name=\"opened_at\""), "{}", page.html);

    let id = browser.start_session("iso5-close", "table-A").await;
    browser.action(id, "placement").await;
    let capture = |fields: Vec<(&'static str, &'static str)>| {
        let csrf = csrf.clone();
        let browser = &browser;
        async move {
            let mut form = vec![("csrf", csrf.as_str())];
            form.extend(fields);
            browser.post(&format!("/wizard/{id}/capture"), &form).await
        }
    };
    let page = capture(vec![("marker", "P1"), ("x", "NaN"), ("y", "0"), ("z", "0")]).await;
    assert_eq!(
        page.status,
        StatusCode::UNPROCESSABLE_ENTITY,
        "{}",
        page.html
    );
    assert!(page.html.contains("not a finite number"), "{}", page.html);
    // A refused entry keeps what was typed, and says how to type it.
    let page = capture(vec![
        ("marker", "P1"),
        ("x", "1,2.5"),
        ("y", "17"),
        ("z", "-3,25"),
    ])
    .await;
    assert_eq!(page.status, StatusCode::BAD_REQUEST, "{}", page.html);
    assert!(page.html.contains("not a number of mm"), "{}", page.html);
    assert!(page.html.contains("type it like 499.4"), "{}", page.html);
    for kept in [r#"value="1,2.5""#, r#"value="17""#, r#"value="-3,25""#] {
        assert!(page.html.contains(kept), "{kept} not kept: {}", page.html);
    }
    assert!(page.html.contains(r#"<details class="manual" open>"#));
    // A decimal comma is a decimal point (a tablet in a European locale types "499,4").
    let page = capture(vec![
        ("marker", "P1"),
        ("x", "499,4"),
        ("y", "0"),
        ("z", "0"),
    ])
    .await;
    assert_eq!(page.status, StatusCode::OK, "{}", page.html);
    assert!(page.html.contains("499.40, 0.00, 0.00"), "{}", page.html);
    let page = capture(vec![("marker", "P9")]).await;
    assert_eq!(
        page.status,
        StatusCode::UNPROCESSABLE_ENTITY,
        "{}",
        page.html
    );
    assert!(
        page.html.contains("not in layout iso5-close"),
        "{}",
        page.html
    );
    let page = capture(vec![
        ("marker", "P1"),
        ("x", "10"),
        ("y", "20"),
        ("z", "30"),
    ])
    .await;
    assert!(
        page.html.contains("1 of 5"),
        "a typed-in point is stored: {}",
        page.html
    );

    // A form without the session's CSRF token is refused.
    let forged = browser
        .post(
            &format!("/wizard/{id}/capture"),
            &[("csrf", "forged"), ("marker", "P2")],
        )
        .await;
    assert_eq!(forged.status, StatusCode::FORBIDDEN);
    assert!(
        forged
            .html
            .contains("its security token does not match your session"),
        "{}",
        forged.html
    );
    assert!(forged.html.contains("code: forbidden"), "{}", forged.html);
    let missing = browser.get("/wizard/999999").await;
    assert_eq!(missing.status, StatusCode::NOT_FOUND);
    assert!(
        missing
            .html
            .contains("calibration session 999999 does not exist"),
        "{}",
        missing.html
    );
    assert!(
        missing.html.contains("code: session_not_found"),
        "{}",
        missing.html
    );
    assert_eq!(field(&browser.get("/").await.html, "csrf"), csrf);
    server.server.stop().await.unwrap();
}
