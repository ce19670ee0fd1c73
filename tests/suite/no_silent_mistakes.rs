//! "No silent mistakes": a wrong frame never becomes active. One robot, one job (at most one
//! open calibration session per robot and no verification run beside it, the check and the
//! start as one step, so many clients on one robot never mix their captures), and captures
//! take the fit's limits.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use crate::common::api::{Api, assert_problem, guide_and_capture, until_stopped, writer};
use crate::common::{self, FIVE, signed_in};
use nalgebra::Vector3;
use reqwest::StatusCode;
use serde_json::{Value, json};

fn start_body(frame_name: &str) -> Value {
    json!({"robot": "sim-1", "station": "station-1", "frame_name": frame_name, "layout": "iso5-close"})
}

#[tokio::test]
async fn a_second_session_on_a_robot_is_refused_with_the_open_one_named() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let api = writer(&base).await;
    let first = api.post("/api/v1/sessions", start_body("table-A")).await;
    assert_eq!(first.status, StatusCode::CREATED, "{}", first.json);
    let id = first.json["id"].as_i64().unwrap();
    for marker in ["P1", "P2"] {
        api.post(
            &format!("/api/v1/sessions/{id}/sim/guide"),
            json!({"marker": marker}),
        )
        .await;
        let captured = api
            .post(
                &format!("/api/v1/sessions/{id}/captures"),
                json!({"marker": marker}),
            )
            .await;
        assert_eq!(captured.status, StatusCode::CREATED, "{}", captured.json);
    }

    // Another frame name on the same robot: still the same robot.
    let second = api.post("/api/v1/sessions", start_body("table-B")).await;
    assert_problem(&second, StatusCode::CONFLICT, "robot_in_use");
    let detail = second.json["detail"].as_str().unwrap();
    assert!(
        detail.contains(&format!("calibration session {id}")),
        "{detail}"
    );
    assert!(detail.contains("2 of 5 markers captured"), "{detail}");
    assert!(detail.contains("admin"), "{detail}");
    assert!(detail.contains("UTC"), "{detail}");

    // The same refusal on the wizard's Start page, with the same reason.
    let browser = signed_in(&base).await;
    let page = browser.submit_start("iso5-close", "table-C").await;
    assert_eq!(page.status, StatusCode::CONFLICT, "{}", page.html);
    assert!(
        page.html.contains("2 of 5 markers captured"),
        "{}",
        page.html
    );

    // Once the open session ends, the robot is free again.
    let discarded = api
        .post(&format!("/api/v1/sessions/{id}/discard"), json!({}))
        .await;
    assert_eq!(discarded.status, StatusCode::OK, "{}", discarded.json);
    let again = api.post("/api/v1/sessions", start_body("table-B")).await;
    assert_eq!(again.status, StatusCode::CREATED, "{}", again.json);
    server.stop().await.unwrap();
}

#[tokio::test]
async fn a_verification_run_and_a_session_never_share_a_robot() {
    let dir = tempfile::tempdir().unwrap();
    // A slow robot, so the run below is still going when the session is tried.
    let (server, base) = common::start_on_simulator_at(&common::db_path(&dir), 0.05).await;
    let api = writer(&base).await;
    let frame = calibrate(&api, "table-A").await.expect("a first frame");
    let frame_id = frame["id"].as_i64().unwrap();

    // An open session holds the robot: no verification run beside it.
    let open = api.post("/api/v1/sessions", start_body("table-B")).await;
    assert_eq!(open.status, StatusCode::CREATED, "{}", open.json);
    let session = open.json["id"].as_i64().unwrap();
    let run = api
        .post(
            &format!("/api/v1/frames/{frame_id}/verifications"),
            json!({"cycles": 2}),
        )
        .await;
    assert_problem(&run, StatusCode::CONFLICT, "robot_in_use");
    api.post(&format!("/api/v1/sessions/{session}/discard"), json!({}))
        .await;

    let run = api
        .post(
            &format!("/api/v1/frames/{frame_id}/verifications"),
            json!({"cycles": 30}),
        )
        .await;
    assert_eq!(run.status, StatusCode::ACCEPTED, "{}", run.json);
    let refused = api.post("/api/v1/sessions", start_body("table-B")).await;
    assert_problem(&refused, StatusCode::CONFLICT, "robot_busy");
    let detail = refused.json["detail"].as_str().unwrap();
    assert!(detail.contains("verification run"), "{detail}");
    server.stop().await.unwrap();
}

