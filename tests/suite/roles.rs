//! Each role's rule is decided once and holds on the pages and the API alike: the history and
//! the frames are the supervisor's (an operator's login reads neither, as the pages refuse
//! it), `/metrics` is for machines (a token, never a browser's login), and an operator sees
//! and changes only the sessions they started (a supervisor any, on the record).

use crate::common::api::{Api, assert_problem, create_token};
use crate::common::{self, Browser, field, signed_in};
use reqwest::StatusCode;
use serde_json::json;

async fn operator(base: &str, store: &uframe::store::Store, name: &str) -> Browser {
    let hash = uframe::auth::hash_secret("operator-password").unwrap();
    store
        .create_user(name, uframe::kinds::Role::Operator, &hash, None, None)
        .await
        .unwrap();
    let browser = Browser::new(base);
    browser.login(name, "operator-password").await;
    browser
}

#[tokio::test]
async fn an_operator_reads_on_the_api_what_the_pages_show_an_operator() {
    let dir = tempfile::tempdir().unwrap();
    let db = common::db_path(&dir);
    let (server, base) = common::start_on_simulator(&db).await;
    let store = uframe::store::Store::open(&db).await.unwrap();
    let olga = operator(&base, &store, "olga").await;
    let olga_api = Api::of_browser(&olga).await;
    for (page, api) in [
        ("/history", "/api/v1/sessions"),
        ("/drift", "/api/v1/frames"),
    ] {
        assert_eq!(olga.get(page).await.status, StatusCode::FORBIDDEN, "{page}");
        assert_problem(&olga_api.get(api).await, StatusCode::FORBIDDEN, "forbidden");
    }
    // The catalog and the computations stay open to every login.
    assert_eq!(olga_api.get("/api/v1/robots").await.status, StatusCode::OK);

    // /metrics: a token, never a login (not even the admin's).
    let admin = signed_in(&base).await;
    let admin_api = Api::of_browser(&admin).await;
    let refused = admin_api.get("/metrics").await;
    assert_problem(&refused, StatusCode::UNAUTHORIZED, "unauthorized");
    assert!(
        refused.json["detail"]
            .as_str()
            .unwrap()
            .contains("for machines"),
        "{}",
        refused.json
    );
    let token = create_token(&admin, "scraper", "read").await;
    let scraped = Api::new(&base, Some(&token)).get("/metrics").await;
    assert_eq!(scraped.status, StatusCode::OK);
    server.stop().await.unwrap();
}

#[tokio::test]
async fn an_operator_cannot_change_another_operators_session() {
    let dir = tempfile::tempdir().unwrap();
    let db = common::db_path(&dir);
    let (server, base) = common::start_on_simulator(&db).await;
    let store = uframe::store::Store::open(&db).await.unwrap();
    let olga = operator(&base, &store, "olga").await;
    let otto = operator(&base, &store, "otto").await;
    let id = olga.start_session("iso5-close", "table-A").await;
    olga.action(id, "placement").await;

    // Otto sees whose it is, and cannot capture, finish or discard it: page and API.
    let page = otto.get(&format!("/wizard/{id}/capture")).await;
    let csrf = field(&page.html, "csrf");
    let revision = field(&page.html, "revision");
    let refused = otto
        .post(
            &format!("/wizard/{id}/capture"),
            &[
                ("csrf", &csrf),
                ("revision", &revision),
                ("marker", "P1"),
                ("x", "1"),
                ("y", "2"),
                ("z", "3"),
            ],
        )
        .await;
    assert_eq!(refused.status, StatusCode::FORBIDDEN, "{}", refused.html);
    assert!(
        refused
            .html
            .contains("only olga or a supervisor can see or change it"),
        "{}",
        refused.html
    );
    let discard = otto
        .post(
            &format!("/wizard/{id}/discard"),
            &[("csrf", &csrf), ("revision", &revision)],
        )
        .await;
    assert_eq!(discard.status, StatusCode::FORBIDDEN, "{}", discard.html);
    let otto_api = Api::of_browser(&otto).await;
    for reply in [
        otto_api.get(&format!("/api/v1/sessions/{id}")).await,
        otto_api
            .post(
                &format!("/api/v1/sessions/{id}/captures"),
                json!({"marker": "P1", "robot": [1.0, 2.0, 3.0]}),
            )
            .await,
        otto_api
            .post(&format!("/api/v1/sessions/{id}/discard"), json!({}))
            .await,
    ] {
        assert_problem(&reply, StatusCode::FORBIDDEN, "not_your_session");
    }

    // Olga goes on; a supervisor may step in, and the history says who did what.
    let own = olga
        .post(
            &format!("/wizard/{id}/capture"),
            &[
                ("csrf", &olga.csrf().await),
                ("revision", &revision),
                ("marker", "P1"),
                ("x", "1"),
                ("y", "2"),
                ("z", "3"),
            ],
        )
        .await;
    assert!(own.html.contains("1 of 5"), "{}", own.html);
    let admin = signed_in(&base).await;
    let token = create_token(&admin, "mes", "write").await;
    let discarded = Api::new(&base, Some(&token))
        .post(&format!("/api/v1/sessions/{id}/discard"), json!({}))
        .await;
    assert_eq!(discarded.status, StatusCode::OK, "{}", discarded.json);
    server.stop().await.unwrap();
}
