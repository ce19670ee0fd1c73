//! Every screen tells the same truth (issue 13, points 6 and 7): one rule says what a
//! three-point frame is judged by, one rule says what counts as "moved or bumped", and the
//! supervisor's history, session detail, drift page and frame page show the stored verdict,
//! which captures were used or superseded, failed distance checks, version numbers and the
//! reason a red result was accepted.

use crate::common::api::{Api, create_token};
use crate::common::{self, Browser, signed_in};
use nalgebra::{Rotation3, Vector3};
use reqwest::StatusCode;
use serde_json::{Value, json};

struct World {
    server: uframe::server::RunningServer,
    api: Api,
    browser: Browser,
    path: std::path::PathBuf,
    _dir: tempfile::TempDir,
}

async fn world() -> World {
    let dir = tempfile::tempdir().unwrap();
    let path = common::db_path(&dir);
    let (server, base) = common::start_on_simulator(&path).await;
    let browser = signed_in(&base).await;
    let token = create_token(&browser, "mes", "write").await;
    World {
        server,
        api: Api::new(&base, Some(&token)),
        browser,
        path,
        _dir: dir,
    }
}

/// A capture typed in: where marker `name` of the session's layout lies in the robot frame
/// when the table is turned by `turn_deg` about z and offset to (400, 100, 20) mm, plus
/// `off_mm`.
struct Touch<'a> {
    marker: &'a str,
    off_mm: [f64; 3],
}

fn touch(marker: &str) -> Touch<'_> {
    Touch {
        marker,
        off_mm: [0.0; 3],
    }
}

fn off(marker: &str, off_mm: [f64; 3]) -> Touch<'_> {
    Touch { marker, off_mm }
}

/// Starts a session of `layout` on sim-1, types in `touches` in order and solves it; returns
/// the session id and the solve document.
async fn calibrate(
    api: &Api,
    layout: &str,
    frame_name: &str,
    turn_deg: f64,
    touches: &[Touch<'_>],
) -> (i64, Value) {
    let created = api
        .post(
            "/api/v1/sessions",
            json!({"robot": "sim-1", "station": "station-1", "frame_name": frame_name, "layout": layout}),
        )
        .await;
    assert_eq!(created.status, StatusCode::CREATED, "{}", created.json);
    let id = created.json["id"].as_i64().unwrap();
    let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), turn_deg.to_radians());
    for t in touches {
        let m = created.json["markers"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["name"] == t.marker)
            .unwrap();
        let u = &m["user_mm"];
        let user = Vector3::new(
            u[0].as_f64().unwrap(),
            u[1].as_f64().unwrap(),
            u[2].as_f64().unwrap(),
        );
        let robot = turn * user + Vector3::new(400.0, 100.0, 20.0) + Vector3::from(t.off_mm);
        let captured = api
            .post(
                &format!("/api/v1/sessions/{id}/captures"),
                json!({"marker": t.marker, "robot": [robot.x, robot.y, robot.z]}),
            )
            .await;
        assert_eq!(captured.status, StatusCode::CREATED, "{}", captured.json);
    }
    let solved = api
        .post(&format!("/api/v1/sessions/{id}/solve"), json!({}))
        .await;
    assert_eq!(solved.status, StatusCode::OK, "{}", solved.json);
    (id, solved.json)
}

/// Accepts session `id` (with a reason, for a red result); returns the frame version's id.
async fn accept(api: &Api, id: i64, reason: Option<&str>) -> i64 {
    let body = reason.map_or(json!({}), |r| json!({"reason": r}));
    let accepted = api
        .post(&format!("/api/v1/sessions/{id}/accept"), body)
        .await;
    assert_eq!(accepted.status, StatusCode::CREATED, "{}", accepted.json);
    accepted.json["id"].as_i64().unwrap()
}

/// The page from the attribute `start` (such as `data-testid="x"`) up to the first `end`
/// after it.
fn cell<'h>(html: &'h str, start: &str, end: &str) -> &'h str {
    let from = html
        .find(start)
        .unwrap_or_else(|| panic!("no {start} in {html}"));
    let rest = &html[from..];
    &rest[..rest.find(end).unwrap_or(rest.len())]
}

