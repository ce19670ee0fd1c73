//! The supervisor history at 100 000 sessions: seeds a fresh SQLite file (20 operators, four
//! robots, three stations, 70 % accepted with a frame version, 5 % of those verified, four
//! step visits each), then times a backup (`uframe admin backup`), the first page, filtered
//! pages, a deep cursor page, the times, methods and drift figures, and the CSV and JSON
//! exports (first chunk, whole, peak memory growth). Then it starts the server on the same file
//! and times the exports, `/times`, `/methods`, `/drift` and their API routes over HTTP
//! (first byte, whole). Prints the median and the slowest (or the median) of several runs.
//!
//! `cargo bench --bench history` (`-- 20000` seeds fewer sessions; under `cargo test` it seeds
//! 2 000, as a smoke test).

// A panic in a test or a bench is its failure, with the place it failed.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::future::Future;
use std::time::{Duration, Instant};

use futures::StreamExt;
use reqwest::Client;
use sqlx::SqlitePool;
use uframe::auth::{hash_secret, issue_api_token};
use uframe::config::{Settings, Thresholds};
use uframe::fleet::Fleet;
use uframe::kinds::{Role, Timestamp, TokenScope};
use uframe::reports::{self, Cursor, HistoryFilter};
use uframe::store::{Integrity, Store};

const ROBOTS: [&str; 4] = ["ur-1", "ur-2", "abb-1", "kuka-1"];
const STATIONS: [&str; 3] = ["station-1", "station-2", "station-3"];
const PAGE: i64 = 50;

fn main() {
    // `cargo bench` passes --bench; `cargo test --all-targets` runs this as a quick smoke test.
    let benching = std::env::args().any(|a| a == "--bench");
    let sessions: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(if benching { 100_000 } else { 2_000 });
    let runtime = tokio::runtime::Runtime::new().expect("a tokio runtime");
    runtime.block_on(run(sessions));
}

async fn run(sessions: usize) {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let path = dir.path().join("history.db");
    let store = Store::open(&path).await.expect("the store opens");
    let pool = SqlitePool::connect(&format!("sqlite://{}", path.display()))
        .await
        .expect("a second connection");
    let started = Instant::now();
    seed(&pool, sessions).await.expect("seeding");
    println!(
        "seeded {sessions} sessions in {:.1} s",
        started.elapsed().as_secs_f64()
    );

    // `uframe admin backup` on this database: its size and time.
    let backup = dir.path().join("backup.db");
    let started = Instant::now();
    let integrity = store.backup_into(&backup).await.expect("a backup");
    assert_eq!(integrity, Integrity::Ok);
    println!(
        "backup of {sessions} sessions: {:.1} MB in {:.2} s, quick check included",
        std::fs::metadata(&backup).expect("the backup").len() as f64 / 1e6,
        started.elapsed().as_secs_f64()
    );

    let all = HistoryFilter::default();
    let by_robot = HistoryFilter {
        robot: Some("ur-2".into()),
        ..Default::default()
    };
    let by_frame = HistoryFilter {
        robot: Some("abb-1".into()),
        station: Some("station-2".into()),
        frame_name: Some("table-B".into()),
        ..Default::default()
    };
    let by_operator_and_method = HistoryFilter {
        operator: Some("operator-7".into()),
        method: Some("three_point".into()),
        ..Default::default()
    };
    // Roughly 90 % of the way down the newest-first list.
    let deep = Cursor {
        created_at: created_at(sessions / 10),
        id: (sessions / 10) as i64 + 1,
    };

    let page = |filter: HistoryFilter, after: Option<Cursor>| {
        let store = store.clone();
        move || {
            let (store, filter, after) = (store.clone(), filter.clone(), after.clone());
            async move {
                let p = reports::history_page(&store, &filter, after.as_ref(), PAGE)
                    .await
                    .expect("a page");
                assert!(!p.entries.is_empty());
            }
        }
    };
    time("first page (50 rows)", 30, page(all.clone(), None)).await;
    time("filtered page: robot", 30, page(by_robot, None)).await;
    time(
        "filtered page: robot + station + frame",
        30,
        page(by_frame, None),
    )
    .await;
    time(
        "filtered page: operator + method",
        30,
        page(by_operator_and_method, None),
    )
    .await;
    time(
        "deep cursor page (row ~90 %)",
        30,
        page(all.clone(), Some(deep)),
    )
    .await;
    let figures = |what: &'static str| {
        let store = store.clone();
        move || {
            let store = store.clone();
            async move {
                let all = HistoryFilter::default();
                match what {
                    "times" => assert!(
                        !reports::times(&store, &all)
                            .await
                            .unwrap()
                            .by_method
                            .is_empty()
                    ),
                    "methods" => assert!(!reports::methods(&store, &all).await.unwrap().is_empty()),
                    _ => assert!(
                        !reports::drift(&store, &Thresholds::default(), Timestamp::now())
                            .await
                            .unwrap()
                            .is_empty()
                    ),
                }
            }
        }
    };
    time("times report (reports::times)", 5, figures("times")).await;
    time("methods compared (reports::methods)", 5, figures("methods")).await;
    time("drift (reports::drift)", 3, figures("drift")).await;
    for format in ["csv", "json"] {
        export(&store, format, sessions).await;
    }
    store.close().await;
    over_http(&path, sessions).await;
}

