//! "Add a marker near (x, y)": once every marker of a close layout is touched, on a table the
//! wide layouts span, the advice says where a marker the layout does not have helps most; the
//! API and the capture screen add it (A1, append-only, with who and when), it is captured like
//! the layout's own and the fit uses it. Places off the work area or on a marker, methods with
//! fixed markers and stale screens are refused with their reason.

use reqwest::StatusCode;
use serde_json::{Value, json};

use crate::common::api::{Api, assert_problem, capture_at, create_session, set_target};
use crate::common::{self, CLOSE_FIVE_MM, field, signed_in};

async fn add(api: &Api, id: i64, x_mm: f64, y_mm: f64) -> common::api::Reply {
    api.post(
        &format!("/api/v1/sessions/{id}/markers"),
        json!({"x_mm": x_mm, "y_mm": y_mm}),
    )
    .await
}

fn names(view: &Value) -> Vec<&str> {
    view["markers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect()
}

#[tokio::test]
async fn the_advice_adds_a_marker_far_out_the_fit_uses_it_and_bad_places_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let browser = signed_in(&base).await;
    let api = Api::of_browser(&browser).await;
    let (id, _) = create_session(&api, "sim-1", "iso5-close", "added").await;
    for (name, robot) in &CLOSE_FIVE_MM[..3] {
        capture_at(&api, id, name, *robot).await;
    }
    // From the fourth touch: the layout's centre helps little, a marker at the far corner of
    // the table (where the wide layout's P3 lies) much more.
    let view = capture_at(&api, id, "P4", CLOSE_FIVE_MM[3].1).await;
    let advice = &view["advice"];
    assert_eq!(advice["action"], "add_marker", "{view}");
    let (x, y) = (
        advice["x_mm"].as_f64().unwrap(),
        advice["y_mm"].as_f64().unwrap(),
    );
    // The close layout spans 200 × 150 mm of the 600 × 400 mm the layouts span: the far corner.
    assert_eq!((x, y), (600.0, 400.0), "{advice}");
    assert!(
        advice["after"]["mean_mm"].as_f64().unwrap() < advice["now"]["mean_mm"].as_f64().unwrap()
    );
    let html = browser.get(&format!("/wizard/{id}/capture")).await.html;
    assert!(html.contains("data-action=\"add_marker\""), "{html}");
    assert!(
        html.contains(&format!("Add a marker near ({x:.0}, {y:.0}) mm")),
        "{html}"
    );

    // The layout's own P5 can still be captured; the advice stays.
    let view = capture_at(&api, id, "P5", CLOSE_FIVE_MM[4].1).await;
    assert_eq!(view["advice"]["action"], "add_marker", "{view}");

    // Refused: off the table (the margin the heat map draws round the layouts is not on it),
    // on a marker, not a number.
    for (x, y) in [(2000.0, 0.0), (620.0, 400.0), (300.0, -1.0)] {
        let off = add(&api, id, x, y).await;
        assert_problem(&off, StatusCode::UNPROCESSABLE_ENTITY, "outside_work_area");
    }
    let near = add(&api, id, 210.0, 150.0).await;
    assert_problem(&near, StatusCode::UNPROCESSABLE_ENTITY, "too_close");
    assert!(
        near.json["detail"]
            .as_str()
            .unwrap()
            .contains("10.0 mm from P3"),
        "{}",
        near.json
    );
    let text = api
        .post(
            &format!("/api/v1/sessions/{id}/markers"),
            json!({"x_mm": "far", "y_mm": 1}),
        )
        .await;
    assert!(text.status.is_client_error(), "{}", text.json);

    // Added: A1, the last marker, the next to capture; then captured and fitted.
    let added = add(&api, id, x, y).await;
    assert_eq!(added.status, StatusCode::CREATED, "{}", added.json);
    assert_eq!(names(&added.json), ["P1", "P2", "P3", "P4", "P5", "A1"]);
    let a1 = &added.json["markers"][5];
    assert_eq!(a1["added"], true);
    assert_eq!(added.json["markers"][0]["added"], false);
    assert_eq!(a1["user_mm"], json!([x, y, 0.0]));
    assert_eq!(added.json["next_marker"], "A1");
    let view = capture_at(&api, id, "A1", [x, y, 0.0]).await;
    assert_eq!(view["markers"][5]["touches"], 1, "{view}");
    // A second marker goes elsewhere and is A2; the same place again is too close to A1.
    assert_problem(
        &add(&api, id, x, y).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "too_close",
    );
    let second = add(&api, id, 0.0, 400.0).await;
    assert_eq!(second.status, StatusCode::CREATED, "{}", second.json);
    assert_eq!(names(&second.json)[6], "A2");
    capture_at(&api, id, "A2", [0.0, 400.0, 0.0]).await;
    let solved = api
        .post(&format!("/api/v1/sessions/{id}/solve"), json!({}))
        .await;
    assert_eq!(solved.status, StatusCode::OK, "{}", solved.json);
    let residuals = solved.json["solution"]["quality"]["residuals_mm"]
        .as_array()
        .unwrap();
    assert_eq!(residuals.len(), 7, "{}", solved.json);

    // The markers stay after a restart, and nothing is added once the session left Capture.
    server.stop().await.unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let api = Api::of_browser(&signed_in(&base).await).await;
    let view = api.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(names(&view.json).len(), 7, "{}", view.json);
    assert_problem(
        &add(&api, id, 400.0, 300.0).await,
        StatusCode::CONFLICT,
        "wrong_step",
    );

    // Three points are the pendant method: exactly its three markers.
    let discarded = api
        .post(&format!("/api/v1/sessions/{id}/discard"), json!({}))
        .await;
    assert_eq!(discarded.status, StatusCode::OK, "{}", discarded.json);
    let (three, _) = create_session(&api, "sim-1", "three-point", "three").await;
    assert_problem(
        &add(&api, three, 400.0, 300.0).await,
        StatusCode::UNPROCESSABLE_ENTITY,
        "fixed_markers",
    );
    server.stop().await.unwrap();
}

