//! The server's one middleware stack, over HTTP: the security headers on every kind of
//! response, compression of pages, and live streams that compression leaves alone.

use crate::common;

use reqwest::header::{ACCEPT_ENCODING, CONTENT_ENCODING, HeaderMap};
use reqwest::redirect::Policy;
use reqwest::{Client, StatusCode};

/// Asserts the four security headers, naming the response that lacks one.
fn assert_secured(what: &str, headers: &HeaderMap) {
    let header = |name: &str| {
        headers
            .get(name)
            .unwrap_or_else(|| panic!("{what}: no {name} header in {headers:?}"))
            .to_str()
            .unwrap()
            .to_owned()
    };
    let csp = header("content-security-policy");
    for directive in [
        "default-src 'self'",
        "script-src 'self'",
        "style-src 'self'",
        "frame-ancestors 'none'",
    ] {
        assert!(csp.contains(directive), "{what}: {csp}");
    }
    assert!(!csp.contains("unsafe-inline"), "{what}: {csp}");
    assert_eq!(header("x-content-type-options"), "nosniff", "{what}");
    assert_eq!(header("x-frame-options"), "DENY", "{what}");
    assert_eq!(header("referrer-policy"), "same-origin", "{what}");
}

#[tokio::test]
async fn every_kind_of_response_carries_the_security_headers() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let anonymous = Client::builder().redirect(Policy::none()).build().unwrap();
    let get = |path: &str| anonymous.get(format!("{base}{path}")).send();

    let redirect = get("/").await.unwrap();
    assert!(redirect.status().is_redirection(), "{}", redirect.status());
    assert_secured("a redirect", redirect.headers());
    let stylesheet = get("/static/app.css").await.unwrap();
    assert_eq!(stylesheet.status(), StatusCode::OK);
    assert_secured("a static file", stylesheet.headers());
    let missing = get("/no-such-page").await.unwrap();
    assert_eq!(missing.status(), StatusCode::NOT_FOUND);
    assert_secured("a 404 page", missing.headers());
    let document = get("/api/v1/openapi.json").await.unwrap();
    assert_eq!(document.status(), StatusCode::OK);
    assert_eq!(document.headers()["content-type"], "application/json");
    assert_secured("API JSON", document.headers());
    let problem = get("/api/v1/robots").await.unwrap();
    assert_eq!(problem.status(), StatusCode::UNAUTHORIZED);
    assert_eq!(
        problem.headers()["content-type"],
        "application/problem+json"
    );
    assert_secured("a problem+json", problem.headers());
    let api_missing = get("/api/v1/no-such-route").await.unwrap();
    assert_eq!(api_missing.status(), StatusCode::NOT_FOUND);
    assert_secured("an API 404", api_missing.headers());

    let admin = common::signed_in(&base).await;
    let page = admin
        .client
        .get(format!("{base}/history"))
        .send()
        .await
        .unwrap();
    assert_eq!(page.status(), StatusCode::OK);
    assert_secured("a page", page.headers());
    let live = admin
        .client
        .get(format!("{base}/robots/sim-1/live"))
        .send()
        .await
        .unwrap();
    assert_eq!(live.headers()["content-type"], "text/event-stream");
    assert_secured("the live stream", live.headers());
    drop(live);
    server.stop().await.unwrap();
}

#[tokio::test]
async fn pages_are_compressed_for_a_browser_that_accepts_gzip() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let client = Client::new();
    for path in ["/login", "/static/app.js"] {
        let response = client
            .get(format!("{base}{path}"))
            .header(ACCEPT_ENCODING, "gzip")
            .send()
            .await
            .unwrap();
        assert_eq!(response.status(), StatusCode::OK, "{path}");
        assert_eq!(response.headers()[CONTENT_ENCODING], "gzip", "{path}");
        let body = response.bytes().await.unwrap();
        assert_eq!(&body[..2], &[0x1f, 0x8b], "{path} is not gzip");
    }
    server.stop().await.unwrap();
}

#[tokio::test]
async fn the_live_stream_is_not_compressed_and_delivers_events() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let admin = common::signed_in(&base).await;
    let mut live = admin
        .client
        .get(format!("{base}/robots/sim-1/live"))
        .header(ACCEPT_ENCODING, "gzip, br")
        .send()
        .await
        .unwrap();
    assert_eq!(live.status(), StatusCode::OK);
    assert!(live.headers().get(CONTENT_ENCODING).is_none());
    let mut received = String::new();
    while !received.contains("event: tcp") {
        let chunk = tokio::time::timeout(std::time::Duration::from_secs(5), live.chunk())
            .await
            .expect("an event within 5 s")
            .unwrap()
            .expect("the stream stays open");
        received.push_str(&String::from_utf8_lossy(&chunk));
    }
    assert!(received.contains("\"connected\":true"), "{received}");
    drop(live);
    server.stop().await.unwrap();
}