/// One export through `reports`: the time to its first chunk and to its end, its size, and
/// how far the process's resident memory rose above where it was before (peak, VmHWM).
async fn export(store: &Store, format: &str, sessions: usize) {
    let mut took = Vec::new();
    for _ in 0..3 {
        let before = reset_peak_rss_kb();
        let start = Instant::now();
        let all = HistoryFilter::default();
        let mut chunks = if format == "csv" {
            reports::history_csv(store, &all).await.unwrap().boxed()
        } else {
            reports::history_json(store, &all).await.unwrap().boxed()
        };
        let mut first = None;
        let mut bytes = 0;
        while let Some(chunk) = chunks.next().await {
            bytes += chunk.unwrap().len();
            first.get_or_insert_with(|| start.elapsed());
        }
        took.push((
            first.unwrap(),
            start.elapsed(),
            bytes,
            peak_rss_kb() - before,
        ));
    }
    took.sort_by_key(|t| t.1);
    let (first, total, bytes, grew_kb) = took[1];
    println!(
        "{:<45} first chunk {:>7.2} ms   whole {:>8.2} ms   {:.1} MB   peak RSS +{:.1} MB   (median of 3)",
        format!(
            "{} export, reports ({sessions} rows)",
            format.to_uppercase()
        ),
        first.as_secs_f64() * 1000.0,
        total.as_secs_f64() * 1000.0,
        bytes as f64 / 1e6,
        grew_kb as f64 / 1024.0
    );
}

