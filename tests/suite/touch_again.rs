//! A marker touched more than once: "touch again" adds a touch that the fit uses beside the
//! others, a recapture still replaces every touch of the marker, leave-one-out leaves a marker
//! out with all its touches; and the advice from the fourth touch (compute once the station's
//! target is reached, even with a marker untouched, or the touch that helps most).

use reqwest::StatusCode;
use serde_json::{Value, json};
use uframe::calib::{Limits, Method, Point, touches::solve_touched};

use crate::common::api::{Api, assert_problem, capture_at, create_session, set_target};
use crate::common::{self, CLOSE_FIVE_MM, signed_in};

async fn touch_again(api: &Api, id: i64, marker: &str, robot: [f64; 3]) -> common::api::Reply {
    api.post(
        &format!("/api/v1/sessions/{id}/captures"),
        json!({"marker": marker, "robot": robot, "again": true}),
    )
    .await
}

fn marker<'a>(view: &'a Value, name: &str) -> &'a Value {
    view["markers"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == name)
        .unwrap()
}

fn z_of(view: &Value, name: &str) -> f64 {
    marker(view, name)["capture"]["robot_mm"][2]
        .as_f64()
        .unwrap()
}

#[tokio::test]
async fn touch_again_adds_a_touch_the_fit_uses_and_a_recapture_replaces_them_all() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let api = Api::of_browser(&signed_in(&base).await).await;
    let (id, _) = create_session(&api, "sim-1", "iso5-close", "touches").await;
    for (name, robot) in &CLOSE_FIVE_MM[..4] {
        capture_at(&api, id, name, *robot).await;
    }
    // Nothing to add to yet.
    let refused = touch_again(&api, id, "P5", CLOSE_FIVE_MM[4].1).await;
    assert_problem(&refused, StatusCode::CONFLICT, "not_touched_yet");
    capture_at(&api, id, "P5", CLOSE_FIVE_MM[4].1).await;

    // P1 again, 0.2 mm high: two touches, their mean in the view.
    let twice = touch_again(&api, id, "P1", [0.0, 0.0, 0.2]).await;
    assert_eq!(twice.status, StatusCode::CREATED, "{}", twice.json);
    assert_eq!(marker(&twice.json, "P1")["touches"], 2, "{}", twice.json);
    assert_eq!(marker(&twice.json, "P2")["touches"], 1);
    assert!(
        (z_of(&twice.json, "P1") - 0.1).abs() < 1e-9,
        "{}",
        twice.json
    );

    // A recapture is the fix for a wrong touch: it replaces both.
    let redone = capture_at(&api, id, "P1", [0.0, 0.0, 0.05]).await;
    assert_eq!(marker(&redone, "P1")["touches"], 1, "{redone}");
    assert!((z_of(&redone, "P1") - 0.05).abs() < 1e-9, "{redone}");
    let again = touch_again(&api, id, "P1", [0.0, 0.0, 0.25]).await;
    assert_eq!(marker(&again.json, "P1")["touches"], 2);
    assert!((z_of(&again.json, "P1") - 0.15).abs() < 1e-9);
    // Six touches in force: the live forecast counts each.
    assert_eq!(again.json["expected"]["captures"], 6, "{}", again.json);

    let solved = api
        .post(&format!("/api/v1/sessions/{id}/solve"), json!({}))
        .await;
    assert_eq!(solved.status, StatusCode::OK, "{}", solved.json);
    let solution = &solved.json["solution"];
    // The frame is the least-squares fit over every touch in force (the replaced one out).
    let mut touches: Vec<Point> = CLOSE_FIVE_MM
        .iter()
        .map(|(n, u)| Point::new(*n, *u, *u))
        .collect();
    touches[0].robot.z = 0.05;
    touches.push(Point::new("P1", [0.0; 3], [0.0, 0.0, 0.25]));
    let expected = solve_touched(Method::BestFit, &touches, &Limits::default()).unwrap();
    let got: [[f64; 4]; 4] = serde_json::from_value(solution["frame"]["matrix"].clone()).unwrap();
    for (row, want) in got.iter().zip(expected.frame.rows()) {
        for (g, w) in row.iter().zip(want) {
            assert!(
                (g - w).abs() < 1e-9,
                "{got:?} vs {:?}",
                expected.frame.rows()
            );
        }
    }
    // With one touch of P1 weighed like any other marker the frame would sit lower there.
    let plain_z = {
        let mut means = touches[..5].to_vec();
        means[0].robot.z = 0.15;
        uframe::calib::solve(Method::BestFit, &means, &Limits::default())
            .unwrap()
            .frame
            .translation
            .z
    };
    assert!(
        (got[2][3] - plain_z).abs() > 1e-3,
        "{} {plain_z}",
        got[2][3]
    );
    // One residual and one leave-one-out per marker, all touches of a marker left out together.
    let loo = solution["quality"]["loo_mm"].as_array().unwrap();
    assert_eq!(loo.len(), 5, "{solution}");
    assert_eq!(
        solution["quality"]["residuals_mm"]
            .as_array()
            .unwrap()
            .len(),
        5
    );
    server.stop().await.unwrap();
}

