//! Supervisor views on the real server and a fresh SQLite file: history filters and keyset
//! pages, CSV and JSON exports, drift flags and "calibration due", the 403 for operators, the
//! vendor downloads, and a session's detail after a real wizard run.
//!
//! Sessions with chosen dates, robots and names are seeded straight into the database (the
//! wizard stamps "now" and allows only safe frame names); verification results too, as the
//! verification runner of issue 6 would write them.

use std::collections::HashSet;
use std::sync::Arc;

use crate::common::{Browser, FIVE, FakeRobot, TestServer, db_path, signed_in, start};
use nalgebra::{Rotation3, Vector3};
use reqwest::StatusCode;
use sqlx::SqlitePool;
use uframe::auth::hash_secret;
use uframe::calib::Frame;
use uframe::kinds::Role;
use uframe::store::Store;

struct World {
    server: TestServer,
    pool: SqlitePool,
    store: Store,
    admin: Browser,
    _dir: tempfile::TempDir,
}

async fn world() -> World {
    let dir = tempfile::tempdir().unwrap();
    let path = db_path(&dir);
    let server = start(&path, Arc::new(FakeRobot::new())).await;
    let store = Store::open(&path).await.unwrap();
    let pool = SqlitePool::connect(&format!("sqlite://{}", path.display()))
        .await
        .unwrap();
    let admin = signed_in(&server.base).await;
    World {
        server,
        pool,
        store,
        admin,
        _dir: dir,
    }
}

async fn user(w: &World, name: &str, role: Role) -> i64 {
    let hash = hash_secret("secret-password").unwrap();
    w.store
        .create_user(name, role, &hash, None, None)
        .await
        .unwrap()
}

struct Seed<'a> {
    robot: &'a str,
    frame_name: &'a str,
    operator: i64,
    method: &'a str,
    points: usize,
    status: &'a str,
    created_at: String,
    /// Seconds of the one capture step.
    capture_s: i64,
}

/// A closed session with its steps (start 10 s, placement 20 s, capture, result 30 s).
async fn seed_session(pool: &SqlitePool, s: &Seed<'_>) -> i64 {
    let markers: Vec<serde_json::Value> = (0..s.points)
        .map(|i| serde_json::json!({"name": format!("P{}", i + 1), "x": i as f64 * 100.0, "y": 0.0, "z": 0.0}))
        .collect();
    let t0: uframe::kinds::Timestamp = s.created_at.parse().unwrap();
    let at = |secs: i64| (t0 + chrono::Duration::seconds(secs)).to_string();
    let id = sqlx::query(
        "INSERT INTO calib_sessions (robot, station, frame_name, layout_name, layout_markers_json,
            method, status, step, operator_id, created_at, updated_at)
         VALUES (?, 'station-1', ?, ?, ?, ?, ?, 'result', ?, ?, ?)",
    )
    .bind(s.robot)
    .bind(s.frame_name)
    .bind(format!("layout-{}", s.points))
    .bind(serde_json::Value::Array(markers).to_string())
    .bind(s.method)
    .bind(s.status)
    .bind(s.operator)
    .bind(&s.created_at)
    .bind(&s.created_at)
    .execute(pool)
    .await
    .unwrap()
    .last_insert_rowid();
    let c = s.capture_s;
    for (step, from, to) in [
        ("start", -10, 0),
        ("placement", 0, 20),
        ("capture", 20, 20 + c),
        ("result", 20 + c, 50 + c),
    ] {
        sqlx::query(
            "INSERT INTO session_steps (session_id, step, started_at, ended_at) VALUES (?, ?, ?, ?)",
        )
        .bind(id)
        .bind(step)
        .bind(at(from))
        .bind(at(to))
        .execute(pool)
        .await
        .unwrap();
    }
    id
}

