//! The figures SQLite adds up (`/times`, `/methods`, from `session_times`) against the
//! computation they replaced: every session's step visits read one by one, timed by
//! `session::StepTimes::new`, grouped and summarised in Rust. And the streamed JSON export
//! against `serde_json::to_string_pretty` of the whole document.
//!
//! The history is seeded straight into SQLite: several operators, methods and layouts over
//! several weeks, open, accepted and discarded sessions, a step visited twice, a visit ended
//! after it was stored (the triggers' update path), fits with an RMS and verified frames.

use std::collections::BTreeMap;

use futures::StreamExt;
use serde::Serialize;
use sqlx::SqlitePool;
use uframe::kinds::{SessionStatus, Step, Timestamp};
use uframe::reports::{self, HistoryEntry, HistoryFilter, Summary};
use uframe::session::StepTimes;
use uframe::store::Store;

struct Seeded {
    store: Store,
    _dir: tempfile::TempDir,
}

/// 60 sessions from 2025-01-01, one every 9 hours, spread over 3 operators, 2 methods,
/// 3 outcomes; times vary by session so every group has a spread.
async fn seed() -> Seeded {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("figures.db");
    let store = Store::open(&path).await.unwrap();
    let pool = SqlitePool::connect(&format!("sqlite://{}", path.display()))
        .await
        .unwrap();
    let base: Timestamp = "2025-01-01T06:00:00.000Z".parse().unwrap();
    for name in ["ann", "bob", "cem"] {
        sqlx::query(
            "INSERT INTO users (name, role, password_hash, created_at)
             VALUES (?, 'operator', 'x', ?)",
        )
        .bind(name)
        .bind(base)
        .execute(&pool)
        .await
        .unwrap();
    }
    for i in 0..60i64 {
        let three = i % 3 == 0;
        let status = match i % 5 {
            0 => "open",
            1 => "discarded",
            _ => "accepted",
        };
        let at = base + chrono::Duration::hours(9 * i);
        let markers = if three { "[1,2,3]" } else { "[1,2,3,4,5]" };
        let id = sqlx::query(
            "INSERT INTO calib_sessions (robot, station, frame_name, layout_name,
                layout_markers_json, method, status, step, operator_id, created_at, updated_at)
             VALUES ('sim-1', 'station-1', 'table', ?, ?, ?, ?, 'capture', ?, ?, ?)",
        )
        .bind(if three { "pendant-3" } else { "iso5" })
        .bind(markers)
        .bind(if three { "three_point" } else { "best_fit" })
        .bind(status)
        .bind(i % 3 + 1)
        .bind(at)
        .bind(at)
        .execute(&pool)
        .await
        .unwrap()
        .last_insert_rowid();
        // Milliseconds that do not add up to whole seconds, and a capture visited twice.
        let mut t = at;
        let mut visit = |step: &str, ms: i64, open: bool| {
            let (from, to) = (t, t + chrono::Duration::milliseconds(ms));
            t = to;
            (step.to_owned(), from, (!open).then_some(to))
        };
        let visits = [
            visit("start", 10_000 + 37 * i, false),
            visit("placement", 20_000 + 1_001 * (i % 7), false),
            visit("capture", 90_000 + 2_333 * (i % 11), false),
            visit("result", 5_000 + 17 * i, false),
            visit("capture", 15_000 + 999 * (i % 4), status == "open"),
        ];
        for (step, from, to) in visits {
            sqlx::query(
                "INSERT INTO session_steps (session_id, step, started_at, ended_at)
                 VALUES (?, ?, ?, ?)",
            )
            .bind(id)
            .bind(step)
            .bind(from)
            .bind(to)
            .execute(&pool)
            .await
            .unwrap();
        }
        if status == "accepted" {
            let fv = sqlx::query(
                "INSERT INTO frame_versions (robot, station, frame_name, version, matrix_json,
                    method, points, rms_mm, quality_json, session_id, accepted_by, accepted_at)
                 VALUES ('sim-1', 'station-1', 'table', ?, '[[1,0,0,400],[0,1,0,0],[0,0,1,0],[0,0,0,1]]',
                    ?, ?, ?, '{}', ?, 1, ?)",
            )
            .bind(id)
            .bind(if three { "three_point" } else { "best_fit" })
            .bind(if three { 3 } else { 5 })
            .bind(if three { 0.0 } else { 0.05 + i as f64 / 997.0 })
            .bind(id)
            .bind(t)
            .execute(&pool)
            .await
            .unwrap()
            .last_insert_rowid();
            sqlx::query("UPDATE calib_sessions SET frame_version_id = ? WHERE id = ?")
                .bind(fv)
                .bind(id)
                .execute(&pool)
                .await
                .unwrap();
            if i % 4 == 2 {
                let run = sqlx::query(
                    "INSERT INTO verification_runs (kind, robot, frame_version_id, session_id,
                        measurement, cycles, spec_json, created_by, created_at)
                     VALUES ('frame_fixed', 'sim-1', ?, ?, 'probe_1d', 30, '{}', 1, ?)",
                )
                .bind(fv)
                .bind(id)
                .bind(t)
                .execute(&pool)
                .await
                .unwrap()
                .last_insert_rowid();
                sqlx::query(
                    "INSERT INTO verification_results (run_id, rp_all_mm, result_json, computed_at)
                     VALUES (?, ?, '{}', ?)",
                )
                .bind(run)
                .bind(0.1 + i as f64 / 1000.0)
                .bind(t)
                .execute(&pool)
                .await
                .unwrap();
            }
        }
    }
    // A visit that ends after it was stored, as the wizard ends a step: the update trigger.
    sqlx::query(
        "UPDATE session_steps SET ended_at = strftime('%Y-%m-%dT%H:%M:%fZ', started_at, '+42.123 seconds')
         WHERE id = (SELECT MAX(id) FROM session_steps WHERE ended_at IS NULL)",
    )
    .execute(&pool)
    .await
    .unwrap();
    pool.close().await;
    Seeded { store, _dir: dir }
}

