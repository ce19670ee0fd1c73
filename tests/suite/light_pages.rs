//! Light, cached pages for the tablet: static files with a strong ETag, a year's cache life
//! under their versioned URL and 304 on revalidation; and the capture screen's live stream,
//! one state channel per robot however many screens watch it.

use std::sync::Arc;
use std::time::Duration;

use crate::common::{self, FakeRobot, signed_in};
use reqwest::header::{CACHE_CONTROL, ETAG, IF_NONE_MATCH};
use reqwest::{Client, StatusCode};

/// The `href`/`src` of the page that starts with `/static/<file>`.
fn linked(html: &str, file: &str) -> String {
    let start = html
        .find(&format!("/static/{file}"))
        .unwrap_or_else(|| panic!("no link to {file} in {html}"));
    html[start..]
        .split('"')
        .next()
        .unwrap()
        .replace("&amp;", "&")
}

#[tokio::test]
async fn pages_link_versioned_static_files_that_are_cached_for_a_year() {
    let dir = tempfile::tempdir().unwrap();
    let server = common::start(&common::db_path(&dir), Arc::new(FakeRobot::new())).await;
    let client = Client::new();
    let login = client
        .get(format!("{}/login", server.base))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    for file in ["app.css", "app.js", "icon.svg"] {
        let url = linked(&login, file);
        let version = url
            .split_once("?v=")
            .unwrap_or_else(|| panic!("{url} has no version"))
            .1;
        assert_eq!(version.len(), 32, "{url}");
        let fetched = client
            .get(format!("{}{url}", server.base))
            .send()
            .await
            .unwrap();
        assert_eq!(fetched.status(), StatusCode::OK, "{url}");
        assert_eq!(
            fetched.headers()[CACHE_CONTROL],
            "public, max-age=31536000, immutable",
            "{url}"
        );
        // The ETag is the version: the same content hash.
        assert_eq!(fetched.headers()[ETAG], format!("\"{version}\""), "{url}");
    }
    server.server.stop().await.unwrap();
}

#[tokio::test]
async fn a_static_file_answers_304_to_its_etag_and_an_old_version_is_revalidated() {
    let dir = tempfile::tempdir().unwrap();
    let server = common::start(&common::db_path(&dir), Arc::new(FakeRobot::new())).await;
    let client = Client::new();
    let url = |path: &str| format!("{}{path}", server.base);

    let first = client.get(url("/static/app.css")).send().await.unwrap();
    assert_eq!(first.status(), StatusCode::OK);
    // Without the version the URL may change with an upgrade: asked again every time.
    assert_eq!(first.headers()[CACHE_CONTROL], "no-cache");
    let etag = first.headers()[ETAG].to_str().unwrap().to_owned();
    assert!(etag.starts_with('"') && etag.ends_with('"'), "{etag}");
    assert!(first.text().await.unwrap().contains('{'));

    let again = client
        .get(url("/static/app.css"))
        .header(IF_NONE_MATCH, &etag)
        .send()
        .await
        .unwrap();
    assert_eq!(again.status(), StatusCode::NOT_MODIFIED);
    assert_eq!(again.headers()[ETAG], etag.as_str());
    assert!(again.bytes().await.unwrap().is_empty());

    // A stale version (an old page after an upgrade) gets the file, not a year's cache life.
    let stale = client
        .get(url("/static/app.css?v=0123456789abcdef0123456789abcdef"))
        .send()
        .await
        .unwrap();
    assert_eq!(stale.status(), StatusCode::OK);
    assert_eq!(stale.headers()[CACHE_CONTROL], "no-cache");
    // Another file's ETag does not match.
    let other = client
        .get(url("/static/app.js"))
        .header(IF_NONE_MATCH, &etag)
        .send()
        .await
        .unwrap();
    assert_eq!(other.status(), StatusCode::OK);
    let missing = client.get(url("/static/nope.css")).send().await.unwrap();
    assert_eq!(missing.status(), StatusCode::NOT_FOUND);
    server.server.stop().await.unwrap();
}

/// Reads a live stream until it has sent an event containing `wanted`.
async fn until_event(live: &mut reqwest::Response, wanted: &str) {
    let mut received = String::new();
    while !received.contains(wanted) {
        let chunk = tokio::time::timeout(Duration::from_secs(10), live.chunk())
            .await
            .unwrap_or_else(|_| panic!("no {wanted} within 10 s: {received}"))
            .unwrap()
            .expect("the stream stays open");
        received.push_str(&String::from_utf8_lossy(&chunk));
    }
}

#[tokio::test]
async fn fifty_screens_watch_one_robot_through_its_one_state_channel() {
    const VIEWERS: usize = 50;
    let dir = tempfile::tempdir().unwrap();
    let robot = Arc::new(FakeRobot::new());
    let server = common::start(&common::db_path(&dir), robot.clone()).await;
    let admin = signed_in(&server.base).await;
    let before = robot.watchers();

    let mut viewers = Vec::new();
    for _ in 0..VIEWERS {
        let mut live = admin
            .client
            .get(format!("{}/robots/sim-1/live", server.base))
            .send()
            .await
            .unwrap();
        assert_eq!(live.status(), StatusCode::OK);
        until_event(&mut live, "\"moving\":false").await;
        viewers.push(live);
    }
    // Every screen is one receiver of the robot's one channel: the robot publishes each change
    // once, whatever the number of screens.
    assert_eq!(robot.watchers(), before + VIEWERS);

    robot.set_moving(true);
    let updates = viewers
        .iter_mut()
        .map(|live| until_event(live, "\"moving\":true"));
    futures::future::join_all(updates).await;

    drop(viewers);
    // A closed screen lets go of its receiver (checked again until the server notices).
    for _ in 0..50 {
        if robot.watchers() == before {
            break;
        }
        robot.set_moving(false);
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    assert_eq!(robot.watchers(), before);
    server.server.stop().await.unwrap();
}