/// A frame version of `frame_name`, turned `turn_deg` about z and shifted `x_mm`.
async fn seed_frame(
    pool: &SqlitePool,
    frame_name: &str,
    version: i64,
    x_mm: f64,
    turn_deg: f64,
    accepted_at: &str,
) -> i64 {
    let frame = Frame::new(
        Rotation3::from_axis_angle(&Vector3::z_axis(), turn_deg.to_radians()).into_inner(),
        Vector3::new(400.0 + x_mm, -100.0, 20.0),
    )
    .unwrap();
    sqlx::query(
        "INSERT INTO frame_versions (robot, station, frame_name, version, matrix_json, method,
            points, rms_mm, quality_json, accepted_by, accepted_at)
         VALUES ('sim-1', 'station-1', ?, ?, ?, 'best_fit', 5, 0.12, '{}', 1, ?)",
    )
    .bind(frame_name)
    .bind(version)
    .bind(serde_json::to_string(&frame.rows()).unwrap())
    .bind(accepted_at)
    .execute(pool)
    .await
    .unwrap()
    .last_insert_rowid()
}

/// A completed verification run of a frame version with its RP_all, as issue 6 stores it.
async fn seed_verification(pool: &SqlitePool, frame_version_id: i64, rp_all_mm: f64) -> i64 {
    let run = sqlx::query(
        "INSERT INTO verification_runs (kind, robot, frame_version_id, measurement, cycles,
            spec_json, created_by, created_at)
         VALUES ('frame_fixed', 'sim-1', ?, 'probe_1d', 30, '{}', 1, '2025-02-01T00:00:00.000Z')",
    )
    .bind(frame_version_id)
    .execute(pool)
    .await
    .unwrap()
    .last_insert_rowid();
    sqlx::query(
        "INSERT INTO verification_events (run_id, status, at)
         VALUES (?, 'completed', '2025-02-01T00:10:00.000Z')",
    )
    .bind(run)
    .execute(pool)
    .await
    .unwrap();
    sqlx::query(
        "INSERT INTO verification_results (run_id, rp_all_mm, reference_rp_all_mm,
            ratio_to_reference, result_json, computed_at)
         VALUES (?, ?, 0.08, ?, '{}', '2025-02-01T00:10:00.000Z')",
    )
    .bind(run)
    .bind(rp_all_mm)
    .bind(rp_all_mm / 0.08)
    .execute(pool)
    .await
    .unwrap();
    run
}

/// The session ids of a history page, in order.
/// The `<text>` contents of the chart section `testid`.
fn chart_texts(html: &str, testid: &str) -> Vec<String> {
    let start = html
        .find(&format!("data-testid=\"{testid}\""))
        .unwrap_or_else(|| panic!("no {testid} in {html}"));
    let section = &html[start..start + html[start..].find("</section>").unwrap()];
    section
        .split("<text")
        .skip(1)
        .filter_map(|t| {
            t.split_once('>')
                .and_then(|(_, rest)| rest.split_once("</text>"))
        })
        .map(|(text, _)| text.trim().to_string())
        .collect()
}

fn session_ids(html: &str) -> Vec<i64> {
    html.split("data-session=\"")
        .skip(1)
        .map(|rest| rest[..rest.find('"').unwrap()].parse().unwrap())
        .collect()
}

/// The link of the "Older sessions" button, unescaped.
fn next_link(html: &str) -> Option<String> {
    let at = html.find("data-testid=\"next-page\"")?;
    let start = html[..at].rfind("href=\"").unwrap() + 6;
    let end = html[start..].find('"').unwrap() + start;
    Some(html[start..end].replace("&amp;", "&").replace("&#38;", "&"))
}

/// 25 sessions, one a day from 2025-01-01; odd days on sim-2, every third a three-point one.
async fn seed_25(w: &World) -> Vec<i64> {
    let ann = user(w, "ann", Role::Operator).await;
    let mut ids = Vec::new();
    for day in 1..=25 {
        let three = day % 3 == 0;
        ids.push(
            seed_session(
                &w.pool,
                &Seed {
                    robot: if day % 2 == 1 { "sim-2" } else { "sim-1" },
                    frame_name: "table-A",
                    operator: ann,
                    method: if three { "three_point" } else { "best_fit" },
                    points: if three { 3 } else { 5 },
                    status: "accepted",
                    created_at: format!("2025-01-{day:02}T08:00:00.000Z"),
                    capture_s: if three { 60 } else { 120 },
                },
            )
            .await,
        );
    }
    ids
}