#[tokio::test]
async fn a_reached_target_computes_with_a_marker_untouched_and_a_missed_one_says_what_to_touch() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let browser = signed_in(&base).await;
    let api = Api::of_browser(&browser).await;

    // A target far beyond what four exact touches give: compute now, P5 never touched.
    set_target(&api, 5.0).await;
    let (id, _) = create_session(&api, "sim-1", "iso5-close", "reached").await;
    let mut view = Value::Null;
    for (name, robot) in &CLOSE_FIVE_MM[..3] {
        view = capture_at(&api, id, name, *robot).await;
    }
    assert_eq!(
        view["advice"],
        Value::Null,
        "no advice before the fourth touch: {view}"
    );
    let view = capture_at(&api, id, "P4", CLOSE_FIVE_MM[3].1).await;
    let advice = &view["advice"];
    assert_eq!(advice["action"], "compute", "{view}");
    assert!(
        advice["now"]["worst_mm"].as_f64().unwrap() <= 5.0,
        "{advice}"
    );
    assert_eq!(advice["target_mm"], 5.0);
    let html = browser.get(&format!("/wizard/{id}/capture")).await.html;
    assert!(html.contains("data-action=\"compute\""), "{html}");
    assert!(html.contains("Target reached: compute."), "{html}");
    let solved = api
        .post(&format!("/api/v1/sessions/{id}/solve"), json!({}))
        .await;
    assert_eq!(solved.status, StatusCode::OK, "{}", solved.json);
    let residuals = solved.json["solution"]["quality"]["residuals_mm"].clone();
    assert_eq!(residuals.as_array().unwrap().len(), 4, "{}", solved.json);
    let discarded = api
        .post(&format!("/api/v1/sessions/{id}/discard"), json!({}))
        .await;
    assert_eq!(discarded.status, StatusCode::OK, "{}", discarded.json);

    // A target no touch reaches: the advice names the touch that lowers the mean most, and
    // computing with P5 untouched is refused. On the wide five, whose markers span the table
    // (the close one is advised a new marker, `add_marker::`).
    set_target(&api, 0.001).await;
    let (id, _) = create_session(&api, "sim-1", "iso5-wide", "missed").await;
    let mut view = Value::Null;
    for (name, [x, y, z]) in &CLOSE_FIVE_MM[..4] {
        view = capture_at(&api, id, name, [x * 3.0, y * 8.0 / 3.0, *z]).await;
    }
    let advice = &view["advice"];
    assert!(
        matches!(advice["action"].as_str(), Some("touch" | "touch_again")),
        "{view}"
    );
    let (now, after) = (
        advice["now"]["mean_mm"].as_f64().unwrap(),
        advice["after"]["mean_mm"].as_f64().unwrap(),
    );
    assert!(after < now, "{advice}");
    let named = advice["marker"].as_str().unwrap();
    let html = browser.get(&format!("/wizard/{id}/capture")).await.html;
    assert!(html.contains("Target 0.001 mm not reached yet"), "{html}");
    assert!(
        html.contains(&format!(
            "href=\"/wizard/{id}/capture?marker={named}\" data-testid=\"advice-marker\""
        )),
        "{html}"
    );
    let refused = api
        .post(&format!("/api/v1/sessions/{id}/solve"), json!({}))
        .await;
    assert_problem(&refused, StatusCode::CONFLICT, "incomplete");
    server.stop().await.unwrap();
}

/// On the capture screen: the touch count per marker, "Touch again" beside "Redo", and a touch
/// again from the screen stays on it.
#[tokio::test]
async fn the_capture_screen_counts_touches_and_touches_again() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let browser = signed_in(&base).await;
    let id = browser.start_session("iso5-close", "screen-touches").await;
    browser.action(id, "placement").await;
    for (name, _) in &CLOSE_FIVE_MM[..2] {
        browser.guide_and_capture(id, name, name).await;
    }
    let page = browser
        .get(&format!("/wizard/{id}/capture?marker=P1"))
        .await;
    assert!(
        page.html.contains("data-testid=\"touch-again\""),
        "{}",
        page.html
    );
    assert!(
        page.html.contains("data-testid=\"touches-P1\">1<"),
        "{}",
        page.html
    );
    let csrf = browser.csrf().await;
    let revision = common::field(&page.html, "revision");
    let guided = browser
        .post(
            &format!("/wizard/{id}/guide"),
            &[("csrf", csrf.as_str()), ("marker", "P1")],
        )
        .await;
    assert_eq!(guided.status, StatusCode::OK, "{}", guided.html);
    let after = browser
        .post(
            &format!("/wizard/{id}/capture"),
            &[
                ("csrf", csrf.as_str()),
                ("marker", "P1"),
                ("touch", "again"),
                ("revision", revision.as_str()),
            ],
        )
        .await;
    assert_eq!(after.status, StatusCode::OK, "{}", after.html);
    assert!(
        after.url.ends_with(&format!("/wizard/{id}/capture")),
        "{}",
        after.url
    );
    assert!(
        after.html.contains("data-testid=\"touches-P1\">2<"),
        "{}",
        after.html
    );
    assert!(
        after.html.contains("data-testid=\"touches-P2\">1<"),
        "{}",
        after.html
    );
    server.stop().await.unwrap();
}

/// The last marker computes the frame at once, unless the station's target is not reached:
/// then the screen stays, with the touch to add.
#[tokio::test]
async fn a_missed_target_keeps_the_screen_after_the_last_marker() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let browser = signed_in(&base).await;
    set_target(&Api::of_browser(&browser).await, 0.001).await;
    let id = browser
        .start_session("iso5-close", "missed-on-screen")
        .await;
    browser.action(id, "placement").await;
    let mut last = None;
    for (name, _) in &CLOSE_FIVE_MM {
        last = Some(browser.guide_and_capture(id, name, name).await);
    }
    let last = last.unwrap();
    assert!(
        last.url.ends_with(&format!("/wizard/{id}/capture")),
        "{}",
        last.url
    );
    assert!(
        last.html.contains("data-testid=\"advice\""),
        "{}",
        last.html
    );
    assert!(
        last.html.contains("data-testid=\"finish\""),
        "{}",
        last.html
    );
    server.stop().await.unwrap();
}
