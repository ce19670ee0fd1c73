//! Stale screens never overwrite newer work: every state-changing form of the wizard carries
//! the session's revision, and a post from a screen that showed an older one (a second
//! tablet, browser Back) is refused with what changed, on the screen as it is now. Wizard
//! pages are never cached.

use crate::common::{self, Browser, field, signed_in};
use reqwest::StatusCode;

/// The capture screen of session `id`, with the CSRF token and the revision its forms carry.
async fn screen(browser: &Browser, path: &str) -> (String, String, String) {
    let page = browser.get(path).await;
    assert_eq!(page.status, StatusCode::OK, "{}", page.html);
    let csrf = field(&page.html, "csrf");
    let revision = field(&page.html, "revision");
    (page.html, csrf, revision)
}

async fn guide(browser: &Browser, id: i64, csrf: &str, marker: &str) {
    let guided = browser
        .post(
            &format!("/wizard/{id}/guide"),
            &[("csrf", csrf), ("marker", marker)],
        )
        .await;
    assert_eq!(guided.status, StatusCode::OK, "{}", guided.html);
}

#[tokio::test]
async fn a_second_window_cannot_replace_a_capture_it_has_not_seen() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let browser = signed_in(&base).await;
    let id = browser.start_session("iso5-close", "table-A").await;
    browser.action(id, "placement").await;
    let capture_path = format!("/wizard/{id}/capture");

    // Two windows show "0 of 5", both at P1.
    let (first, csrf, seen) = screen(&browser, &capture_path).await;
    let (second, _, seen_too) = screen(&browser, &capture_path).await;
    assert!(first.contains("0 of 5") && second.contains("0 of 5"));
    assert_eq!(seen, seen_too);

    // The first window captures P1.
    guide(&browser, id, &csrf, "P1").await;
    let captured = browser
        .post(
            &capture_path,
            &[("csrf", &csrf), ("revision", &seen), ("marker", "P1")],
        )
        .await;
    assert!(captured.html.contains("1 of 5"), "{}", captured.html);
    let p1 = captured
        .html
        .split("data-testid=\"row-P1\"")
        .nth(1)
        .unwrap()
        .split("</tr>")
        .next()
        .unwrap()
        .to_owned();

    // The second window, still at "0 of 5", types a P1 of its own: refused, and it lands on
    // the screen as it is now, told what changed.
    let refused = browser
        .post(
            &capture_path,
            &[
                ("csrf", &csrf),
                ("revision", &seen),
                ("marker", "P1"),
                ("x", "1"),
                ("y", "2"),
                ("z", "3"),
            ],
        )
        .await;
    assert_eq!(refused.status, StatusCode::OK, "{}", refused.html);
    assert!(
        refused.url.ends_with(&format!("/capture?changed={seen}")),
        "{}",
        refused.url
    );
    let notice = refused
        .html
        .split("data-testid=\"stale-notice\">")
        .nth(1)
        .unwrap_or_else(|| panic!("no notice: {}", refused.html));
    assert!(
        notice.contains("nothing was changed")
            && notice.contains("P1 was captured on another screen by admin at"),
        "{notice}"
    );
    assert!(refused.html.contains("1 of 5"), "{}", refused.html);
    assert!(
        refused.html.contains(&p1),
        "P1 kept the first window's capture"
    );
    assert!(
        !refused.html.contains("1.00, 2.00, 3.00"),
        "{}",
        refused.html
    );

    // The current screen posts fine.
    let (_, _, now) = screen(&browser, &capture_path).await;
    assert_ne!(now, seen);
    guide(&browser, id, &csrf, "P2").await;
    let next = browser
        .post(
            &capture_path,
            &[("csrf", &csrf), ("revision", &now), ("marker", "P2")],
        )
        .await;
    assert!(next.html.contains("2 of 5"), "{}", next.html);
    assert!(!next.html.contains("stale-notice"), "{}", next.html);
    server.stop().await.unwrap();
}

