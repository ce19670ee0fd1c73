//! Sign-in abuse over HTTP: one address trying name after name is refused with the reason and
//! when to try again, and names that do not exist are refused like wrong passwords.

use reqwest::{Client, StatusCode};

use crate::common::{self, ADMIN_PASSWORD, field};

/// Posts one sign-in from a fresh form; the status, the Retry-After header and the page.
async fn sign_in(base: &str, name: &str, secret: &str) -> (StatusCode, Option<String>, String) {
    let client = Client::builder().cookie_store(true).build().unwrap();
    let form = client.get(format!("{base}/login")).send().await.unwrap();
    let token = field(&form.text().await.unwrap(), "login_token");
    let response = client
        .post(format!("{base}/login"))
        .form(&[("login_token", &*token), ("name", name), ("secret", secret)])
        .send()
        .await
        .unwrap();
    let status = response.status();
    let retry_after = response
        .headers()
        .get("retry-after")
        .map(|v| v.to_str().unwrap().to_owned());
    (status, retry_after, response.text().await.unwrap())
}

#[tokio::test]
async fn one_address_trying_name_after_name_is_refused_with_a_reason_and_retry_after() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let long = "n".repeat(60 * 1024);
    for n in 0..20 {
        let (status, retry_after, _) = sign_in(&base, &format!("{n}-{long}"), "guess").await;
        assert_eq!(status, StatusCode::UNAUTHORIZED, "attempt {n}");
        assert_eq!(retry_after, None);
    }
    let (status, retry_after, page) = sign_in(&base, "admin", ADMIN_PASSWORD).await;
    assert_eq!(status, StatusCode::TOO_MANY_REQUESTS);
    let seconds: u64 = retry_after.expect("Retry-After").parse().unwrap();
    assert!((1..=60).contains(&seconds), "{seconds}");
    assert!(
        page.contains(&format!(
            "Too many sign-in attempts from this device: wait {seconds} s, then try again."
        )),
        "{page}"
    );
    server.stop().await.unwrap();
}
