//! Issue 16 on the simulator through the API: a frame checked in one touch passes while the
//! table is untouched; after a 2 mm bump in user +X it fails with the deviation along +X; the
//! re-teach that follows predicts every marker from the old frame within the bump and ends at
//! a frame that matches the simulator's new truth. A bump survives a restart.

use nalgebra::Vector3;
use reqwest::StatusCode;
use serde_json::{Value, json};

use crate::common::api::{Api, accept_guided, assert_problem, create_session, writer};
use crate::common::{self, FIVE, signed_in};

fn vec3(v: &Value) -> Vector3<f64> {
    Vector3::from_fn(|i, _| v[i].as_f64().expect("a number of mm"))
}

/// Guides the simulated tip onto `marker` and checks frame `frame` there.
async fn check_at(api: &Api, frame: i64, marker: &str) -> Value {
    let guided = api
        .post(
            &format!("/api/v1/frames/{frame}/checks/sim/guide"),
            json!({"marker": marker}),
        )
        .await;
    assert_eq!(guided.status, StatusCode::OK, "{}", guided.json);
    let checked = api
        .post(
            &format!("/api/v1/frames/{frame}/checks"),
            json!({"marker": marker}),
        )
        .await;
    assert_eq!(checked.status, StatusCode::CREATED, "{}", checked.json);
    checked.json
}