/// The table row of `/drift` for version `n` of the only frame on the page section `frame`.
fn drift_row<'h>(html: &'h str, frame: &str, n: i64) -> &'h str {
    let section = &html[html.find(&format!("-{frame}\"")).unwrap()..];
    let from = section
        .find(&format!("data-version=\"{n}\""))
        .unwrap_or_else(|| panic!("no version {n} of {frame}"));
    let row = &section[from..];
    &row[..row.find("</tr>").unwrap()]
}

// The three touches disagree with the layout's distances by a tenth of a millimetre.
const SLIGHTLY_OFF: [f64; 3] = [0.1, -0.05, 0.0];

#[tokio::test]
async fn a_three_point_frame_is_judged_by_the_same_rule_on_every_screen() {
    let w = world().await;
    let (id, solved) = calibrate(
        &w.api,
        "three-point",
        "table-3",
        0.0,
        &[touch("P1"), off("P2", SLIGHTLY_OFF), touch("P3")],
    )
    .await;
    // The API says what the figures can judge, in the words the screens use.
    assert_eq!(solved["evidence"], "exact", "{solved}");
    let summary = solved["summary"].as_str().unwrap().to_owned();
    assert!(summary.contains("exact by construction"), "{summary}");
    assert!(!summary.contains("RMS"), "{summary}");
    let verdict = &solved["verdict"];
    assert!(verdict["expected_error_mm"].is_null(), "{verdict}");
    let explanation = verdict["explanation"].as_str().unwrap();
    assert!(!explanation.contains("no residual"), "{explanation}");
    assert!(
        explanation.contains("agree with the layout's distances within 0.1"),
        "{explanation}"
    );
    let residuals = solved["solution"]["quality"]["residuals_mm"]
        .as_array()
        .unwrap();
    assert!(
        residuals.iter().any(|r| r.as_f64().unwrap() > 0.01),
        "{solved}"
    );

    let result = w.browser.get(&format!("/wizard/{id}/result")).await;
    assert_eq!(result.status, StatusCode::OK);
    assert!(cell(&result.html, "data-testid=\"rms\"", "</dd>").contains(&summary));
    assert!(
        result.html.contains("Touch mismatch (mm)"),
        "{}",
        result.html
    );
    assert!(!result.html.contains("Leave-one-out"), "{}", result.html);
    assert!(!result.html.contains("<dt>RMS</dt>"), "{}", result.html);

    let frame_id = accept(&w.api, id, None).await;
    let history = w.browser.get("/history").await;
    let line = cell(
        &history.html,
        &format!("data-testid=\"summary-{id}\""),
        "</td>",
    );
    assert!(line.contains(&summary), "{line}");
    assert!(!history.html.contains(">RMS<"), "{}", history.html);
    let detail = w.browser.get(&format!("/history/{id}")).await;
    assert!(cell(&detail.html, "data-testid=\"rms\"", "</dd>").contains(&summary));
    assert!(
        detail.html.contains("Touch mismatch (mm)"),
        "{}",
        detail.html
    );
    let drift = w.browser.get("/drift").await;
    assert!(
        drift_row(&drift.html, "table-3", 1).contains(&summary),
        "{}",
        drift.html
    );
    let frame = w.browser.get(&format!("/frames/{frame_id}")).await;
    assert!(cell(&frame.html, "data-testid=\"summary\"", "</span>").contains(&summary));
    assert!(!frame.html.contains("RMS"), "{}", frame.html);
    let document = w.api.get(&format!("/api/v1/frames/{frame_id}")).await;
    assert_eq!(document.json["evidence"], "exact", "{}", document.json);
    assert_eq!(document.json["summary"], summary.as_str());
    let csv = w.browser.get("/history.csv").await.html;
    let row = csv
        .lines()
        .find(|l| l.starts_with(&format!("{id},")))
        .unwrap();
    assert!(row.ends_with(",exact,amber"), "{row}");

    // A five-point frame is judged by its fit: RMS under the same label everywhere.
    let five: Vec<Touch> = common::FIVE.iter().map(|m| touch(m)).collect();
    let (id5, solved5) = calibrate(&w.api, "iso5-close", "table-5", 0.0, &five).await;
    assert_eq!(solved5["evidence"], "fitted", "{solved5}");
    assert_eq!(solved5["summary"], "RMS 0.00 mm", "{solved5}");
    accept(&w.api, id5, None).await;
    let history = w.browser.get("/history").await;
    assert!(
        cell(
            &history.html,
            &format!("data-testid=\"summary-{id5}\""),
            "</td>"
        )
        .contains("RMS 0.00 mm")
    );
    w.server.stop().await.unwrap();
}

