//! How the line reaches uframe: HTTPS in the server itself (a self-signed certificate made
//! here), plain HTTP, and a reverse proxy that is trusted or not. Cookies are `Secure` exactly
//! when the browser came over TLS; only a trusted proxy may say so, or say whose address a
//! login attempt came from.

use std::path::Path;
use std::time::{Duration, Instant};

use reqwest::header::{HeaderMap, SET_COOKIE};
use reqwest::redirect::Policy;
use reqwest::{Client, StatusCode};
use serde_json::json;
use uframe::config::Settings;
use uframe::fleet::Fleet;

use crate::common::api::{Api, create_token};
use crate::common::{self, ADMIN_PASSWORD, Browser, field};

/// A self-signed certificate for 127.0.0.1 and localhost, written as PEM into `dir`; returns
/// the certificate's PEM for the client to trust.
fn self_signed(dir: &Path) -> String {
    let made =
        rcgen::generate_simple_self_signed(vec!["127.0.0.1".into(), "localhost".into()]).unwrap();
    let cert = made.cert.pem();
    std::fs::write(dir.join("cert.pem"), &cert).unwrap();
    std::fs::write(dir.join("key.pem"), made.signing_key.serialize_pem()).unwrap();
    cert
}

fn tls_settings(dir: &Path) -> (Settings, String) {
    let cert = self_signed(dir);
    let mut settings = common::settings(&dir.join("uframe.db"));
    settings.server.tls_cert = Some(dir.join("cert.pem"));
    settings.server.tls_key = Some(dir.join("key.pem"));
    (settings, cert)
}

/// A client that trusts `cert`, keeps cookies and does not follow redirects (so the sign-in's
/// own Set-Cookie is seen).
fn client_trusting(cert: &str) -> Client {
    Client::builder()
        .add_root_certificate(reqwest::Certificate::from_pem(cert.as_bytes()).unwrap())
        .cookie_store(true)
        .redirect(Policy::none())
        .build()
        .unwrap()
}

/// The Set-Cookie headers of a sign-in as the admin, `extra` headers on both requests: the
/// login form's cookie, then the login's.
async fn sign_in_cookies(client: &Client, base: &str, extra: &[(&str, &str)]) -> Vec<String> {
    let with_extra = |mut request: reqwest::RequestBuilder| {
        for (name, value) in extra {
            request = request.header(*name, *value);
        }
        request
    };
    let form = with_extra(client.get(format!("{base}/login")))
        .send()
        .await
        .unwrap();
    let mut cookies = set_cookies(form.headers());
    // Sent by hand: a client keeps a Secure cookie from plain HTTP (a proxy's test) to itself.
    let form_cookie = cookies[0].split(';').next().unwrap().to_owned();
    let token = field(&form.text().await.unwrap(), "login_token");
    let signed_in = with_extra(client.post(format!("{base}/login")))
        .header(reqwest::header::COOKIE, form_cookie)
        .form(&[
            ("login_token", token.as_str()),
            ("name", "admin"),
            ("secret", ADMIN_PASSWORD),
        ])
        .send()
        .await
        .unwrap();
    assert_eq!(signed_in.status(), StatusCode::SEE_OTHER);
    cookies.extend(set_cookies(signed_in.headers()));
    let names: Vec<&str> = cookies
        .iter()
        .map(|c| c.split('=').next().unwrap())
        .collect();
    assert!(names.contains(&"uframe_login"), "{cookies:?}");
    assert!(names.contains(&"uframe_session"), "{cookies:?}");
    cookies
}

fn set_cookies(headers: &HeaderMap) -> Vec<String> {
    headers
        .get_all(SET_COOKIE)
        .iter()
        .map(|v| v.to_str().unwrap().to_owned())
        // The login form's cookie is removed on sign-in: only cookies that are set count.
        .filter(|c| !c.contains("Max-Age=0"))
        .collect()
}