#[tokio::test]
async fn history_filters_and_keyset_pages() {
    let w = world().await;
    let ids = seed_25(&w).await;
    let newest_first: Vec<i64> = ids.iter().rev().copied().collect();

    // Page by page with 10 rows: 10, 10, 5, newest first, each once.
    let mut seen = Vec::new();
    let mut link = Some("/history?limit=10".to_owned());
    let mut pages = 0;
    while let Some(path) = link {
        let page = w.admin.get(&path).await;
        assert_eq!(page.status, StatusCode::OK, "{}", page.html);
        seen.extend(session_ids(&page.html));
        link = next_link(&page.html);
        pages += 1;
    }
    assert_eq!(pages, 3);
    assert_eq!(seen, newest_first);
    assert_eq!(seen.iter().collect::<HashSet<_>>().len(), 25);

    // Robot: the 13 odd days; the cursor keeps the filter.
    let first = w.admin.get("/history?robot=sim-2&limit=10").await;
    let second = w.admin.get(&next_link(&first.html).unwrap()).await;
    let robot: Vec<i64> = [session_ids(&first.html), session_ids(&second.html)].concat();
    let expected: Vec<i64> = newest_first
        .iter()
        .copied()
        .enumerate()
        .filter(|(i, _)| (25 - i) % 2 == 1)
        .map(|(_, id)| id)
        .collect();
    assert_eq!(robot, expected);
    assert!(next_link(&second.html).is_none());

    // Method and date range (inclusive, UTC days): days 3, 6, 9 of 1..=10.
    let page = w
        .admin
        .get("/history?method=three_point&from=2025-01-02&to=2025-01-09")
        .await;
    assert_eq!(session_ids(&page.html), [ids[8], ids[5], ids[2]]);
    // Blank fields of the form mean "any".
    let page = w
        .admin
        .get("/history?robot=&station=&frame_name=&operator=ann&method=&outcome=accepted&from=&to=2025-01-02")
        .await;
    assert_eq!(session_ids(&page.html), [ids[1], ids[0]]);
    let bad = w.admin.get("/history?from=yesterday").await;
    assert_eq!(bad.status, StatusCode::BAD_REQUEST);
    assert!(bad.html.contains("yesterday"), "{}", bad.html);

    // The times page: three-point 60 s of capture, best fit 120 s; 10 + 20 + 30 s besides.
    let times = w.admin.get("/times").await;
    assert_eq!(times.status, StatusCode::OK, "{}", times.html);
    assert!(times.html.contains("<svg"), "{}", times.html);
    assert!(times.html.contains("three_point · 3 points"));
    assert!(times.html.contains("2:00 ± 0:00 (n = 8)"), "{}", times.html);
    assert!(
        times.html.contains("3:00 ± 0:00 (n = 17)"),
        "{}",
        times.html
    );
    // The charts speak m:ss as the tables do (no tick in bare seconds), and their value axes
    // start at 0:00: one tick reads 0:00 (a tick below zero would read 0:00 too).
    for chart in ["times-chart", "trend-chart"] {
        let texts = chart_texts(&times.html, chart);
        let is_m_ss = |t: &String| {
            t.split_once(':').is_some_and(|(m, s)| {
                m.parse::<u32>().is_ok() && s.len() == 2 && s.parse::<u32>().is_ok()
            })
        };
        assert!(
            texts.iter().filter(|t| is_m_ss(t)).count() >= 3,
            "{chart}: {texts:?}"
        );
        assert_eq!(
            texts.iter().filter(|t| *t == "0:00").count(),
            1,
            "{chart}: {texts:?}"
        );
        assert!(
            !texts.iter().any(|t| t.parse::<f64>().is_ok()),
            "{chart}: {texts:?}"
        );
    }
    assert!(!times.html.contains("(s)"), "{}", times.html);
    let methods = w.admin.get("/methods").await;
    assert!(methods.html.contains("Layout layout-5"), "{}", methods.html);
}