/// A history entry and its times computed the old way, from its visits.
type OldEntry = (HistoryEntry, StepTimes);

/// Every session of the filter, its times computed the old way: from its visits.
async fn old_entries(s: &Seeded, filter: &HistoryFilter) -> Vec<OldEntry> {
    let page = reports::history_page(&s.store, filter, None, 500)
        .await
        .unwrap();
    assert!(page.next.is_none());
    let mut all = Vec::new();
    for entry in page.entries {
        let visits = s.store.step_times(entry.row.id).await.unwrap();
        let old = StepTimes::new(&visits, Timestamp::now());
        all.push((entry, old));
    }
    all
}

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-9 * a.abs().max(1.0),
        "{what}: SQL {a} against Rust {b}"
    );
}

fn same_summary(sql: &Summary, old: &Summary, what: &str) {
    assert_eq!(sql.n, old.n, "{what}: n");
    close(sql.mean, old.mean, &format!("{what}: mean"));
    close(sql.sd, old.sd, &format!("{what}: sd"));
}

fn seconds_of(times: &StepTimes, step: Step) -> f64 {
    times.steps.iter().find(|s| s.step == step).unwrap().seconds
}

#[tokio::test]
async fn the_summary_table_times_each_session_as_its_visits_do() {
    let s = seed().await;
    let entries = old_entries(&s, &HistoryFilter::default()).await;
    assert_eq!(entries.len(), 60);
    for (entry, old) in &entries {
        let running = entry.row.outcome == SessionStatus::Open;
        for step in Step::ALL {
            let (new, old) = (seconds_of(&entry.times, step), seconds_of(old, step));
            // A running visit counts up to each read's own "now".
            if running && step == Step::Capture {
                assert!(
                    (new - old).abs() < 5.0,
                    "session {}: {new} {old}",
                    entry.row.id
                );
            } else {
                assert_eq!(new, old, "session {} {step:?}", entry.row.id);
            }
        }
    }
}

#[tokio::test]
async fn times_in_sql_equal_the_old_computation() {
    let s = seed().await;
    for filter in [
        HistoryFilter::default(),
        HistoryFilter {
            operator: Some("bob".into()),
            ..Default::default()
        },
    ] {
        let accepted = HistoryFilter {
            outcome: Some(SessionStatus::Accepted),
            ..filter.clone()
        };
        let entries = old_entries(&s, &accepted).await;
        let report = reports::times(&s.store, &filter).await.unwrap();

        let mut by_method: BTreeMap<(String, i64), Vec<&StepTimes>> = BTreeMap::new();
        let mut by_operator: BTreeMap<(String, String, i64), Vec<f64>> = BTreeMap::new();
        let mut by_week: BTreeMap<chrono::NaiveDate, Vec<f64>> = BTreeMap::new();
        for (e, old) in &entries {
            let method = (e.row.method.name().to_owned(), e.row.points);
            by_method.entry(method.clone()).or_default().push(old);
            by_operator
                .entry((e.row.operator.clone(), method.0, method.1))
                .or_default()
                .push(old.total_seconds);
            let day = e.row.created_at.as_utc().date_naive();
            let monday = day
                - chrono::Duration::days(
                    chrono::Datelike::weekday(&day).num_days_from_monday() as i64
                );
            by_week.entry(monday).or_default().push(old.total_seconds);
        }

        assert_eq!(report.by_method.len(), by_method.len());
        for (sql, ((method, points), group)) in report.by_method.iter().zip(&by_method) {
            assert_eq!((&sql.method.method, sql.method.points), (method, *points));
            let totals: Vec<f64> = group.iter().map(|t| t.total_seconds).collect();
            same_summary(&sql.total_s, &Summary::of(&totals).unwrap(), method);
            assert_eq!(sql.steps.len(), Step::ALL.len());
            for (step_sql, step) in sql.steps.iter().zip(Step::ALL) {
                assert_eq!(step_sql.step, step);
                let values: Vec<f64> = group.iter().map(|t| seconds_of(t, step)).collect();
                same_summary(
                    &step_sql.seconds,
                    &Summary::of(&values).unwrap(),
                    &format!("{method} {step:?}"),
                );
            }
        }
        assert_eq!(report.by_operator.len(), by_operator.len());
        for (sql, ((operator, method, points), totals)) in
            report.by_operator.iter().zip(&by_operator)
        {
            assert_eq!(
                (&sql.operator, &sql.method.method, sql.method.points),
                (operator, method, *points)
            );
            same_summary(&sql.total_s, &Summary::of(totals).unwrap(), operator);
        }
        assert_eq!(report.by_week.len(), by_week.len());
        assert!(report.by_week.len() >= 3);
        for (sql, (week, totals)) in report.by_week.iter().zip(&by_week) {
            assert_eq!(&sql.week_start, week);
            same_summary(
                &sql.total_s,
                &Summary::of(totals).unwrap(),
                &week.to_string(),
            );
        }
    }
}