/// The same figures through the running server: the pages as a signed-in supervisor, the API
/// with a token, the exports' first byte and last byte as the client sees them.
async fn over_http(path: &std::path::Path, sessions: usize) {
    let settings = Settings {
        bind: "127.0.0.1:0".parse().unwrap(),
        database: path.to_owned(),
        ..Settings::default()
    };
    // The seeded history has users already, so no first admin is made: one is added.
    let store = Store::open(path).await.unwrap();
    let hash = hash_secret(PASSWORD).unwrap();
    let admin = store
        .create_user(ADMIN, Role::Admin, &hash, None, None)
        .await
        .unwrap();
    let token = issue_api_token(&store, "bench", TokenScope::Read, admin)
        .await
        .unwrap()
        .token;
    store.close().await;
    let fleet = Fleet::from_settings(&settings).unwrap();
    let server = uframe::server::start(settings, fleet).await.unwrap();
    let base = format!("http://{}", server.addr);
    let browser = Client::builder().cookie_store(true).build().unwrap();
    let login = browser
        .get(format!("{base}/login"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    let login_token = field(&login, "login_token");
    let home = browser
        .post(format!("{base}/login"))
        .form(&[
            ("login_token", login_token.as_str()),
            ("name", ADMIN),
            ("secret", PASSWORD),
        ])
        .send()
        .await
        .unwrap();
    assert!(home.status().is_success(), "sign-in: {}", home.status());
    let api = Client::new();
    let get = |client: &Client, url: String, bearer: bool| {
        let request = client.get(url);
        if bearer {
            request.bearer_auth(&token)
        } else {
            request
        }
    };
    for (what, url, bearer) in [
        (
            format!("GET /history.csv ({sessions} rows)"),
            format!("{base}/history.csv"),
            false,
        ),
        (
            format!("GET /history.json ({sessions} rows)"),
            format!("{base}/history.json"),
            false,
        ),
        ("GET /times (page)".into(), format!("{base}/times"), false),
        (
            "GET /api/v1/stats/times".into(),
            format!("{base}/api/v1/stats/times"),
            true,
        ),
        (
            "GET /methods (page)".into(),
            format!("{base}/methods"),
            false,
        ),
        ("GET /drift (page)".into(), format!("{base}/drift"), false),
        (
            "GET /api/v1/stats/drift".into(),
            format!("{base}/api/v1/stats/drift"),
            true,
        ),
    ] {
        let client = if bearer { &api } else { &browser };
        let mut took = Vec::new();
        for _ in 0..3 {
            let start = Instant::now();
            let mut response = get(client, url.clone(), bearer).send().await.unwrap();
            assert!(
                response.status().is_success(),
                "{what}: {}",
                response.status()
            );
            let mut first = None;
            let mut bytes = 0;
            while let Some(chunk) = response.chunk().await.unwrap() {
                bytes += chunk.len();
                first.get_or_insert_with(|| start.elapsed());
            }
            took.push((first.unwrap_or_default(), start.elapsed(), bytes));
        }
        took.sort_by_key(|t| t.1);
        let (first, total, bytes) = took[1];
        println!(
            "{what:<45} first byte {:>8.2} ms   whole {:>8.2} ms   {:.2} MB   (median of 3, over HTTP)",
            first.as_secs_f64() * 1000.0,
            total.as_secs_f64() * 1000.0,
            bytes as f64 / 1e6
        );
    }
    server.stop().await.unwrap();
}

const ADMIN: &str = "bench-admin";
const PASSWORD: &str = "bench-password";

/// The value of a form's hidden field.
fn field(html: &str, name: &str) -> String {
    let at = html.find(&format!("name=\"{name}\"")).expect("the field");
    let value = &html[at..][html[at..].find("value=\"").expect("its value") + 7..];
    value[..value.find('"').unwrap()].to_owned()
}

/// Forgets the process's peak resident memory (Linux: `5` to `clear_refs` sets VmHWM to the
/// current VmRSS) and returns the current resident memory, kB.
fn reset_peak_rss_kb() -> i64 {
    // Without the file (not Linux) the growth reads as the whole peak.
    let _ = std::fs::write("/proc/self/clear_refs", "5");
    status_kb("VmRSS")
}

fn peak_rss_kb() -> i64 {
    status_kb("VmHWM")
}

fn status_kb(key: &str) -> i64 {
    std::fs::read_to_string("/proc/self/status")
        .unwrap_or_default()
        .lines()
        .find_map(|l| l.strip_prefix(&format!("{key}:")))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0)
}

/// Runs `f` `runs` times after one warm-up and prints the median and the slowest.
async fn time<F, Fut>(what: &str, runs: usize, f: F)
where
    F: Fn() -> Fut,
    Fut: Future<Output = ()>,
{
    f().await;
    let mut took: Vec<Duration> = Vec::with_capacity(runs);
    for _ in 0..runs {
        let start = Instant::now();
        f().await;
        took.push(start.elapsed());
    }
    took.sort();
    let ms = |d: Duration| d.as_secs_f64() * 1000.0;
    println!(
        "{what:<45} median {:>9.2} ms   max {:>9.2} ms   ({runs} runs)",
        ms(took[runs / 2]),
        ms(took[runs - 1])
    );
}

/// Session `i` starts 10 minutes after session `i − 1`, from 2023-01-01.
fn created_at(i: usize) -> Timestamp {
    let base: Timestamp = "2023-01-01T06:00:00.000Z".parse().expect("a time");
    base + chrono::Duration::minutes(10 * i as i64)
}

async fn seed(pool: &SqlitePool, sessions: usize) -> Result<(), sqlx::Error> {
    let mut tx = pool.begin().await?;
    let now = created_at(0);
    for n in 0..20 {
        sqlx::query(
            "INSERT INTO users (name, role, password_hash, created_at) VALUES (?, 'operator', 'x', ?)",
        )
        .bind(format!("operator-{n}"))
        .bind(now)
        .execute(&mut *tx)
        .await?;
    }
    let five = r#"[{"name":"P1","x":0,"y":0},{"name":"P2","x":200,"y":0},{"name":"P3","x":200,"y":150},{"name":"P4","x":0,"y":150},{"name":"P5","x":100,"y":75}]"#;
    let three =
        r#"[{"name":"O","x":0,"y":0},{"name":"X","x":200,"y":0},{"name":"Y","x":0,"y":150}]"#;
    let matrix = "[[1,0,0,400],[0,1,0,-100],[0,0,1,20],[0,0,0,1]]";
    let mut versions = std::collections::HashMap::<(usize, usize, usize), i64>::new();
    for i in 0..sessions {
        // A cheap deterministic spread of robots, operators, methods and outcomes.
        let h = i.wrapping_mul(2_654_435_761) % 1_000_003;
        let (robot, station, frame) = (h % 4, (h / 4) % 3, (h / 12) % 3);
        // Independent of the operator (h % 20), so every operator has both methods.
        let three_point = (h / 20) % 5 < 2;
        let status = match h % 10 {
            0..=6 => "accepted",
            7 | 8 => "discarded",
            _ => "open",
        };
        let at = created_at(i);
        let frame_name = ["table-A", "table-B", "fixture"][frame];
        let id = sqlx::query(
            "INSERT INTO calib_sessions (robot, station, frame_name, layout_name,
                layout_markers_json, method, status, step, operator_id, created_at, updated_at)
             VALUES (?, ?, ?, ?, ?, ?, ?, 'result', ?, ?, ?)",
        )
        .bind(ROBOTS[robot])
        .bind(STATIONS[station])
        .bind(frame_name)
        .bind(if three_point {
            "pendant-3"
        } else {
            "iso5-close"
        })
        .bind(if three_point { three } else { five })
        .bind(if three_point {
            "three_point"
        } else {
            "best_fit"
        })
        .bind(status)
        .bind((h % 20) as i64 + 1)
        .bind(at)
        .bind(at)
        .execute(&mut *tx)
        .await?
        .last_insert_rowid();
        let t0 = at;
        let mut t = t0;
        for (step, secs) in [
            ("start", 15),
            ("placement", 30),
            (
                "capture",
                if three_point { 90 } else { 160 } + (h % 60) as i64,
            ),
            ("result", 20),
        ] {
            let end = t + chrono::Duration::seconds(secs);
            sqlx::query(
                "INSERT INTO session_steps (session_id, step, started_at, ended_at)
                 VALUES (?, ?, ?, ?)",
            )
            .bind(id)
            .bind(step)
            .bind(t)
            .bind(end)
            .execute(&mut *tx)
            .await?;
            t = end;
        }
        if status == "accepted" {
            let version = versions.entry((robot, station, frame)).or_insert(0);
            *version += 1;
            let fv = sqlx::query(
                "INSERT INTO frame_versions (robot, station, frame_name, version, matrix_json,
                    method, points, rms_mm, quality_json, session_id, accepted_by, accepted_at)
                 VALUES (?, ?, ?, ?, ?, ?, ?, ?, '{}', ?, 1, ?)",
            )
            .bind(ROBOTS[robot])
            .bind(STATIONS[station])
            .bind(frame_name)
            .bind(*version)
            .bind(matrix)
            .bind(if three_point {
                "three_point"
            } else {
                "best_fit"
            })
            .bind(if three_point { 3 } else { 5 })
            .bind(if three_point {
                0.0
            } else {
                0.05 + (h % 50) as f64 / 1000.0
            })
            .bind(id)
            .bind(t)
            .execute(&mut *tx)
            .await?
            .last_insert_rowid();
            sqlx::query("UPDATE calib_sessions SET frame_version_id = ? WHERE id = ?")
                .bind(fv)
                .bind(id)
                .execute(&mut *tx)
                .await?;
            if h % 20 == 0 {
                let run = sqlx::query(
                    "INSERT INTO verification_runs (kind, robot, frame_version_id, session_id,
                        measurement, cycles, spec_json, created_by, created_at)
                     VALUES ('frame_fixed', ?, ?, ?, 'probe_1d', 30, '{}', 1, ?)",
                )
                .bind(ROBOTS[robot])
                .bind(fv)
                .bind(id)
                .bind(t)
                .execute(&mut *tx)
                .await?
                .last_insert_rowid();
                sqlx::query(
                    "INSERT INTO verification_results (run_id, rp_all_mm, result_json, computed_at)
                     VALUES (?, ?, '{}', ?)",
                )
                .bind(run)
                .bind(if three_point { 0.33 } else { 0.12 })
                .bind(t)
                .execute(&mut *tx)
                .await?;
            }
        }
    }
    // No ANALYZE: the server never runs one, so the planner sees what it sees on the line.
    tx.commit().await?;
    Ok(())
}
