//! Verification and reference runs and the supervisor's figures through the REST API, on the
//! real server: credentials and refusals as problem documents, runs on the simulator driven
//! to completion and compared with the run page, progress mid-run, stats/times and
//! stats/drift after accepted calibrations.

use std::sync::Arc;
use std::time::Duration;

use crate::common::api::{Api, Reply, accept_guided, assert_problem, create_token, until_stopped};
use crate::common::{self, Browser, FakeRobot, signed_in};
use reqwest::{Method, StatusCode};
use serde_json::{Value, json};

struct Clients {
    admin: Browser,
    read: Api,
    write: Api,
}

async fn clients(base: &str) -> Clients {
    let admin = signed_in(base).await;
    let read = Api::new(base, Some(&create_token(&admin, "reader", "read").await));
    let write = Api::new(base, Some(&create_token(&admin, "writer", "write").await));
    Clients { admin, read, write }
}

fn detail(reply: &Reply) -> &str {
    reply.json["detail"].as_str().unwrap_or_default()
}

fn f64_of(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// A 202 with the run and where to poll it; returns the run id.
fn started(reply: &Reply) -> i64 {
    assert_eq!(reply.status, StatusCode::ACCEPTED, "{}", reply.json);
    let id = reply.json["id"].as_i64().unwrap();
    assert_eq!(
        reply.headers["location"],
        format!("/api/v1/verifications/{id}").as_str()
    );
    id
}

#[tokio::test]
async fn credentials_unknown_things_and_robots_that_cannot_verify_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let server = common::start(&common::db_path(&dir), Arc::new(FakeRobot::new())).await;
    let c = clients(&server.base).await;
    let anonymous = Api::new(&server.base, None);
    let posts = [
        "/api/v1/frames/1/verifications",
        "/api/v1/robots/sim-1/reference-runs",
    ];
    for (method, path) in [
        (Method::POST, posts[0]),
        (Method::POST, posts[1]),
        (Method::GET, "/api/v1/verifications/1"),
        (Method::GET, "/api/v1/stats/times"),
        (Method::GET, "/api/v1/stats/drift"),
    ] {
        let r = anonymous
            .send(anonymous.request(method.clone(), path).json(&json!({})))
            .await;
        assert_problem(&r, StatusCode::UNAUTHORIZED, "unauthorized");
    }
    for path in posts {
        assert_problem(
            &c.read.post(path, json!({"cycles": 5})).await,
            StatusCode::FORBIDDEN,
            "forbidden",
        );
    }

    // Before any frame: nothing to verify, and a reference run has no markers to go to.
    let w = &c.write;
    assert_problem(
        &w.post("/api/v1/frames/999/verifications", json!({})).await,
        StatusCode::NOT_FOUND,
        "frame_not_found",
    );
    assert_problem(
        &w.post("/api/v1/robots/nope/reference-runs", json!({}))
            .await,
        StatusCode::NOT_FOUND,
        "robot_not_found",
    );
    let no_frame = w
        .post("/api/v1/robots/sim-1/reference-runs", json!({"cycles": 5}))
        .await;
    assert_problem(&no_frame, StatusCode::UNPROCESSABLE_ENTITY, "no_frame");
    assert!(
        detail(&no_frame).contains("calibrate one first"),
        "{}",
        no_frame.json
    );
    assert_problem(
        &c.read.get("/api/v1/verifications/999").await,
        StatusCode::NOT_FOUND,
        "verification_not_found",
    );

    let frame = accept_guided(w, "three-point", "table-A").await;
    let verify = format!("/api/v1/frames/{frame}/verifications");
    // Bodies that are not the contract's: 400.
    let malformed = w
        .send(
            w.request(Method::POST, &verify)
                .header("content-type", "application/json")
                .body("{\"cycles\": "),
        )
        .await;
    assert_problem(&malformed, StatusCode::BAD_REQUEST, "invalid_json");
    for body in [
        json!({"mode": "sometimes"}),
        json!({"cycles": "many"}),
        json!({"cycles": 5, "speed": 2}),
    ] {
        assert_problem(
            &w.post(&verify, body).await,
            StatusCode::BAD_REQUEST,
            "invalid_json",
        );
    }
    // Cycles out of range: 422, each saying what is allowed.
    for (cycles, says) in [(1, "at least 2"), (-3, "positive"), (5000, "at most 1000")] {
        let r = w.post(&verify, json!({"cycles": cycles})).await;
        assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "invalid_input");
        assert!(detail(&r).contains(says), "{cycles}: {}", r.json);
    }
    // This robot has no probe: the page's own capability check, as a 422.
    for path in [verify.as_str(), posts[1]] {
        let r = w.post(path, json!({"cycles": 5})).await;
        assert_problem(&r, StatusCode::UNPROCESSABLE_ENTITY, "robot_unable");
        assert!(detail(&r).contains("no proximity probe"), "{}", r.json);
    }
    // Nothing was started by any of it.
    assert_problem(
        &c.read.get("/api/v1/verifications/1").await,
        StatusCode::NOT_FOUND,
        "verification_not_found",
    );
    server.server.stop().await.unwrap();
}