/// One client's calibration: `None` when the robot was taken (409), else the accepted frame
/// with the verdict it was accepted on; a red result is discarded, as the wizard requires.
async fn calibrate(api: &Api, frame_name: &str) -> Option<Value> {
    let created = api.post("/api/v1/sessions", start_body(frame_name)).await;
    if created.status == StatusCode::CONFLICT {
        assert!(
            matches!(created.code(), "robot_in_use" | "robot_busy"),
            "{}",
            created.json
        );
        return None;
    }
    assert_eq!(created.status, StatusCode::CREATED, "{}", created.json);
    let id = created.json["id"].as_i64().unwrap();
    guide_and_capture(api, id, &FIVE).await;
    let solved = api
        .post(&format!("/api/v1/sessions/{id}/solve"), json!({}))
        .await;
    assert_eq!(solved.status, StatusCode::OK, "{}", solved.json);
    if solved.json["verdict"]["level"] == "red" {
        let discarded = api
            .post(&format!("/api/v1/sessions/{id}/discard"), json!({}))
            .await;
        assert_eq!(discarded.status, StatusCode::OK, "{}", discarded.json);
        return Some(json!({"discarded": solved.json["verdict"]}));
    }
    let accepted = api
        .post(&format!("/api/v1/sessions/{id}/accept"), json!({}))
        .await;
    assert_eq!(accepted.status, StatusCode::CREATED, "{}", accepted.json);
    let mut frame = accepted.json;
    frame["verdict"] = solved.json["verdict"].clone();
    Some(frame)
}

/// 64 clients on one simulated robot (time_scale 0) for 20 s, each trying to calibrate and
/// backing off when the robot is taken: every accepted frame matches the simulator's truth,
/// where without the rule of one job per robot most of them were tens of millimetres off.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn many_clients_on_one_robot_accept_no_wrong_frame() {
    const CLIENTS: usize = 64;
    let dir = tempfile::tempdir().unwrap();
    let mut settings = common::settings(&common::db_path(&dir));
    settings.robots[0].sim.time_scale = 0.0;
    let (server, base, fleet) = common::start_with(settings).await;
    let api = Arc::new(writer(&base).await);
    let refused = Arc::new(AtomicUsize::new(0));
    let deadline = Instant::now() + Duration::from_secs(20);
    let clients: Vec<_> = (0..CLIENTS)
        .map(|client| {
            let api = api.clone();
            let refused = refused.clone();
            tokio::spawn(async move {
                while Instant::now() < deadline {
                    match calibrate(&api, &format!("frame-{client}")).await {
                        Some(frame) => return Some(frame),
                        None => {
                            // As a client would: back off, spread out.
                            let n = refused.fetch_add(1, Ordering::Relaxed);
                            let wait = 20 + (n * 37 + client * 11) % 80;
                            tokio::time::sleep(Duration::from_millis(wait as u64)).await;
                        }
                    }
                }
                None
            })
        })
        .collect();
    let mut frames = Vec::new();
    let mut discarded = 0;
    for client in clients {
        match client.await.unwrap() {
            Some(outcome) if outcome.get("discarded").is_some() => discarded += 1,
            Some(frame) => frames.push(frame),
            None => {}
        }
    }
    let truth = fleet.get("sim-1").unwrap().backend.sim().unwrap().truth();
    let layout = uframe::layouts::builtin_named("iso5-close").unwrap();
    let mut worst_mm: f64 = 0.0;
    for frame in &frames {
        let m = &frame["matrix"];
        let at = |r: usize, c: usize| m[r][c].as_f64().unwrap();
        for marker in &layout.markers {
            let u = marker.user_mm();
            let fitted = Vector3::new(
                at(0, 0) * u.x + at(0, 1) * u.y + at(0, 2) * u.z + at(0, 3),
                at(1, 0) * u.x + at(1, 1) * u.y + at(1, 2) * u.z + at(1, 3),
                at(2, 0) * u.x + at(2, 1) * u.y + at(2, 2) * u.z + at(2, 3),
            );
            let true_mm = truth.rotation * u + truth.translation_mm;
            worst_mm = worst_mm.max((fitted - true_mm).norm());
        }
        assert_ne!(frame["verdict"]["level"], "red", "{frame}");
    }
    println!(
        "{CLIENTS} clients on one robot: {} sessions, {} accepted, {discarded} red and \
         discarded, {} starts refused (robot in use); worst accepted frame {worst_mm:.3} mm \
         from the simulator's truth",
        frames.len() + discarded,
        frames.len(),
        refused.load(Ordering::Relaxed),
    );
    assert!(
        frames.len() >= 2,
        "clients calibrated in turn: {}",
        frames.len()
    );
    // The five-point fit on the simulator is within a few tenths of a millimetre of the
    // truth (bowed table, centering error); a mixed-up frame is tens of millimetres off.
    assert!(worst_mm < 1.0, "an accepted frame is {worst_mm:.3} mm off");
    server.stop().await.unwrap();
}

