//! "Still: ready to capture" is not enough: a capture is checked against where its marker
//! should be. Without a previous frame, a capture at the place of another marker's capture
//! is refused ("you have not moved to P2 yet"); with one, every marker is predicted from the
//! start and a capture far from its prediction is asked about first; and a failed distance
//! check names the capture that does not fit the others.

use crate::common::api::{Api, accept_guided, assert_problem, create_session, create_token};
use crate::common::{self, field, signed_in};
use reqwest::StatusCode;
use serde_json::json;

async fn step(api: &Api, id: i64, what: &str, marker: &str) -> crate::common::api::Reply {
    api.post(
        &format!("/api/v1/sessions/{id}/{what}"),
        json!({"marker": marker}),
    )
    .await
}

#[tokio::test]
async fn a_capture_where_another_marker_was_captured_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let browser = signed_in(&base).await;
    let api = Api::new(&base, Some(&create_token(&browser, "mes", "write").await));
    let (id, _) = create_session(&api, "sim-1", "iso5-close", "table-A").await;
    step(&api, id, "sim/guide", "P1").await;
    assert_eq!(
        step(&api, id, "captures", "P1").await.status,
        StatusCode::CREATED
    );

    // The robot still rests on P1: "Capture P2" is refused, on the API and on the page.
    let refused = step(&api, id, "captures", "P2").await;
    assert_problem(&refused, StatusCode::CONFLICT, "not_moved");
    let detail = refused.json["detail"].as_str().unwrap();
    assert!(
        detail.contains("you have not moved to P2 yet")
            && detail.contains("where P1 was captured")
            && detail.contains("redo P1"),
        "{detail}"
    );
    let page = browser.get(&format!("/wizard/{id}/capture")).await;
    let csrf = field(&page.html, "csrf");
    let revision = field(&page.html, "revision");
    let refused = browser
        .post(
            &format!("/wizard/{id}/capture"),
            &[("csrf", &csrf), ("revision", &revision), ("marker", "P2")],
        )
        .await;
    assert_eq!(refused.status, StatusCode::CONFLICT, "{}", refused.html);
    assert!(
        refused.html.contains("You have not moved to P2 yet"),
        "{}",
        refused.html
    );
    assert!(
        refused.html.contains("1 of 5"),
        "nothing stored: {}",
        refused.html
    );

    // Redoing P1 where P1 is, is a redo, not a repeat of another marker's place.
    assert_eq!(
        step(&api, id, "captures", "P1").await.status,
        StatusCode::CREATED
    );
    server.stop().await.unwrap();
}

#[tokio::test]
async fn the_previous_frame_predicts_every_marker_and_a_far_capture_is_asked_about() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let browser = signed_in(&base).await;
    let api = Api::new(&base, Some(&create_token(&browser, "mes", "write").await));
    accept_guided(&api, "iso5-close", "table-A").await;

    let id = browser.start_session("iso5-close", "table-A").await;
    browser.action(id, "placement").await;
    let page = browser.get(&format!("/wizard/{id}/capture")).await;
    // Before the first capture, each marker is predicted from version 1.
    assert!(
        page.html.contains("(from version 1 of this frame)"),
        "{}",
        page.html
    );
    for marker in ["P2", "P3", "P4", "P5"] {
        assert!(
            page.html
                .contains(&format!("data-testid=\"predicted-{marker}\"")),
            "{marker} not predicted: {}",
            page.html
        );
    }

    // The tip rests on P2 while the screen asks for P1: the capture is not stored, the
    // operator is asked.
    let csrf = field(&page.html, "csrf");
    let revision = field(&page.html, "revision");
    browser
        .post(
            &format!("/wizard/{id}/guide"),
            &[("csrf", &csrf), ("marker", "P2")],
        )
        .await;
    let asked = browser
        .post(
            &format!("/wizard/{id}/capture"),
            &[("csrf", &csrf), ("revision", &revision), ("marker", "P1")],
        )
        .await;
    assert_eq!(asked.status, StatusCode::CONFLICT, "{}", asked.html);
    assert!(
        asked.html.contains("P1 was not stored")
            && asked
                .html
                .contains("from where version 1 of this frame puts it"),
        "{}",
        asked.html
    );
    assert!(asked.html.contains("0 of 5"), "{}", asked.html);
    assert!(asked.html.contains("data-testid=\"capture-anyway\""));

    // Confirmed: stored.
    let confirmed = browser
        .post(
            &format!("/wizard/{id}/capture"),
            &[
                ("csrf", &csrf),
                ("revision", &revision),
                ("marker", "P1"),
                ("confirm_far", "1"),
            ],
        )
        .await;
    assert!(confirmed.html.contains("1 of 5"), "{}", confirmed.html);
    server.stop().await.unwrap();
}

#[tokio::test]
async fn a_failed_distance_check_names_the_capture_that_does_not_fit() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let browser = signed_in(&base).await;
    let api = Api::new(&base, Some(&create_token(&browser, "mes", "write").await));
    let (id, _) = create_session(&api, "sim-1", "iso5-close", "table-A").await;
    // P1 touched at P4's place; P2 and P3 right.
    for (guide_to, capture_as) in [("P4", "P1"), ("P2", "P2"), ("P3", "P3")] {
        step(&api, id, "sim/guide", guide_to).await;
        let captured = step(&api, id, "captures", capture_as).await;
        assert_eq!(captured.status, StatusCode::CREATED, "{}", captured.json);
    }
    let session = api.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(
        session.json["wrong_marker"]["suspect"], "P1",
        "{}",
        session.json
    );
    let page = browser.get(&format!("/wizard/{id}/capture")).await;
    assert!(
        page.html
            .contains("<span data-testid=\"suspect\">P1</span> does not fit the other captures"),
        "{}",
        page.html
    );
    assert!(page.html.contains("data-testid=\"redo-P1\""));
    server.stop().await.unwrap();
}

/// A run started beside an open session (possible only for sessions from before one robot,
/// one job) drives the robot: the capture screen says whose run it is instead of "Moving",
/// and a capture is refused with the run named.
#[tokio::test]
async fn the_capture_screen_says_which_run_keeps_the_robot_busy() {
    let dir = tempfile::tempdir().unwrap();
    let db = common::db_path(&dir);
    let (server, base) = common::start_on_simulator(&db).await;
    let browser = signed_in(&base).await;
    let id = browser.start_session("iso5-close", "table-A").await;
    browser.action(id, "placement").await;
    let store = uframe::store::Store::open(&db).await.unwrap();
    let run = common::live_run_beside(&store).await;

    let page = browser.get(&format!("/wizard/{id}/capture")).await;
    let note = page
        .html
        .split("data-testid=\"robot-busy\">")
        .nth(1)
        .unwrap_or_else(|| panic!("no busy note: {}", page.html));
    assert!(
        note.contains(&format!(
            "busy with verification run #{run}, started by admin at"
        )),
        "{note}"
    );
    assert!(page.html.contains("data-busy=\"Busy: verification run"));
    let csrf = field(&page.html, "csrf");
    let refused = browser
        .post(
            &format!("/wizard/{id}/capture"),
            &[("csrf", &csrf), ("marker", "P1")],
        )
        .await;
    assert_eq!(refused.status, StatusCode::CONFLICT, "{}", refused.html);
    assert!(
        refused.html.contains(&format!(
            "is busy with verification run {run} (started by admin"
        )),
        "{}",
        refused.html
    );
    server.stop().await.unwrap();
}