fn is_secure(cookie: &str) -> bool {
    cookie.split(';').any(|part| part.trim() == "Secure")
}

#[tokio::test]
async fn over_https_the_session_and_login_cookies_are_secure() {
    let dir = tempfile::tempdir().unwrap();
    let (settings, cert) = tls_settings(dir.path());
    let (server, _, _) = common::start_with(settings).await;
    let base = format!("https://127.0.0.1:{}", server.addr.port());
    let client = client_trusting(&cert);
    let cookies = sign_in_cookies(&client, &base, &[]).await;
    assert!(cookies.iter().all(|c| is_secure(c)), "{cookies:?}");
    let home = client.get(format!("{base}/")).send().await.unwrap();
    assert_eq!(home.status(), StatusCode::OK, "the Secure cookie signs in");
    // Plain HTTP on the TLS port is not answered.
    let plain = reqwest::get(format!("http://127.0.0.1:{}/livez", server.addr.port())).await;
    assert!(plain.is_err(), "{plain:?}");
    server.stop().await.unwrap();
}

#[tokio::test]
async fn over_plain_http_cookies_are_not_secure() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let client = Client::builder().redirect(Policy::none()).build().unwrap();
    let cookies = sign_in_cookies(&client, &base, &[]).await;
    assert!(cookies.iter().all(|c| !is_secure(c)), "{cookies:?}");
    server.stop().await.unwrap();
}

/// The server on plain HTTP, with `trusted` as its trusted proxies; the test client is the
/// peer, at 127.0.0.1.
async fn behind_proxies(dir: &Path, trusted: &[&str]) -> (uframe::server::RunningServer, String) {
    let mut settings = common::settings(&dir.join("uframe.db"));
    settings.server.trusted_proxies = trusted.iter().map(|t| t.parse().unwrap()).collect();
    let (server, base, _) = common::start_with(settings).await;
    (server, base)
}

#[tokio::test]
async fn x_forwarded_proto_https_makes_cookies_secure_only_from_a_trusted_proxy() {
    let https = [("x-forwarded-proto", "https")];
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = behind_proxies(dir.path(), &["127.0.0.1"]).await;
    let client = Client::builder().redirect(Policy::none()).build().unwrap();
    let cookies = sign_in_cookies(&client, &base, &https).await;
    assert!(cookies.iter().all(|c| is_secure(c)), "{cookies:?}");
    server.stop().await.unwrap();

    let dir = tempfile::tempdir().unwrap();
    let (server, base) = behind_proxies(dir.path(), &["10.0.0.0/8"]).await;
    let cookies = sign_in_cookies(&client, &base, &https).await;
    assert!(cookies.iter().all(|c| !is_secure(c)), "{cookies:?}");
    server.stop().await.unwrap();
}

/// Failed sign-ins under a new name each, each claiming another client address: how many
/// are answered before the per-address limit refuses one.
async fn answered_before_the_address_limit(base: &str) -> usize {
    let browser = Browser::new(base);
    for attempt in 0..40 {
        let form = browser.get("/login").await;
        let token = field(&form.html, "login_token");
        let forwarded = format!("192.168.7.{}", attempt + 1);
        let reply = browser
            .client
            .post(format!("{base}/login"))
            .header("x-forwarded-for", &forwarded)
            .form(&[
                ("login_token", token.as_str()),
                ("name", &format!("nobody-{attempt}")),
                ("secret", "wrong"),
            ])
            .send()
            .await
            .unwrap();
        if reply.status() == StatusCode::TOO_MANY_REQUESTS {
            return attempt;
        }
        assert_eq!(reply.status(), StatusCode::UNAUTHORIZED);
    }
    40
}