#[tokio::test]
async fn the_same_change_is_moved_or_bumped_on_the_result_screen_and_on_drift() {
    let w = world().await;
    let five = |turn: f64| (turn, common::FIVE.map(touch));
    let mut frame_ids = Vec::new();
    // Version 1, then 0.15° turned (beyond the 0.1° threshold), then 0.05° more (within it).
    let mut expected = Vec::new();
    for (n, (turn_deg, touches)) in [five(0.0), five(0.15), five(0.2)].into_iter().enumerate() {
        let (id, solved) = calibrate(&w.api, "iso5-close", "table-D", turn_deg, &touches).await;
        let result = w.browser.get(&format!("/wizard/{id}/result")).await;
        if n == 0 {
            assert!(solved["previous"].is_null(), "{solved}");
        } else {
            let bumped = solved["previous"]["moved_or_bumped"].as_bool().unwrap();
            let banner = cell(&result.html, "data-testid=\"moved\"", "</p>");
            assert!(
                banner.contains(&format!("data-moved-or-bumped=\"{bumped}\"")),
                "{banner}"
            );
            assert_eq!(banner.contains("moved or bumped"), bumped, "{banner}");
            expected.push((n as i64 + 1, bumped));
        }
        frame_ids.push(accept(&w.api, id, None).await);
    }
    assert_eq!(expected, [(2, true), (3, false)]);
    let drift = w.browser.get("/drift").await;
    for (version, bumped) in expected {
        let row = drift_row(&drift.html, "table-D", version);
        assert_eq!(row.contains("moved or bumped"), bumped, "{row}");
    }
    // The drift page names versions by number, never by row id.
    let active = cell(&drift.html, "data-testid=\"active\"", "</p>");
    assert!(active.contains("version 3 of table-D"), "{active}");
    assert!(!active.contains('#'), "{active}");
    w.server.stop().await.unwrap();
}