#[tokio::test]
async fn an_old_result_screen_can_neither_accept_nor_discard() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let browser = signed_in(&base).await;
    let id = browser.start_session("iso5-close", "table-A").await;
    browser.action(id, "placement").await;
    for marker in common::FIVE {
        browser.guide_and_capture(id, marker, marker).await;
    }
    browser.action(id, "finish").await;
    let result_path = format!("/wizard/{id}/result");
    let (_, csrf, seen) = screen(&browser, &result_path).await;

    // Another window goes back to recapture P3.
    let back = browser
        .post(
            &format!("/wizard/{id}/recapture"),
            &[("csrf", &csrf), ("revision", &seen), ("marker", "P3")],
        )
        .await;
    assert!(back.url.contains("/capture?marker=P3"), "{}", back.url);

    // The old result screen's Accept is refused: no frame, and the screen says why.
    let accepted = browser
        .post(
            &format!("/wizard/{id}/accept"),
            &[("csrf", &csrf), ("revision", &seen)],
        )
        .await;
    assert!(
        accepted.url.ends_with(&format!("/capture?changed={seen}")),
        "{}",
        accepted.url
    );
    assert!(
        accepted
            .html
            .contains("the session went to Capture on another screen by admin"),
        "{}",
        accepted.html
    );
    let session = browser.get(&format!("/wizard/{id}")).await;
    assert!(
        session.url.ends_with("/capture"),
        "still open: {}",
        session.url
    );

    // So is its Discard (the confirmation page carries the revision of the screen it came from).
    let confirm = browser
        .get(&format!("/wizard/{id}/discard?revision={seen}"))
        .await;
    assert_eq!(field(&confirm.html, "revision"), seen);
    let discarded = browser
        .post(
            &format!("/wizard/{id}/discard"),
            &[("csrf", &csrf), ("revision", &seen)],
        )
        .await;
    assert!(discarded.url.contains("changed="), "{}", discarded.url);
    assert!(
        discarded.html.contains("stale-notice"),
        "{}",
        discarded.html
    );
    let session = browser.get(&format!("/wizard/{id}")).await;
    assert!(
        session.url.ends_with("/capture"),
        "still open: {}",
        session.url
    );

    // A discard after the accept says which of the two happened.
    let (_, _, now) = screen(&browser, &format!("/wizard/{id}/capture")).await;
    browser
        .post(
            &format!("/wizard/{id}/finish"),
            &[("csrf", &csrf), ("revision", &now)],
        )
        .await;
    let (_, _, now) = screen(&browser, &result_path).await;
    let done = browser
        .post(
            &format!("/wizard/{id}/accept"),
            &[("csrf", &csrf), ("revision", &now)],
        )
        .await;
    assert!(done.url.ends_with("/done"), "{}", done.url);
    let late = browser
        .post(&format!("/wizard/{id}/discard"), &[("csrf", &csrf)])
        .await;
    assert_eq!(late.status, StatusCode::CONFLICT, "{}", late.html);
    assert!(
        late.html
            .contains(&format!("session {id} was already accepted")),
        "{}",
        late.html
    );
    server.stop().await.unwrap();
}

#[tokio::test]
async fn wizard_pages_are_never_cached() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let browser = signed_in(&base).await;
    let id = browser.start_session("iso5-close", "table-A").await;
    for path in [
        "/wizard/new".to_owned(),
        format!("/wizard/{id}/placement"),
        format!("/wizard/{id}/discard"),
    ] {
        let response = browser
            .client
            .get(format!("{base}{path}"))
            .send()
            .await
            .unwrap();
        assert_eq!(response.status(), StatusCode::OK, "{path}");
        assert_eq!(
            response.headers()["cache-control"],
            "no-store",
            "{path} may be cached"
        );
    }
    server.stop().await.unwrap();
}