#[tokio::test]
async fn x_forwarded_for_from_an_untrusted_peer_does_not_escape_the_per_address_limit() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = behind_proxies(dir.path(), &["10.0.0.1"]).await;
    // The per-address limit, 20 a minute, applies to the real peer.
    assert_eq!(answered_before_the_address_limit(&base).await, 20);
    server.stop().await.unwrap();

    // From a trusted proxy each forwarded client is counted on its own.
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = behind_proxies(dir.path(), &["127.0.0.1"]).await;
    assert_eq!(answered_before_the_address_limit(&base).await, 40);
    server.stop().await.unwrap();
}

#[tokio::test]
async fn a_certificate_or_key_that_cannot_be_used_stops_the_start_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let (mut settings, _) = tls_settings(dir.path());
    let missing = dir.path().join("missing-key.pem");
    settings.server.tls_key = Some(missing.clone());
    let said = start_error(settings.clone()).await;
    assert!(said.contains(&missing.display().to_string()), "{said}");
    assert!(said.contains("cannot be read"), "{said}");

    let garbage = dir.path().join("garbage.pem");
    std::fs::write(&garbage, "not a certificate").unwrap();
    settings.server.tls_key = Some(dir.path().join("key.pem"));
    settings.server.tls_cert = Some(garbage.clone());
    let said = start_error(settings.clone()).await;
    assert!(said.contains(&garbage.display().to_string()), "{said}");
    assert!(said.contains("no PEM certificate"), "{said}");

    // The key of another certificate.
    let other = tempfile::tempdir().unwrap();
    self_signed(other.path());
    settings.server.tls_cert = Some(dir.path().join("cert.pem"));
    settings.server.tls_key = Some(other.path().join("key.pem"));
    let said = start_error(settings).await;
    assert!(said.contains("does not fit the certificate"), "{said}");
}

async fn start_error(settings: Settings) -> String {
    let fleet = Fleet::from_settings(&settings).unwrap();
    match uframe::server::start(settings, fleet).await {
        Ok(_) => panic!("the server started"),
        Err(e) => e.to_string(),
    }
}

#[tokio::test]
async fn on_tls_a_stop_ends_live_streams_and_finishes_requests_in_flight() {
    let dir = tempfile::tempdir().unwrap();
    let (mut settings, cert) = tls_settings(dir.path());
    // Real time: the simulator's hand guiding takes 4 s.
    settings.robots[0].sim.time_scale = 1.0;
    let (server, _, _) = common::start_with(settings).await;
    let base = format!("https://127.0.0.1:{}", server.addr.port());
    let client = client_trusting(&cert);
    sign_in_cookies(&client, &base, &[]).await;
    let admin = Browser {
        client: client.clone(),
        base: base.clone(),
    };
    // A machine's client: the token alone, no login cookie.
    let api = Api {
        client: client_trusting(&cert),
        ..Api::new(&base, Some(&create_token(&admin, "tls", "write").await))
    };
    let (session, _) = common::api::create_session(&api, "sim-1", "iso5-close", "tls-stop").await;
    let mut live = client
        .get(format!("{base}/robots/sim-1/live"))
        .send()
        .await
        .unwrap();
    assert_eq!(live.status(), StatusCode::OK);
    let first = live.chunk().await.unwrap().unwrap();
    assert!(String::from_utf8_lossy(&first).contains("event: tcp"));
    let guide = tokio::spawn(
        api.request(
            reqwest::Method::POST,
            &format!("/api/v1/sessions/{session}/sim/guide"),
        )
        .json(&json!({"marker": "P1"}))
        .send(),
    );
    tokio::time::sleep(Duration::from_millis(500)).await;
    let asked = Instant::now();
    tokio::time::timeout(Duration::from_secs(15), server.stop())
        .await
        .expect("the server stops within 15 s")
        .unwrap();
    let took = asked.elapsed();
    assert_eq!(guide.await.unwrap().unwrap().status(), StatusCode::OK);
    while live
        .chunk()
        .await
        .expect("the live stream ends cleanly")
        .is_some()
    {}
    println!("stopped {took:?} after the signal, with a live stream open over TLS");
    assert!(took < Duration::from_secs(8), "{took:?}");
}