#[tokio::test]
async fn a_reference_run_and_a_verification_run_to_completion_on_the_simulator() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let c = clients(&base).await;
    let w = &c.write;
    let frame = accept_guided(w, "iso5-close", "table-A").await;

    let reference = started(
        &w.post("/api/v1/robots/sim-1/reference-runs", json!({"cycles": 5}))
            .await,
    );
    let done = until_stopped(&c.read, reference).await;
    assert_eq!(done["state"], "completed", "{done}");
    assert_eq!(done["kind"], "reference");
    assert!(done["frame_version_id"].is_null());
    assert_eq!(done["progress"]["samples_done"], 25);
    assert_eq!(done["progress"]["samples_total"], 25);
    assert_eq!(done["progress"]["live"], false);
    let reference_result = &done["result"];
    let reference_rp = f64_of(&reference_result["rp_all_mm"]);
    assert!(reference_rp > 0.0, "{done}");
    assert!(done["reference"].is_null() && done["verdict"].is_null());
    assert!(reference_result["ratio_to_reference"].is_null());

    // A retried start with the same Idempotency-Key is the same run, not a second one.
    let start = |key: &'static str| {
        w.request(
            Method::POST,
            &format!("/api/v1/frames/{frame}/verifications"),
        )
        .header("Idempotency-Key", key)
        .json(&json!({"cycles": 5, "mode": "fixed"}))
    };
    let first = w.send(start("verify-1")).await;
    let id = started(&first);
    let retry = w.send(start("verify-1")).await;
    assert_eq!(retry.headers["idempotent-replayed"], "true");
    assert_eq!(retry.json["id"], id);

    let run = until_stopped(&c.read, id).await;
    assert_eq!(run["state"], "completed", "{run}");
    assert_eq!(run["kind"], "frame_fixed");
    assert_eq!(run["frame_version_id"], frame);
    let result = &run["result"];
    assert_eq!(result["measurement"], "probe1d");
    assert_eq!(result["cycles"], 5);
    assert_eq!(result["complete"], true);
    let poses = result["poses"].as_array().unwrap();
    let names: Vec<&str> = poses.iter().map(|p| p["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["P1", "P2", "P3", "P4", "P5"]);
    let mut sum_of_squares = 0.0;
    for (pose, reference_pose) in poses
        .iter()
        .zip(reference_result["poses"].as_array().unwrap())
    {
        let rp = f64_of(&pose["rp_mm"]);
        assert!(rp > 0.0, "{pose}");
        assert!(f64_of(&pose["ap_mm"]) >= 0.0, "{pose}");
        assert_eq!(pose["n"], 5);
        assert!(pose["box"]["median"].is_number(), "{pose}");
        assert_eq!(pose["reference_rp_mm"], reference_pose["rp_mm"]);
        sum_of_squares += rp * rp;
    }
    // RP_all is the RMS of the per-pose RP; the ratio is to the measured reference.
    let rp_all = f64_of(&result["rp_all_mm"]);
    assert!((rp_all - (sum_of_squares / 5.0).sqrt()).abs() < 1e-9);
    assert_eq!(f64_of(&result["reference_rp_all_mm"]), reference_rp);
    let ratio = f64_of(&result["ratio_to_reference"]);
    assert!((ratio - rp_all / reference_rp).abs() < 1e-9);
    let today = chrono::Utc::now().format("%Y-%m-%d").to_string();
    assert_eq!(run["reference"]["source"], "measured");
    assert_eq!(run["reference"]["run_id"], reference);
    assert!(
        run["reference"]["measured_at"]
            .as_str()
            .unwrap()
            .starts_with(&today)
    );
    assert!(
        run["reference"]["description"]
            .as_str()
            .unwrap()
            .contains(&format!("reference run #{reference} of {today}"))
    );
    assert!(
        matches!(
            run["verdict"]["level"].as_str(),
            Some("green" | "amber" | "red")
        ),
        "{run}"
    );

    // The run page shows the same figures and verdict.
    let page = c.admin.get(&format!("/verifications/{id}")).await;
    assert_eq!(page.status, StatusCode::OK);
    for shown in [
        format!("data-testid=\"rp-all\">{rp_all:.2} mm"),
        format!("data-testid=\"ratio\">{ratio:.2}"),
        // As askama escapes it.
        run["verdict"]["text"]
            .as_str()
            .unwrap()
            .replace('\'', "&#39;"),
    ] {
        assert!(page.html.contains(&shown), "{shown} not in\n{}", page.html);
    }

    // Re-teach per cycle (the simulator can): the mode reaches the run.
    let reteach = started(
        &w.post(
            &format!("/api/v1/frames/{frame}/verifications"),
            json!({"cycles": 2, "mode": "reteach"}),
        )
        .await,
    );
    let reteach = until_stopped(&c.read, reteach).await;
    assert_eq!(reteach["state"], "completed", "{reteach}");
    assert_eq!(reteach["kind"], "reteach");
    assert!(reteach["result"]["ratio_to_reference"].is_number());
    server.stop().await.unwrap();
}

#[tokio::test]
async fn progress_while_a_run_is_under_way() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator_at(&common::db_path(&dir), 0.02).await;
    let c = clients(&base).await;
    let frame = accept_guided(&c.write, "iso5-close", "table-A").await;
    let id = started(
        &c.write
            .post(
                &format!("/api/v1/frames/{frame}/verifications"),
                json!({"cycles": 3}),
            )
            .await,
    );
    let mut seen = None;
    for _ in 0..2000 {
        let r = c.read.get(&format!("/api/v1/verifications/{id}")).await;
        let p = &r.json["progress"];
        if r.json["state"] != "running" {
            break;
        }
        if p["time_left_s"].is_number() {
            seen = Some(r.json.clone());
            break;
        }
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    let mid = seen.expect("a progress report with the time left while running");
    let p = &mid["progress"];
    assert_eq!(p["live"], true, "{mid}");
    assert_eq!(p["samples_total"], 15);
    let done = p["samples_done"].as_u64().unwrap();
    assert!((1..15).contains(&done), "{mid}");
    assert!(f64_of(&p["time_left_s"]) > 0.0, "{mid}");
    assert!(
        p["cycle"].as_u64().unwrap() >= 1 && p["pose"].is_string(),
        "{mid}"
    );
    assert!(mid["result"].is_null() && mid["verdict"].is_null());
    // One run drives the robot at a time.
    let second = c
        .write
        .post(
            &format!("/api/v1/frames/{frame}/verifications"),
            json!({"cycles": 3}),
        )
        .await;
    assert_eq!(second.status, StatusCode::CONFLICT, "{}", second.json);
    assert_eq!(second.json["code"], "robot_busy");
    assert!(
        second.json["detail"]
            .as_str()
            .unwrap()
            .contains(&format!("verification run {id}")),
        "{}",
        second.json
    );
    // Until completed, with the configured reference (no reference run was made).
    let run = until_stopped(&c.read, id).await;
    assert_eq!(run["state"], "completed", "{run}");
    assert_eq!(run["reference"]["source"], "configured");
    assert_eq!(f64_of(&run["reference"]["rp_all_mm"]), 0.08);
    assert!(run["reference"]["measured_at"].is_null());
    server.stop().await.unwrap();
}

#[tokio::test]
async fn stats_times_and_drift_after_accepted_calibrations() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = common::start_on_simulator(&common::db_path(&dir)).await;
    let c = clients(&base).await;
    let first = accept_guided(&c.write, "iso5-close", "table-A").await;
    let second = accept_guided(&c.write, "iso5-close", "table-A").await;
    // A discarded session is no calibration time.
    let open = c
        .write
        .post(
            "/api/v1/sessions",
            json!({"robot": "sim-1", "station": "station-1", "frame_name": "table-B", "layout": "three-point"}),
        )
        .await;
    let open = open.json["id"].as_i64().unwrap();
    c.write
        .post(&format!("/api/v1/sessions/{open}/discard"), json!({}))
        .await;

    let times = c.read.get("/api/v1/stats/times").await;
    assert_eq!(times.status, StatusCode::OK, "{}", times.json);
    let by_method = times.json["by_method"].as_array().unwrap();
    assert_eq!(by_method.len(), 1, "{}", times.json);
    assert_eq!(
        by_method[0]["method"],
        json!({"method": "best_fit", "points": 5})
    );
    assert_eq!(by_method[0]["total_s"]["n"], 2);
    assert!(f64_of(&by_method[0]["total_s"]["mean"]) > 0.0);
    let steps: Vec<&str> = by_method[0]["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["step"].as_str().unwrap())
        .collect();
    assert!(steps.contains(&"capture"), "{steps:?}");
    assert_eq!(times.json["by_operator"][0]["operator"], "admin");
    assert_eq!(times.json["by_week"].as_array().unwrap().len(), 1);
    assert_eq!(times.json["by_week"][0]["total_s"]["n"], 2);

    // The history's filters, as the /times page takes them.
    let n = |reply: &Reply| reply.json["by_method"].as_array().unwrap().len();
    assert_eq!(n(&c.read.get("/api/v1/stats/times?robot=other").await), 0);
    assert_eq!(
        n(&c.read.get("/api/v1/stats/times?method=three_point").await),
        0
    );
    let today = chrono::Utc::now().format("%Y-%m-%d").to_string();
    assert_eq!(
        n(&c.read
            .get(&format!(
                "/api/v1/stats/times?robot=sim-1&from={today}&to={today}"
            ))
            .await),
        1
    );
    assert_eq!(n(&c.read.get("/api/v1/stats/times?to=2000-01-01").await), 0);
    assert_problem(
        &c.read.get("/api/v1/stats/times?from=yesterday").await,
        StatusCode::BAD_REQUEST,
        "invalid_query",
    );

    let drift = c.read.get("/api/v1/stats/drift").await;
    assert_eq!(drift.status, StatusCode::OK, "{}", drift.json);
    assert_eq!(drift.json["thresholds"]["translation_mm"], 0.5);
    assert_eq!(drift.json["thresholds"]["max_frame_age_days"], 90);
    let frames = drift.json["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 1, "{}", drift.json);
    let table = &frames[0];
    assert_eq!(table["frame_name"], "table-A");
    let versions = table["versions"].as_array().unwrap();
    let ids: Vec<i64> = versions
        .iter()
        .map(|v| v["frame_version_id"].as_i64().unwrap())
        .collect();
    assert_eq!(ids, [first, second]);
    assert!(versions[0]["change"].is_null());
    let moved = f64_of(&versions[1]["change"]["translation_mm"]);
    assert!(versions[1]["change"]["rotation_deg"].is_number());
    assert_eq!(versions[1]["jump"], moved > 0.5);
    assert!(f64_of(&table["active_age_days"]) < 1.0);
    assert_eq!(
        table["due"].as_array().unwrap().len(),
        table["due_text"].as_array().unwrap().len()
    );
    // The drift page lists the same versions.
    let page = c.admin.get("/drift").await;
    for id in ids {
        assert!(
            page.html.contains(&format!("/frames/{id}")),
            "{}",
            page.html
        );
    }
    server.stop().await.unwrap();
}
