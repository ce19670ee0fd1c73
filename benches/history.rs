//! The supervisor history at 100 000 sessions: seeds a fresh SQLite file (20 operators, four
//! robots, three stations, 70 % accepted with a frame version, 5 % of those verified, four
//! step visits each), then times a backup (`uframe admin backup`), the first page, filtered
//! pages, a deep cursor page, the full CSV export and the times report. Prints the median and the slowest of several runs.
//!
//! `cargo bench --bench history` (`-- 20000` seeds fewer sessions; under `cargo test` it seeds
//! 2 000, as a smoke test).

// A panic in a test or a bench is its failure, with the place it failed.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::future::Future;
use std::time::{Duration, Instant};

use sqlx::SqlitePool;
use uframe::kinds::Timestamp;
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
    let export = || {
        let store = store.clone();
        async move {
            let entries = reports::all_history(&store, &HistoryFilter::default())
                .await
                .expect("the history");
            let csv = reports::history_csv(&entries);
            assert!(csv.len() > entries.len() * 50);
        }
    };
    time(&format!("CSV export ({sessions} rows)"), 3, export).await;
    let times = || {
        let store = store.clone();
        async move {
            let report = reports::times(&store, &HistoryFilter::default())
                .await
                .expect("the report");
            assert!(!report.by_method.is_empty());
        }
    };
    time("times report (all accepted)", 3, times).await;
    store.close().await;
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