#[tokio::test]
async fn methods_in_sql_equal_the_old_computation() {
    let s = seed().await;
    let accepted = HistoryFilter {
        outcome: Some(SessionStatus::Accepted),
        ..Default::default()
    };
    let entries = old_entries(&s, &accepted).await;
    let mut groups: BTreeMap<(String, i64, String), Vec<&OldEntry>> = BTreeMap::new();
    for e in &entries {
        let r = &e.0.row;
        groups
            .entry((r.layout.clone(), r.points, r.method.name().to_owned()))
            .or_default()
            .push(e);
    }
    let layouts = reports::methods(&s.store, &HistoryFilter::default())
        .await
        .unwrap();
    let rows: Vec<(&str, &reports::MethodRow)> = layouts
        .iter()
        .flat_map(|l| l.rows.iter().map(move |r| (l.layout.as_str(), r)))
        .collect();
    assert_eq!(rows.len(), groups.len());
    for ((layout, row), ((old_layout, points, method), group)) in rows.iter().zip(&groups) {
        assert_eq!(
            (*layout, row.method.points, &row.method.method),
            (old_layout.as_str(), *points, method)
        );
        assert_eq!(row.sessions, group.len());
        let rms: Vec<f64> = group.iter().filter_map(|e| e.0.row.rms_mm).collect();
        let rp: Vec<f64> = group.iter().filter_map(|e| e.0.row.rp_all_mm).collect();
        let time: Vec<f64> = group.iter().map(|e| e.1.total_seconds).collect();
        close(
            row.mean_rms_mm.unwrap(),
            Summary::of(&rms).unwrap().mean,
            "rms",
        );
        assert_eq!(row.verified, rp.len());
        assert!(
            row.verified > 0,
            "{layout}: a verified frame in every group"
        );
        let rp_old = Summary::of(&rp).unwrap();
        close(row.mean_rp_all_mm.unwrap(), rp_old.mean, "rp mean");
        close(row.rp_all_sd_mm.unwrap(), rp_old.sd, "rp sd");
        close(
            row.mean_time_s.unwrap(),
            Summary::of(&time).unwrap().mean,
            "time",
        );
    }
}

/// The document the JSON export was before it streamed.
#[derive(Serialize)]
struct WholeDocument<'a> {
    filter: &'a HistoryFilter,
    count: usize,
    units: &'static str,
    sessions: &'a [HistoryEntry],
}

#[tokio::test]
async fn the_streamed_json_is_the_whole_document_byte_for_byte() {
    let s = seed().await;
    for filter in [
        HistoryFilter::default(),
        HistoryFilter {
            outcome: Some(SessionStatus::Discarded),
            operator: Some("cem".into()),
            ..Default::default()
        },
        // Matches nothing: `"sessions": []`.
        HistoryFilter {
            robot: Some("nowhere".into()),
            ..Default::default()
        },
    ] {
        // Only ended sessions: a running one's time moves between two reads.
        let ended = HistoryFilter {
            outcome: filter.outcome.or(Some(SessionStatus::Accepted)),
            ..filter
        };
        let entries = reports::history_page(&s.store, &ended, None, 500)
            .await
            .unwrap()
            .entries;
        let whole = serde_json::to_string_pretty(&WholeDocument {
            filter: &ended,
            count: entries.len(),
            units: "lengths mm, times s, timestamps UTC",
            sessions: &entries,
        })
        .unwrap();
        let chunks: Vec<String> = reports::history_json(&s.store, &ended)
            .await
            .unwrap()
            .map(|c| c.unwrap())
            .collect()
            .await;
        assert_eq!(chunks.concat(), whole);
    }
}
