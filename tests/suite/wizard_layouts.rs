//! Custom layouts: a supervisor defines one on the layouts page, operators then start a
//! calibration with it; a layout that cannot give a frame is refused with the reason, keeping
//! what was typed.

use crate::common::{self, Browser, signed_in};
use reqwest::StatusCode;
use uframe::auth::hash_secret;
use uframe::kinds::Role;
use uframe::store::Store;

#[tokio::test]
async fn a_supervisor_defines_a_layout_and_an_operator_uses_it() {
    let dir = tempfile::tempdir().unwrap();
    let db = common::db_path(&dir);
    let (server, base) = common::start_on_simulator(&db).await;
    let store = Store::open(&db).await.unwrap();
    let hash = hash_secret("operator-password").unwrap();
    store
        .create_user("olga", Role::Operator, &hash, None, None)
        .await
        .unwrap();

    let admin = signed_in(&base).await;
    let csrf = field_csrf(&admin).await;
    let markers = "P1 0 0\nP2 300 0 12.5\nP3 300 200\nP4 0 200\n";
    let created = admin
        .post(
            "/layouts",
            &[
                ("csrf", &csrf),
                ("name", "fixture-B"),
                ("description", "Fixture B, 300 × 200 mm"),
                ("markers", markers),
            ],
        )
        .await;
    assert_eq!(created.status, StatusCode::OK, "{}", created.html);
    assert!(
        created.html.contains("data-testid=\"layout-fixture-B\""),
        "{}",
        created.html
    );
    assert!(created.html.contains("12.50"));

    // Refused: the reason on the page, the typed text kept, nothing stored.
    let refused = admin
        .post(
            "/layouts",
            &[
                ("csrf", &csrf),
                ("name", "line"),
                ("markers", "P1 0 0\nP2 100 0\nP3 200 0.5"),
            ],
        )
        .await;
    assert_eq!(refused.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(
        refused.html.contains("lie almost on one line"),
        "{}",
        refused.html
    );
    assert!(refused.html.contains("P3 200 0.5"));
    assert!(!refused.html.contains("data-testid=\"layout-line\""));
    let taken = admin
        .post(
            "/layouts",
            &[("csrf", &csrf), ("name", "fixture-B"), ("markers", markers)],
        )
        .await;
    assert_eq!(taken.status, StatusCode::CONFLICT);
    assert!(taken.html.contains("exists already"));
    let forged = admin
        .post(
            "/layouts",
            &[("csrf", "forged"), ("name", "x"), ("markers", markers)],
        )
        .await;
    assert_eq!(forged.status, StatusCode::FORBIDDEN);

    // The operator sees it, may not define one, and calibrates with it.
    let operator = Browser::new(&base);
    operator.login("olga", "operator-password").await;
    let list = operator.get("/layouts").await;
    assert_eq!(list.status, StatusCode::OK);
    assert!(list.html.contains("fixture-B") && !list.html.contains("layout-create"));
    let op_csrf = field_csrf(&operator).await;
    let denied = operator
        .post(
            "/layouts",
            &[("csrf", &op_csrf), ("name", "mine"), ("markers", markers)],
        )
        .await;
    assert_eq!(denied.status, StatusCode::FORBIDDEN);
    let id = operator.start_session("fixture-B", "fixture-B").await;
    operator.action(id, "placement").await;
    for marker in ["P1", "P2", "P3", "P4"] {
        let page = operator.guide_and_capture(id, marker, marker).await;
        assert_eq!(page.status, StatusCode::OK, "{}", page.html);
    }
    let result = operator.action(id, "finish").await;
    assert!(
        result.html.contains("data-testid=\"verdict\""),
        "{}",
        result.html
    );
    server.stop().await.unwrap();
}

async fn field_csrf(browser: &Browser) -> String {
    common::field(&browser.get("/layouts").await.html, "csrf")
}