#[tokio::test]
async fn exports_are_quoted_guarded_and_complete() {
    let w = world().await;
    let eve = user(&w, "=HYPERLINK(\"x\")", Role::Operator).await;
    let odd = seed_session(
        &w.pool,
        &Seed {
            robot: "sim-1",
            frame_name: "table \"A\", left",
            operator: eve,
            method: "best_fit",
            points: 5,
            status: "discarded",
            created_at: "2025-03-01T10:00:00.000Z".into(),
            capture_s: 100,
        },
    )
    .await;
    let fv = seed_frame(&w.pool, "table-B", 1, 0.0, 0.0, "2025-03-02T10:00:00.000Z").await;
    let plain = seed_session(
        &w.pool,
        &Seed {
            robot: "sim-1",
            frame_name: "table-B",
            operator: eve,
            method: "best_fit",
            points: 5,
            status: "accepted",
            created_at: "2025-03-02T09:00:00.000Z".into(),
            capture_s: 100,
        },
    )
    .await;
    sqlx::query("UPDATE calib_sessions SET frame_version_id = ? WHERE id = ?")
        .bind(fv)
        .bind(plain)
        .execute(&w.pool)
        .await
        .unwrap();
    seed_verification(&w.pool, fv, 0.1234).await;

    let response = w
        .admin
        .client
        .get(format!("{}/history.csv?robot=sim-1", w.server.base))
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), StatusCode::OK);
    let headers = response.headers().clone();
    assert!(
        headers["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/csv")
    );
    assert!(
        headers["content-disposition"]
            .to_str()
            .unwrap()
            .contains("attachment")
    );
    let csv = response.text().await.unwrap();
    let csv = csv
        .strip_prefix('\u{feff}')
        .expect("a UTF-8 byte order mark");
    let lines: Vec<&str> = csv.split("\r\n").collect();
    assert_eq!(
        lines.len(),
        4,
        "header, two sessions, the final CRLF: {csv}"
    );
    assert_eq!(lines[0], uframe::reports::CSV_HEADER.join(","));
    assert!(lines[0].contains("rms_mm") && lines[0].contains("total_s"));
    // Newest first: the accepted one with its RMS (from the frame) and verification.
    assert!(
        lines[1].starts_with(&format!(
            "{plain},2025-03-02T09:00:00.000Z,sim-1,station-1,table-B,"
        )),
        "{}",
        lines[1]
    );
    assert!(
        lines[1].contains(",accepted,0.1200,0.1234,160.0,10.0,20.0,100.0,30.0,"),
        "{}",
        lines[1]
    );
    // The frame name is quoted with its quotes doubled; the operator's formula is defused.
    assert!(lines[2].starts_with(&format!("{odd},2025-03-01T10:00:00.000Z,sim-1,station-1,\"table \"\"A\"\", left\",\"'=HYPERLINK(\"\"x\"\")\",best_fit,")), "{}", lines[2]);
    assert!(lines[2].contains(",discarded,,,160.0,"), "{}", lines[2]);

    let json = w
        .admin
        .get("/history.json?robot=sim-1&outcome=accepted")
        .await;
    assert_eq!(json.status, StatusCode::OK);
    let v: serde_json::Value = serde_json::from_str(&json.html).unwrap();
    assert_eq!(v["count"], 1);
    assert_eq!(v["filter"]["outcome"], "accepted");
    let s = &v["sessions"][0];
    assert_eq!(s["id"], plain);
    assert_eq!(s["rp_all_mm"], 0.1234);
    assert_eq!(s["times"]["total_seconds"], 160.0);
    assert_eq!(s["operator"], "=HYPERLINK(\"x\")");

    // The history page shows RP_all with a link to the run.
    let page = w.admin.get("/history").await;
    assert!(page.html.contains("0.12 mm"), "{}", page.html);
    assert!(page.html.contains("/verifications/"), "{}", page.html);
    // Escaped on the page.
    assert!(
        page.html.contains("table &#34;A&#34;, left")
            || page.html.contains("table &quot;A&quot;, left"),
        "{}",
        page.html
    );
}