#[tokio::test]
async fn a_bump_fails_the_check_and_the_reteach_finds_the_new_table() {
    let dir = tempfile::tempdir().unwrap();
    let database = common::db_path(&dir);
    let mut settings = common::settings(&database);
    settings.robots[0].sim.time_scale = 0.0;
    let (server, base, fleet) = common::start_with(settings.clone()).await;
    let api = writer(&base).await;
    let frame = accept_guided(&api, "iso5-close", "table-A").await;

    let passed = check_at(&api, frame, "P5").await;
    let tolerance = passed["tolerance_mm"].as_f64().unwrap();
    assert!((tolerance - 0.24).abs() < 1e-9, "3 × 0.08 mm: {passed}");
    assert_eq!(passed["passed"], true, "{passed}");
    println!(
        "untouched: deviation {:.3} mm (tolerance {tolerance:.2} mm)",
        passed["deviation_mm"].as_f64().unwrap()
    );

    let bumped = api
        .post("/api/v1/robots/sim-1/sim/bumps", json!({"dx_mm": 2.0}))
        .await;
    assert_eq!(bumped.status, StatusCode::CREATED, "{}", bumped.json);
    let failed = check_at(&api, frame, "P2").await;
    assert_eq!(failed["passed"], false, "{failed}");
    let d = vec3(&failed["deviation_user_mm"]);
    println!(
        "after a 2 mm bump in +X: deviation dx {:.3}, dy {:.3}, dz {:.3} mm",
        d.x, d.y, d.z
    );
    assert!((d.x - 2.0).abs() < 0.2, "along user +X: {d:?}");
    assert!(d.y.abs() < 0.2 && d.z.abs() < 0.2, "nothing across: {d:?}");
    let listed = api.get(&format!("/api/v1/frames/{frame}/checks")).await;
    assert_eq!(listed.json.as_array().unwrap().len(), 2, "{}", listed.json);
    assert_eq!(listed.json[0]["id"], failed["id"], "newest first");

    // The re-teach: every marker predicted from the old frame before the first capture,
    // within the bump of where the tip finds it.
    let (id, created) = create_session(&api, "sim-1", "iso5-close", "table-A").await;
    let predicted: Vec<Vector3<f64>> = created["markers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| vec3(&m["predicted_robot_mm"]))
        .collect();
    assert_eq!(predicted.len(), 5, "{created}");
    let mut worst_prediction_mm: f64 = 0.0;
    for (marker, prediction) in FIVE.iter().zip(&predicted) {
        let guided = api
            .post(
                &format!("/api/v1/sessions/{id}/sim/guide"),
                json!({"marker": marker}),
            )
            .await;
        let off = (vec3(&guided.json["tcp_mm"]) - prediction).norm();
        worst_prediction_mm = worst_prediction_mm.max(off);
        assert!(off < 2.0 + 0.3, "{marker} predicted {off:.2} mm off");
        let captured = api
            .post(
                &format!("/api/v1/sessions/{id}/captures"),
                json!({"marker": marker}),
            )
            .await;
        assert_eq!(captured.status, StatusCode::CREATED, "{}", captured.json);
    }
    let solved = api
        .post(&format!("/api/v1/sessions/{id}/solve"), json!({}))
        .await;
    assert_eq!(solved.status, StatusCode::OK, "{}", solved.json);
    let verdict = &solved.json["verdict"];
    assert_ne!(verdict["level"], "red", "{verdict}");
    let accepted = api
        .post(&format!("/api/v1/sessions/{id}/accept"), json!({}))
        .await;
    assert_eq!(accepted.status, StatusCode::CREATED, "{}", accepted.json);
    let truth = fleet.get("sim-1").unwrap().backend.sim().unwrap().truth();
    let m = &accepted.json["matrix"];
    let at = |r: usize, c: usize| m[r][c].as_f64().unwrap();
    let layout = uframe::layouts::builtin_named("iso5-close").unwrap();
    let worst_truth_mm = layout
        .markers
        .iter()
        .map(|marker| {
            let u = marker.user_mm();
            let fitted = Vector3::from_fn(|r, _| {
                at(r, 0) * u.x + at(r, 1) * u.y + at(r, 2) * u.z + at(r, 3)
            });
            (fitted - (truth.rotation * u + truth.translation_mm)).norm()
        })
        .fold(0.0, f64::max);
    let expected_mm = verdict["expected_error_mm"].as_f64().unwrap();
    println!(
        "re-teach: worst prediction {worst_prediction_mm:.2} mm from the tip, accepted frame \
         {worst_truth_mm:.3} mm from the new truth (verdict {}: expected error {expected_mm:.3} mm)",
        verdict["level"]
    );
    // The fit meets the new table as well as its verdict says, with the arm's own
    // absolute-accuracy error (0.2 mm per metre) on top, which no touch can see.
    assert!(worst_truth_mm < 3.0 * expected_mm + 0.3, "{worst_truth_mm}");
    let rechecked = check_at(&api, accepted.json["id"].as_i64().unwrap(), "P3").await;
    assert_eq!(rechecked["passed"], true, "{rechecked}");

    // After a restart the simulated table is where the bump left it.
    let before = truth.translation_mm;
    server.stop().await.unwrap();
    let (server, _, fleet) = common::start_with(settings).await;
    let after = fleet.get("sim-1").unwrap().backend.sim().unwrap().truth();
    assert!((after.translation_mm - before).norm() < 1e-9);
    server.stop().await.unwrap();
}

#[tokio::test]
async fn checks_and_bumps_refuse_what_they_cannot_do() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let api = writer(&base).await;
    let frame = accept_guided(&api, "iso5-close", "table-A").await;

    let unknown = api
        .post(
            &format!("/api/v1/frames/{frame}/checks"),
            json!({"marker": "P9"}),
        )
        .await;
    assert_problem(&unknown, StatusCode::UNPROCESSABLE_ENTITY, "unknown_marker");
    let missing = api
        .post("/api/v1/frames/999/checks", json!({"marker": "P1"}))
        .await;
    assert_problem(&missing, StatusCode::NOT_FOUND, "frame_not_found");
    let too_far = api
        .post("/api/v1/robots/sim-1/sim/bumps", json!({"dx_mm": 80.0}))
        .await;
    assert_problem(&too_far, StatusCode::UNPROCESSABLE_ENTITY, "bad_bump");
    let nothing = api.post("/api/v1/robots/sim-1/sim/bumps", json!({})).await;
    assert_problem(&nothing, StatusCode::UNPROCESSABLE_ENTITY, "bad_bump");
    let none = api.get("/api/v1/robots/sim-1/sim/bumps").await;
    assert_eq!(none.json, json!([]), "refused bumps are not stored");

    // A measured point sent with the request: 1 mm along user −Y is 1 mm off.
    let view = api.get(&format!("/api/v1/frames/{frame}")).await;
    let m = &view.json["matrix"];
    let at = |r: usize, c: usize| m[r][c].as_f64().unwrap();
    let p1 = [0.0, 0.0, 0.0];
    let off = Vector3::from_fn(|r, _| at(r, 3) - at(r, 1));
    let sent = api
        .post(
            &format!("/api/v1/frames/{frame}/checks"),
            json!({"marker": "P1", "robot_mm": [off.x, off.y, off.z]}),
        )
        .await;
    assert_eq!(sent.status, StatusCode::CREATED, "{}", sent.json);
    let d = vec3(&sent.json["deviation_user_mm"]);
    assert!((d - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-6, "{d:?}");
    assert_eq!(sent.json["source"], "manual");
    assert_eq!(sent.json["user_mm"], json!(p1));

    // A check holds the robot: not while a session is open on it.
    let (id, _) = create_session(&api, "sim-1", "iso5-close", "table-B").await;
    let busy = api
        .post(
            &format!("/api/v1/frames/{frame}/checks"),
            json!({"marker": "P1"}),
        )
        .await;
    assert_problem(&busy, StatusCode::CONFLICT, "robot_in_use");
    api.post(&format!("/api/v1/sessions/{id}/discard"), json!({}))
        .await;
    server.stop().await.unwrap();
}

/// The pages: "Check frame" from the home screen, the check screen's guide and check, the
/// result with its deviation, a bump from the robot's page, the failed check offering the
/// re-teach, and the check shown on the frame page, `/history`, `/drift` and `/times`.
#[tokio::test]
async fn the_check_pages_from_home_to_reteach() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let api = writer(&base).await;
    let frame = accept_guided(&api, "iso5-close", "table-A").await;
    let browser = signed_in(&base).await;

    let home = browser.get("/").await;
    assert!(home.html.contains("href=\"/checks/new\""), "{}", home.html);
    let pick = browser.get("/checks/new").await;
    assert!(
        pick.html
            .contains(&format!("data-testid=\"check-frame-{frame}\"")),
        "{}",
        pick.html
    );
    let screen = browser.get(&format!("/frames/{frame}/check")).await;
    assert_eq!(screen.status, StatusCode::OK, "{}", screen.html);
    assert!(screen.html.contains("0.24 mm"), "{}", screen.html);
    let csrf = common::field(&screen.html, "csrf");
    let opened = common::field(&screen.html, "opened_at");
    let p5 = [
        ("csrf", csrf.as_str()),
        ("marker", "P5"),
        ("opened_at", opened.as_str()),
    ];
    let guided = browser
        .post(&format!("/frames/{frame}/check/guide"), &p5)
        .await;
    assert!(
        guided.html.contains("data-testid=\"guided\""),
        "{}",
        guided.html
    );
    let passed = browser.post(&format!("/frames/{frame}/check"), &p5).await;
    assert!(passed.url.contains("/checks/"), "{}", passed.url);
    assert!(
        passed.html.contains("data-passed=\"true\""),
        "{}",
        passed.html
    );
    assert!(!passed.html.contains("data-testid=\"reteach\""));

    let frame_page = browser.get(&format!("/frames/{frame}")).await;
    assert!(frame_page.html.contains("href=\"/robots/sim-1\""));
    let robot = browser.get("/robots/sim-1").await;
    let bumped = browser
        .post(
            "/robots/sim-1/sim/bump",
            &[
                ("csrf", common::field(&robot.html, "csrf").as_str()),
                ("dx", "0"),
                ("dy", "2,0"),
                ("dz", ""),
                ("rz", "0"),
                ("rx", "0"),
                ("ry", "0"),
            ],
        )
        .await;
    assert!(
        bumped.html.contains("data-testid=\"bumps\""),
        "{}",
        bumped.html
    );
    assert!(bumped.html.contains("+2.00"), "{}", bumped.html);
    let refused = browser
        .post(
            "/robots/sim-1/sim/bump",
            &[("csrf", csrf.as_str()), ("dx", "two")],
        )
        .await;
    assert_eq!(refused.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(
        refused.html.contains("must be a number, not &#34;two&#34;"),
        "{}",
        refused.html
    );

    browser
        .post(
            &format!("/frames/{frame}/check/guide"),
            &[("csrf", csrf.as_str()), ("marker", "P3"), ("opened_at", "")],
        )
        .await;
    let failed = browser
        .post(
            &format!("/frames/{frame}/check"),
            &[("csrf", csrf.as_str()), ("marker", "P3"), ("opened_at", "")],
        )
        .await;
    assert!(
        failed.html.contains("data-passed=\"false\""),
        "{}",
        failed.html
    );
    assert!(failed.html.contains("data-testid=\"calibration-due\""));
    let dy = failed
        .html
        .split("data-testid=\"deviation-dy\">")
        .nth(1)
        .unwrap();
    assert!(dy.starts_with("+1.") || dy.starts_with("+2."), "{dy}");

    let frame_page = browser.get(&format!("/frames/{frame}")).await;
    assert_eq!(
        frame_page.html.matches("<tr data-testid=\"check-").count(),
        2
    );
    assert!(frame_page.html.contains("fail: moved or bumped"));
    let history = browser.get("/history").await;
    assert!(
        history.html.contains("data-testid=\"history-checks\""),
        "{}",
        history.html
    );
    let drift = browser.get("/drift").await;
    assert!(
        drift.html.contains("data-testid=\"failed-checks\""),
        "{}",
        drift.html
    );
    assert!(
        drift.html.contains("the newest check failed"),
        "{}",
        drift.html
    );
    let times = browser.get("/times").await;
    assert!(
        times.html.contains("data-testid=\"check-count\">2<"),
        "{}",
        times.html
    );
    assert!(
        times.html.contains("data-testid=\"check-failed\">1<"),
        "{}",
        times.html
    );

    // A station's own check marker, with its tolerance.
    let settings = browser.get("/stations/station-1/checks").await;
    assert_eq!(settings.status, StatusCode::OK, "{}", settings.html);
    let saved = browser
        .post(
            "/stations/station-1/checks",
            &[
                ("csrf", csrf.as_str()),
                ("marker", "C1"),
                ("x", "100"),
                ("y", "40"),
                ("z", "0"),
                ("tolerance", "0.5"),
            ],
        )
        .await;
    assert!(saved.html.contains("value=\"C1\""), "{}", saved.html);
    let screen = browser.get(&format!("/frames/{frame}/check")).await;
    assert!(
        screen.html.contains("data-testid=\"check-C1\""),
        "{}",
        screen.html
    );
    assert!(screen.html.contains("0.50 mm"), "{}", screen.html);
    // A check at the station's own marker says nothing of where the layout's markers are, so
    // its re-teach starts at placement.
    let at_c1 = [("csrf", csrf.as_str()), ("marker", "C1"), ("opened_at", "")];
    browser
        .post(&format!("/frames/{frame}/check/guide"), &at_c1)
        .await;
    let c1 = browser
        .post(&format!("/frames/{frame}/check"), &at_c1)
        .await;
    assert!(c1.html.contains("data-passed=\"false\""), "{}", c1.html);
    assert!(c1.html.contains("data-testid=\"reteach\""), "{}", c1.html);
    assert!(!c1.html.contains("name=\"placed\""), "{}", c1.html);

    // Re-teach at once from the check at P3: the same robot, station, frame name and layout,
    // and the markers where the check found them, so it starts at the first capture.
    assert!(failed.html.contains("name=\"layout\" value=\"iso5-close\""));
    assert!(failed.html.contains("name=\"placed\" value=\"true\""));
    let reteach = browser
        .post(
            "/wizard",
            &[
                ("csrf", csrf.as_str()),
                ("robot", "sim-1"),
                ("station", "station-1"),
                ("frame_name", "table-A"),
                ("layout", "iso5-close"),
                ("opened_at", ""),
                ("placed", "true"),
            ],
        )
        .await;
    assert!(reteach.url.ends_with("/capture"), "{}", reteach.url);
    assert!(
        reteach.html.contains("data-testid=\"predicted\""),
        "{}",
        reteach.html
    );
    server.stop().await.unwrap();
}

/// A re-teach where the robot can move: after placement and after each capture the robot
/// approaches the next marker by itself, to its approach height above the prediction.
#[tokio::test]
async fn in_a_reteach_the_robot_approaches_each_next_marker() {
    let dir = tempfile::tempdir().unwrap();
    let mut settings = common::settings(&common::db_path(&dir));
    settings.robots[0].sim.time_scale = 0.0;
    let (server, base, fleet) = common::start_with(settings).await;
    let api = writer(&base).await;
    accept_guided(&api, "iso5-close", "table-A").await;
    let robot = fleet.get("sim-1").unwrap().backend.clone();
    let height = 20.0;

    let browser = signed_in(&base).await;
    let id = browser.start_session("iso5-close", "table-A").await;
    let predicted = |session: &Value, marker: &str| {
        let m = session["markers"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["name"] == marker)
            .unwrap()
            .clone();
        vec3(&m["predicted_robot_mm"])
    };
    let capture = browser.action(id, "placement").await;
    assert!(capture.url.ends_with("/capture"), "{}", capture.url);
    for (i, marker) in FIVE.iter().enumerate() {
        let session = api.get(&format!("/api/v1/sessions/{id}")).await.json;
        let above = predicted(&session, marker);
        let tcp = robot.tcp().await.unwrap().position_mm;
        let lift = tcp - above;
        assert!(
            (lift.z - height).abs() < 0.5 && lift.xy().norm() < 0.5,
            "before {marker}: {lift:?} from its prediction"
        );
        let page = browser.guide_and_capture(id, marker, marker).await;
        assert_eq!(page.status, StatusCode::OK, "{}", page.html);
        if i + 1 < FIVE.len() {
            let count = format!("{} of 5", i + 1);
            assert!(page.html.contains(&count), "{}", page.html);
        } else {
            assert!(page.url.ends_with("/result"), "{}", page.url);
        }
    }
    server.stop().await.unwrap();
}

/// A lost connection stops the approach where it is; the capture screen says what to do.
#[tokio::test]
async fn a_lost_connection_stops_the_approach() {
    let dir = tempfile::tempdir().unwrap();
    let mut robot_settings = uframe::config::RobotSettings::default_sim();
    robot_settings.sim.time_scale = 0.0;
    let sim =
        std::sync::Arc::new(uframe::robot::sim::SimRobot::new(robot_settings.sim.clone()).unwrap());
    let fleet = uframe::fleet::Fleet::new([uframe::fleet::FleetRobot {
        settings: robot_settings,
        backend: sim.clone(),
    }]);
    let server = uframe::server::start(common::settings(&common::db_path(&dir)), fleet)
        .await
        .unwrap();
    let base = format!("http://{}", server.addr);
    let api = writer(&base).await;
    accept_guided(&api, "iso5-close", "table-A").await;
    let browser = signed_in(&base).await;
    let id = browser.start_session("iso5-close", "table-A").await;
    sim.set_connected(false);
    let capture = browser.action(id, "placement").await;
    assert_eq!(
        capture.status,
        StatusCode::SERVICE_UNAVAILABLE,
        "{}",
        capture.html
    );
    assert!(
        capture.html.contains("The robot stopped on its way to P1"),
        "{}",
        capture.html
    );
    assert!(capture.html.contains("Guide the tip onto P1 by hand"));
    let session = api.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(session.json["step"], "capture", "placement was confirmed");
    server.stop().await.unwrap();
}