/// A capture takes the limits the fit applies: 1e308 mm is refused when it is typed, with the
/// limit in the message, on the API and on the wizard's manual entry alike.
#[tokio::test]
async fn a_capture_beyond_the_coordinate_limit_is_refused_with_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let api = writer(&base).await;
    let created = api.post("/api/v1/sessions", start_body("table-A")).await;
    let id = created.json["id"].as_i64().unwrap();
    let refused = api
        .post(
            &format!("/api/v1/sessions/{id}/captures"),
            json!({"marker": "P1", "robot": [1e308, 0.0, 0.0]}),
        )
        .await;
    assert_problem(&refused, StatusCode::UNPROCESSABLE_ENTITY, "out_of_range");
    let detail = refused.json["detail"].as_str().unwrap();
    assert!(detail.contains("limit 100000 mm"), "{detail}");
    let session = api.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(session.json["next_marker"], "P1", "nothing was stored");
    api.post(&format!("/api/v1/sessions/{id}/discard"), json!({}))
        .await;

    // The wizard's manual entry: the same refusal, on the page.
    let browser = signed_in(&base).await;
    let id = browser.start_session("iso5-close", "table-B").await;
    browser.action(id, "placement").await;
    let csrf = browser.csrf().await;
    let page = browser
        .post(
            &format!("/wizard/{id}/capture"),
            &[
                ("csrf", csrf.as_str()),
                ("marker", "P1"),
                ("x", "1e308"),
                ("y", "0"),
                ("z", "0"),
            ],
        )
        .await;
    assert_eq!(
        page.status,
        StatusCode::UNPROCESSABLE_ENTITY,
        "{}",
        page.html
    );
    assert!(page.html.contains("limit 100000 mm"), "{}", page.html);
    server.stop().await.unwrap();
}