#[tokio::test]
async fn drift_flags_beyond_the_threshold_and_calibration_falls_due() {
    let w = world().await;
    let now = uframe::kinds::Timestamp::now();
    let ago = |days: i64| (now - chrono::Duration::days(days)).to_string();
    // Thresholds: 0.5 mm, 0.1°, 90 days (the defaults).
    seed_frame(&w.pool, "bench", 1, 0.0, 0.0, &ago(30)).await;
    seed_frame(&w.pool, "bench", 2, 0.25, 0.0, &ago(20)).await; // 0.25 mm
    seed_frame(&w.pool, "bench", 3, 0.74, 0.0, &ago(10)).await; // 0.49 mm: no flag
    seed_frame(&w.pool, "bench", 4, 0.74, 0.09, &ago(5)).await; // 0.09°: no flag
    seed_frame(&w.pool, "moved", 1, 0.0, 0.0, &ago(30)).await;
    seed_frame(&w.pool, "moved", 2, 0.51, 0.0, &ago(5)).await; // 0.51 mm: flag
    seed_frame(&w.pool, "turned", 1, 0.0, 0.0, &ago(30)).await;
    seed_frame(&w.pool, "turned", 2, 0.0, 0.11, &ago(5)).await; // 0.11°: flag
    seed_frame(&w.pool, "young", 1, 0.0, 0.0, &ago(89)).await;
    seed_frame(&w.pool, "old", 1, 0.0, 0.0, &ago(91)).await;

    let page = w.admin.get("/drift").await;
    assert_eq!(page.status, StatusCode::OK, "{}", page.html);
    let block = |name: &str| {
        let key = format!("data-testid=\"drift-sim-1-station-1-{name}\"");
        let start = page
            .html
            .find(&key)
            .unwrap_or_else(|| panic!("{name}: {}", page.html));
        let end = page.html[start..].find("</section>").unwrap() + start;
        page.html[start..end].to_owned()
    };
    let bench = block("bench");
    assert!(!bench.contains("data-testid=\"jump\""), "{bench}");
    assert!(!bench.contains("data-testid=\"due\""), "{bench}");
    assert!(bench.contains("0.49 mm"), "{bench}");
    assert!(bench.contains("<svg"), "a chart: {bench}");
    for name in ["moved", "turned"] {
        let b = block(name);
        assert_eq!(b.matches("data-testid=\"jump\"").count(), 1, "{b}");
        assert!(
            b.contains("Calibration due") && b.contains("moved or bumped"),
            "{b}"
        );
    }
    assert!(!block("young").contains("data-testid=\"due\""));
    let old = block("old");
    assert!(
        old.contains("Calibration due: the active version is 91 days old"),
        "{old}"
    );

    // The same figures as a library call (what /api/v1/stats/drift returns).
    let report = uframe::reports::drift(&w.store, &Default::default(), now)
        .await
        .unwrap();
    let moved = report.iter().find(|f| f.frame_name == "moved").unwrap();
    assert!(moved.versions[1].jump);
    let json = serde_json::to_value(&moved.due).unwrap();
    assert_eq!(json[0]["reason"], "jump");
}

#[tokio::test]
async fn operators_are_refused_with_a_reason() {
    let w = world().await;
    let olga = user(&w, "olga", Role::Operator).await;
    user(&w, "sam", Role::Supervisor).await;
    let fv = seed_frame(&w.pool, "table-A", 1, 0.0, 0.0, "2025-01-01T00:00:00.000Z").await;
    let operator = Browser::new(&w.server.base);
    operator.login("olga", "secret-password").await;
    let home = operator.get("/").await;
    assert!(!home.html.contains("supervisor-menu"));
    let supervisor = Browser::new(&w.server.base);
    supervisor.login("sam", "secret-password").await;
    assert!(supervisor.get("/").await.html.contains("supervisor-menu"));
    let session = seed_session(
        &w.pool,
        &Seed {
            robot: "sim-1",
            frame_name: "table-A",
            operator: olga,
            method: "best_fit",
            points: 5,
            status: "accepted",
            created_at: "2025-01-01T00:00:00.000Z".into(),
            capture_s: 100,
        },
    )
    .await;
    let detail = format!("/history/{session}");
    let frame = format!("/frames/{fv}");
    let download = format!("/frames/{fv}/download/abb.mod");
    // Each page, and a piece of what it shows the supervisor.
    let session_row = format!("data-session=\"{session}\"");
    let csv_row = format!("\r\n{session},2025-01-01T00:00:00.000Z,sim-1,");
    let json_row = format!("\"id\": {session},");
    let detail_title = format!("<h1>Session #{session} · ");
    for (path, shown) in [
        ("/history", session_row.as_str()),
        ("/history.csv", csv_row.as_str()),
        ("/history.json", json_row.as_str()),
        (detail.as_str(), detail_title.as_str()),
        ("/times", "data-testid=\"step-times\""),
        ("/methods", "Layout layout-5"),
        ("/drift", "data-testid=\"drift-sim-1-station-1-table-A\""),
        (frame.as_str(), "<h1>table-A · version 1</h1>"),
        (download.as_str(), "PERS wobjdata wobj_table_A"),
    ] {
        let page = operator.get(path).await;
        assert_eq!(page.status, StatusCode::FORBIDDEN, "{path}");
        assert!(
            page.html
                .contains("needs the supervisor role; olga is signed in as operator"),
            "{path}: {}",
            page.html
        );
        let page = supervisor.get(path).await;
        assert_eq!(page.status, StatusCode::OK, "{path}: {}", page.html);
        assert!(
            page.html.contains(shown),
            "{path} shows {shown:?}: {}",
            page.html
        );
    }
    // The same figures through the API, with the browser's session.
    for path in ["/api/v1/stats/times", "/api/v1/stats/drift"] {
        let refused = operator.get(path).await;
        assert_eq!(refused.status, StatusCode::FORBIDDEN, "{path}");
        assert!(
            refused
                .html
                .contains("needs the supervisor role; olga is signed in as operator"),
            "{path}: {}",
            refused.html
        );
        assert_eq!(supervisor.get(path).await.status, StatusCode::OK, "{path}");
    }
}