#[tokio::test]
async fn the_history_keeps_the_verdict_the_captures_fate_and_the_override_reason() {
    let w = world().await;
    // P3 touched 30 mm off, then P4 and P5, then P3 again, properly: green in the end.
    let (redone, _) = calibrate(
        &w.api,
        "iso5-close",
        "table-R",
        0.0,
        &[
            touch("P1"),
            touch("P2"),
            off("P3", [0.0, 30.0, 0.0]),
            touch("P4"),
            touch("P5"),
            touch("P3"),
        ],
    )
    .await;
    accept(&w.api, redone, None).await;
    // P5 touched 30 mm off and left so: red, accepted by a supervisor with a reason.
    let (red, solved) = calibrate(
        &w.api,
        "iso5-close",
        "table-X",
        0.0,
        &[
            touch("P1"),
            touch("P2"),
            touch("P3"),
            touch("P4"),
            off("P5", [0.0, 30.0, 0.0]),
        ],
    )
    .await;
    assert_eq!(solved["verdict"]["level"], "red", "{solved}");
    let reason = "Fixture re-machined, P5 checked by hand";
    let red_frame = accept(&w.api, red, Some(reason)).await;
    // Three points: amber, never accepted.
    let (amber, _) = calibrate(
        &w.api,
        "three-point",
        "table-3",
        0.0,
        &[touch("P1"), touch("P2"), touch("P3")],
    )
    .await;

    let history = w.browser.get("/history").await;
    let line = |id: i64| {
        cell(
            &history.html,
            &format!("data-testid=\"verdict-{id}\""),
            "</td>",
        )
        .to_owned()
    };
    assert!(
        line(redone).contains("GREEN</span> Good frame"),
        "{}",
        line(redone)
    );
    let red_line = line(red);
    assert!(red_line.contains("RED</span> Do not use"), "{red_line}");
    assert!(red_line.contains(reason), "{red_line}");
    assert!(
        line(amber).contains("AMBER</span> Usable, but nothing checks this frame"),
        "{}",
        line(amber)
    );

    // The detail: the full verdict, which captures were used, where the check failed.
    let detail = w.browser.get(&format!("/history/{redone}")).await;
    let verdict = cell(&detail.html, "data-testid=\"verdict\"", "</div>");
    assert!(verdict.contains("data-level=\"green\""), "{verdict}");
    let captures: Vec<i64> = detail
        .html
        .match_indices("data-capture=\"")
        .map(|(at, m)| {
            let rest = &detail.html[at + m.len()..];
            rest[..rest.find('"').unwrap()].parse().unwrap()
        })
        .collect();
    assert_eq!(captures.len(), 6, "{}", detail.html);
    // The status cell of each capture: used or superseded, then the distance check after it.
    let status = |i: usize| {
        cell(
            &detail.html,
            &format!("data-testid=\"fate-{}\"", captures[i]),
            "</td>",
        )
        .to_owned()
    };
    assert!(
        status(2).contains("superseded by a later capture of P3 at "),
        "{}",
        status(2)
    );
    for i in [0, 1, 3, 4, 5] {
        assert!(status(i).contains("used"), "{i}: {}", status(i));
    }
    for i in [0, 1, 5] {
        assert!(
            status(i).ends_with("distance check passed</span>"),
            "{i}: {}",
            status(i)
        );
        assert!(
            !detail
                .html
                .contains(&format!("data-testid=\"check-{}\"", captures[i]))
        );
    }
    for i in [2, 3, 4] {
        assert!(
            status(i).contains("distance check failed"),
            "{i}: {}",
            status(i)
        );
    }
    let failed = cell(
        &detail.html,
        &format!("data-testid=\"check-{}\"", captures[2]),
        "</span>",
    );
    assert!(failed.contains("P1–P3 off by 19.07 mm"), "{failed}");
    assert!(failed.contains("(tolerance 1.00 mm)"), "{failed}");

    // Drift and the frame page: version numbers and the reason.
    let drift = w.browser.get("/drift").await;
    assert!(
        drift_row(&drift.html, "table-X", 1).contains(reason),
        "{}",
        drift.html
    );
    let active = cell(&drift.html, "data-testid=\"active\"", "</p>");
    assert!(active.contains("version 1 of "), "{active}");
    let frame = w.browser.get(&format!("/frames/{red_frame}")).await;
    assert!(frame.html.contains("version 1"), "{}", frame.html);
    assert!(cell(&frame.html, "data-testid=\"verdict\"", "</p>").contains("RED"));
    assert!(frame.html.contains(reason), "{}", frame.html);

    // Sessions from before verdicts were stored say so.
    let pool = sqlx::SqlitePool::connect(&format!("sqlite://{}", w.path.display()))
        .await
        .unwrap();
    for table in ["solutions", "frame_versions"] {
        sqlx::query(&format!("UPDATE {table} SET verdict_json = NULL"))
            .execute(&pool)
            .await
            .unwrap();
    }
    let history = w.browser.get("/history").await;
    assert!(
        cell(
            &history.html,
            &format!("data-testid=\"verdict-{redone}\""),
            "</td>"
        )
        .contains("verdict not recorded"),
        "{}",
        history.html
    );
    let detail = w.browser.get(&format!("/history/{redone}")).await;
    assert!(
        cell(&detail.html, "data-testid=\"verdict\"", "</div>").contains("data-level=\"none\"")
    );
    assert!(
        detail.html.contains("verdict not recorded"),
        "{}",
        detail.html
    );
    w.server.stop().await.unwrap();
}