/// A session whose five manual captures give a red verdict: the table is where the layout
/// says, but P5 is 2 mm off, as a marker touched on its edge.
async fn red_session(api: &Api, frame_name: &str) -> i64 {
    let created = api.post("/api/v1/sessions", start_body(frame_name)).await;
    assert_eq!(created.status, StatusCode::CREATED, "{}", created.json);
    let id = created.json["id"].as_i64().unwrap();
    for marker in created.json["markers"].as_array().unwrap() {
        let name = marker["name"].as_str().unwrap();
        let u: Vec<f64> = marker["user_mm"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let off = if name == "P5" { 2.0 } else { 0.0 };
        let robot = [u[0] + 300.0, u[1] - 200.0, u[2] + 20.0 + off];
        let captured = api
            .post(
                &format!("/api/v1/sessions/{id}/captures"),
                json!({"marker": name, "robot": robot}),
            )
            .await;
        assert_eq!(captured.status, StatusCode::CREATED, "{}", captured.json);
    }
    let solved = api
        .post(&format!("/api/v1/sessions/{id}/solve"), json!({}))
        .await;
    assert_eq!(solved.json["verdict"]["level"], "red", "{}", solved.json);
    id
}

/// Red means "do not use": an operator cannot accept it, on the page or the API; a supervisor
/// can, only with a written reason, which the frame version keeps and shows.
#[tokio::test]
async fn a_red_result_is_never_accepted_without_a_supervisors_reason() {
    let dir = tempfile::tempdir().unwrap();
    let db = common::db_path(&dir);
    let (server, base) = common::start_on_simulator(&db).await;
    let store = uframe::store::Store::open(&db).await.unwrap();
    let hash = uframe::auth::hash_secret("operator-password").unwrap();
    store
        .create_user("olga", uframe::kinds::Role::Operator, &hash, None, None)
        .await
        .unwrap();
    let api = writer(&base).await;

    // The operator: no Accept button on the result screen, and a post refused with the reason.
    let olga = common::Browser::new(&base);
    olga.login("olga", "operator-password").await;
    let id = red_session(&Api::of_browser(&olga).await, "table-A").await;
    let result = olga.get(&format!("/wizard/{id}/result")).await;
    assert_eq!(result.status, StatusCode::OK, "{}", result.html);
    assert!(
        !result.html.contains("data-testid=\"accept\""),
        "{}",
        result.html
    );
    assert!(
        result.html.contains("data-testid=\"no-accept\""),
        "{}",
        result.html
    );
    let csrf = common::field(&result.html, "csrf");
    let refused = olga
        .post(&format!("/wizard/{id}/accept"), &[("csrf", csrf.as_str())])
        .await;
    assert_eq!(refused.status, StatusCode::CONFLICT, "{}", refused.html);
    assert!(refused.html.contains("red_verdict"), "{}", refused.html);
    assert!(refused.html.contains("cannot be accepted by an operator"));
    // The operator's browser on the API: the same refusal.
    let on_api = olga
        .client
        .post(format!("{base}/api/v1/sessions/{id}/accept"))
        .header("x-csrf-token", &csrf)
        .json(&json!({}))
        .send()
        .await
        .unwrap();
    assert_eq!(on_api.status(), StatusCode::CONFLICT);
    let problem: Value = on_api.json().await.unwrap();
    assert_eq!(problem["code"], "red_verdict", "{problem}");

    // A token acts for its admin: without a reason, 422; with one, the version keeps it.
    let no_reason = api
        .post(&format!("/api/v1/sessions/{id}/accept"), json!({}))
        .await;
    assert_problem(
        &no_reason,
        StatusCode::UNPROCESSABLE_ENTITY,
        "reason_needed",
    );
    let reason = "P5 sits on a raised fixture; checked by hand with a gauge";
    let accepted = api
        .post(
            &format!("/api/v1/sessions/{id}/accept"),
            json!({"reason": reason}),
        )
        .await;
    assert_eq!(accepted.status, StatusCode::CREATED, "{}", accepted.json);
    assert_eq!(accepted.json["red_override_reason"], reason);
    let frame_id = accepted.json["id"].as_i64().unwrap();
    let read = api.get(&format!("/api/v1/frames/{frame_id}")).await;
    assert_eq!(read.json["red_override_reason"], reason);
    let admin = signed_in(&base).await;
    let page = admin.get(&format!("/frames/{frame_id}")).await;
    assert!(
        page.html.contains("data-testid=\"red-override\""),
        "{}",
        page.html
    );
    assert!(page.html.contains("P5 sits on a raised fixture"));
    let history = admin.get(&format!("/history/{id}")).await;
    assert!(
        history.html.contains("data-testid=\"red-override\""),
        "{}",
        history.html
    );

    // A green result needs no reason, and keeps none.
    let green = calibrate(&api, "table-B").await.unwrap();
    if green.get("discarded").is_none() {
        assert!(green["red_override_reason"].is_null(), "{green}");
    }
    server.stop().await.unwrap();
}

/// Discard sits beside Accept and cannot be taken back: it asks first, and the session stays
/// open until the operator confirms.
#[tokio::test]
async fn discard_asks_for_confirmation_first() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let browser = signed_in(&base).await;
    let id = browser.start_session("iso5-close", "table-A").await;
    let ask = browser.get(&format!("/wizard/{id}/discard")).await;
    assert_eq!(ask.status, StatusCode::OK, "{}", ask.html);
    assert!(
        ask.html.contains("data-testid=\"confirm-discard\""),
        "{}",
        ask.html
    );
    assert!(ask.html.contains("Discard this calibration?"));
    let still = browser.get(&format!("/wizard/{id}")).await;
    assert!(
        still.url.ends_with("/placement"),
        "still open: {}",
        still.url
    );
    let done = browser.action(id, "discard").await;
    assert!(
        done.html.contains("discarded") || done.url.ends_with("/done"),
        "{}",
        done.url
    );
    // Asking again after the discard goes to the closing screen, not to a second question.
    let again = browser.get(&format!("/wizard/{id}/discard")).await;
    assert!(again.url.ends_with("/done"), "{}", again.url);
    server.stop().await.unwrap();
}

/// The simulated table keeps its markers across a restart, as a real one does: a frame
/// calibrated before the restart is verified after it, where the probe used to read the bare
/// table and the run ended at 0 samples.
#[tokio::test]
async fn a_frame_calibrated_before_a_restart_is_verified_after_it() {
    let dir = tempfile::tempdir().unwrap();
    let db = common::db_path(&dir);
    let (server, base) = common::start_on_simulator(&db).await;
    let frame = loop {
        let api = writer(&base).await;
        match calibrate(&api, "table-A").await {
            Some(frame) if frame.get("discarded").is_none() => break frame,
            _ => continue,
        }
    };
    server.stop().await.unwrap();

    let (server, base) = common::start_on_simulator(&db).await;
    let api = writer(&base).await;
    let id = frame["id"].as_i64().unwrap();
    let started = api
        .post(
            &format!("/api/v1/frames/{id}/verifications"),
            json!({"cycles": 3}),
        )
        .await;
    assert_eq!(started.status, StatusCode::ACCEPTED, "{}", started.json);
    let run = started.json["id"].as_i64().unwrap();
    let state = until_stopped(&api, run).await;
    assert_eq!(state["state"], "completed", "{state}");
    assert_eq!(state["result"]["complete"], true, "{state}");
    let rp_all = state["result"]["rp_all_mm"].as_f64().unwrap();
    assert!(rp_all > 0.0 && rp_all < 0.5, "{state}");
    server.stop().await.unwrap();
}