#[tokio::test]
async fn vendor_downloads_state_the_convention_and_the_numbers() {
    let w = world().await;
    // 90° about z, origin at (400, -100, 20) mm.
    let fv = seed_frame(&w.pool, "table-A", 1, 0.0, 90.0, "2025-01-01T00:00:00.000Z").await;
    let page = w.admin.get(&format!("/frames/{fv}")).await;
    assert_eq!(page.status, StatusCode::OK, "{}", page.html);
    assert!(
        page.html
            .contains("P<sub>robot</sub> = M · P<sub>user</sub>")
    );
    assert_eq!(page.html.matches("data-copy").count(), 5);
    assert!(page.html.contains(&format!("href=\"/frames/{fv}/verify\"")));
    let get = |file: &'static str| {
        let b = &w.admin;
        async move {
            let r = b.get(&format!("/frames/{fv}/download/{file}")).await;
            assert_eq!(r.status, StatusCode::OK, "{file}");
            // `Formats::vendor_line` prints a tiny negative as -0.0000; the same number.
            r.html.replace("-0.0000", "0.0000")
        }
    };
    let ur = get("ur.script").await;
    assert!(
        ur.contains("# P_robot = M * P_user; pose p[x, y, z, rx, ry, rz]: metres"),
        "{ur}"
    );
    assert!(
        ur.contains("table_A = p[0.400000, -0.100000, 0.020000, 0.000000, 0.000000, 1.570796]"),
        "{ur}"
    );
    let abb = get("abb.mod").await;
    assert!(
        abb.contains("! P_robot = M * P_user; mm, quaternion w x y z"),
        "{abb}"
    );
    assert!(abb.contains("PERS wobjdata wobj_table_A := [FALSE, TRUE, \"\", [[400.000,-100.000,20.000],[0.70710678,0.00000000,0.00000000,0.70710678]]"), "{abb}");
    let kuka = get("kuka.src").await;
    assert!(
        kuka.contains("; P_robot = M * P_user; X, Y, Z mm; A, B, C degrees"),
        "{kuka}"
    );
    assert!(
        kuka.contains("BASE_DATA[1] = {X 400.000,Y -100.000,Z 20.000,A 90.0000,B 0.0000,C 0.0000}"),
        "{kuka}"
    );
    let fanuc = get("fanuc.txt").await;
    assert!(
        fanuc.contains("! P_robot = M * P_user; X, Y, Z mm; W, P, R degrees"),
        "{fanuc}"
    );
    assert!(
        fanuc.contains("X 400.000  Y -100.000  Z 20.000  W 0.0000  P 0.0000  R 90.0000"),
        "{fanuc}"
    );
    let yaml = get("ros.yaml").await;
    assert!(yaml.contains("# P_robot = M * P_user"), "{yaml}");
    assert!(
        yaml.contains("translation: {x: 0.400000, y: -0.100000, z: 0.020000}"),
        "{yaml}"
    );
    assert!(
        yaml.contains("rotation: {x: 0.000000000, y: 0.000000000, z: 0.707106781, w: 0.707106781}"),
        "{yaml}"
    );
    let sh = get("ros.sh").await;
    assert!(sh.contains("static_transform_publisher 0.400000 -0.100000 0.020000 0.000000000 0.000000000 0.707106781 0.707106781 base_link table_A"), "{sh}");
    let missing = w.admin.get(&format!("/frames/{fv}/download/x.exe")).await;
    assert_eq!(missing.status, StatusCode::NOT_FOUND);
}