#[tokio::test]
async fn the_capture_screen_adds_the_advised_marker_and_a_stale_screen_is_told_what_changed() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let tablet = signed_in(&base).await;
    // A target no touch reaches: the last marker does not compute at once, the advice shows.
    let api = Api::of_browser(&tablet).await;
    set_target(&api, 0.001).await;
    let id = tablet.start_session("iso5-close", "by-screen").await;
    tablet.action(id, "placement").await;
    for (name, _) in &CLOSE_FIVE_MM {
        tablet.guide_and_capture(id, name, name).await;
    }
    let screen = tablet.get(&format!("/wizard/{id}/capture")).await;
    assert!(
        screen.html.contains("data-action=\"add_marker\""),
        "{}",
        screen.html
    );
    let (csrf, revision) = (field(&screen.html, "csrf"), field(&screen.html, "revision"));
    let (x, y) = (field(&screen.html, "x"), field(&screen.html, "y"));

    // A typed comma is a decimal point; a bad number is refused on the screen.
    let bad = tablet
        .post(
            &format!("/wizard/{id}/markers"),
            &[
                ("csrf", &csrf),
                ("revision", &revision),
                ("x", "far"),
                ("y", &y),
            ],
        )
        .await;
    assert_eq!(bad.status, StatusCode::BAD_REQUEST, "{}", bad.html);
    assert!(bad.html.contains("is not a number of mm"), "{}", bad.html);

    // The operator placed it 4.5 mm off the advised place and typed where it is.
    let typed_x = format!("{},5", x.parse::<f64>().unwrap() - 5.0);
    let added = tablet
        .post(
            &format!("/wizard/{id}/markers"),
            &[
                ("csrf", &csrf),
                ("revision", &revision),
                ("x", &typed_x),
                ("y", &y),
            ],
        )
        .await;
    assert_eq!(added.status, StatusCode::OK, "{}", added.html);
    assert!(added.url.ends_with("capture?marker=A1"), "{}", added.url);
    assert!(
        added.html.contains("data-testid=\"row-A1\""),
        "{}",
        added.html
    );
    assert!(added.html.contains("data-marker=\"A1\""), "{}", added.html);

    // The same form again, from a second tablet's older screen: refused with what changed.
    let stale = tablet
        .post(
            &format!("/wizard/{id}/markers"),
            &[
                ("csrf", &csrf),
                ("revision", &revision),
                ("x", "0"),
                ("y", "400"),
            ],
        )
        .await;
    assert_eq!(stale.status, StatusCode::OK, "{}", stale.html);
    assert!(
        stale.html.contains("marker A1 was added on another screen"),
        "{}",
        stale.html
    );
    assert!(
        !stale.html.contains("data-testid=\"row-A2\""),
        "{}",
        stale.html
    );

    // Guided to and captured on the simulator like any marker; the frame is computed with it.
    let captured = tablet.guide_and_capture(id, "A1", "A1").await;
    assert_eq!(captured.status, StatusCode::OK, "{}", captured.html);
    let view = api.get(&format!("/api/v1/sessions/{id}")).await;
    let a1 = &view.json["markers"][5];
    assert_eq!(a1["touches"], 1, "{}", view.json);
    let expected_x = x.parse::<f64>().unwrap() - 4.5;
    assert!(
        (a1["user_mm"][0].as_f64().unwrap() - expected_x).abs() < 1e-9,
        "{a1}"
    );
    server.stop().await.unwrap();
}

/// A frame check lists the station's check marker beside the session's markers: an added
/// marker never takes its name.
#[tokio::test]
async fn an_added_marker_does_not_take_the_stations_check_marker_name() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let browser = signed_in(&base).await;
    let csrf = browser.csrf().await;
    let saved = browser
        .post(
            "/stations/station-1/checks",
            &[
                ("csrf", csrf.as_str()),
                ("marker", "A1"),
                ("x", "300"),
                ("y", "300"),
                ("z", "0"),
                ("tolerance", "0.5"),
            ],
        )
        .await;
    assert!(saved.html.contains("value=\"A1\""), "{}", saved.html);
    let api = Api::of_browser(&browser).await;
    let (id, _) = create_session(&api, "sim-1", "iso5-close", "check-name").await;
    let added = add(&api, id, 600.0, 400.0).await;
    assert_eq!(added.status, StatusCode::CREATED, "{}", added.json);
    assert_eq!(names(&added.json)[5], "A2", "{}", added.json);
    server.stop().await.unwrap();
}