#[tokio::test]
async fn a_wizard_session_in_detail() {
    let w = world().await;
    let id = w.admin.start_session("iso5-close", "table-A").await;
    w.admin.action(id, "placement").await;
    for marker in FIVE {
        let page = w.admin.guide_and_capture(id, marker, marker).await;
        assert_eq!(page.status, StatusCode::OK, "{}", page.html);
    }
    assert!(w.admin.action(id, "finish").await.url.ends_with("/result"));
    w.admin.action(id, "accept").await;
    let session = w.store.calib_session(id).await.unwrap().unwrap();
    let fv = session.frame_version_id.unwrap();
    let run = seed_verification(&w.pool, fv, 0.118).await;

    let page = w.admin.get(&format!("/history/{id}")).await;
    assert_eq!(page.status, StatusCode::OK, "{}", page.html);
    let html = &page.html;
    for step in ["Start", "Placement", "Capture", "Result"] {
        assert!(html.contains(&format!("<td>{step}</td>")), "{step}: {html}");
    }
    assert_eq!(html.matches("data-testid=\"burst-").count(), 5, "{html}");
    assert!(html.contains("readings (mm)"));
    assert!(html.contains("data-testid=\"rms\""));
    assert!(
        html.contains(&format!("href=\"/verifications/{run}\"")),
        "{html}"
    );
    assert!(html.contains("0.12 mm"), "{html}");
    assert!(html.contains(&format!("href=\"/frames/{fv}\"")), "{html}");

    let history = w.admin.get("/history").await;
    assert_eq!(session_ids(&history.html), [id]);
    assert!(history.html.contains("0.12 mm"));
    let missing = w.admin.get("/history/999").await;
    assert_eq!(missing.status, StatusCode::NOT_FOUND);
}

/// `/drift` shows a frame's newest 30 versions and says where the older ones are, on the page
/// and over the API, so years of re-calibrations stay readable and fast.
#[tokio::test]
async fn drift_shows_the_newest_versions_and_counts_the_older_ones() {
    let dir = tempfile::tempdir().unwrap();
    let (server, base) = crate::common::start_on_simulator(&db_path(&dir)).await;
    let api = crate::common::api::writer(&base).await;
    let markers: Vec<String> = FIVE.iter().map(|m| m.to_string()).collect();
    for _ in 0..33 {
        let (id, _) =
            crate::common::api::create_session(&api, "sim-1", "iso5-close", "table-A").await;
        crate::common::api::guide_and_capture(&api, id, &markers).await;
        api.post(
            &format!("/api/v1/sessions/{id}/solve"),
            serde_json::json!({}),
        )
        .await;
        // Some of 33 simulated fits come out red; the test needs versions, whatever they are.
        let accepted = api
            .post(
                &format!("/api/v1/sessions/{id}/accept"),
                serde_json::json!({"reason": "the drift test keeps every version"}),
            )
            .await;
        assert_eq!(accepted.status, StatusCode::CREATED, "{}", accepted.json);
    }
    let admin = signed_in(&base).await;
    let page = admin.get("/drift").await;
    assert_eq!(page.status, StatusCode::OK, "{}", page.html);
    assert_eq!(page.html.matches("<tr data-version=").count(), 30);
    assert!(page.html.contains("data-version=\"33\""));
    assert!(!page.html.contains("data-version=\"3\""));
    assert!(
        page.html.contains("The newest 30 versions; 3 older ones"),
        "{}",
        page.html
    );
    let report = api.get("/api/v1/stats/drift").await;
    let frame = &report.json["frames"][0];
    assert_eq!(frame["older_versions"], 3, "{}", report.json);
    assert_eq!(frame["versions"].as_array().unwrap().len(), 30);
    // The oldest shown still has its change from the version before it.
    assert!(frame["versions"][0]["change"].is_object(), "{frame}");
    server.stop().await.unwrap();
}
