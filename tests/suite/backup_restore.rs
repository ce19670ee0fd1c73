//! `uframe admin backup FILE` while a calibration is in progress: the copy passes SQLite's
//! full integrity check, and the server restored from it holds every frame accepted before
//! the backup (and the API token, the users, the session in progress).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use reqwest::StatusCode;
use serde_json::json;

use crate::common::api::{Api, accept_guided, create_session, create_token};
use crate::common::{self, signed_in};

#[tokio::test]
async fn a_backup_taken_during_a_calibration_restores_every_accepted_frame() {
    let dir = tempfile::tempdir().unwrap();
    let database = common::db_path(&dir);
    let (server, base) = common::start_on_simulator(&database).await;
    let api = Api::new(
        &base,
        Some(&create_token(&signed_in(&base).await, "mes", "write").await),
    );
    let accepted = [
        accept_guided(&api, "iso5-close", "table-a").await,
        accept_guided(&api, "iso5-close", "table-b").await,
    ];

    // A calibration goes on (captures being written) while the backup is taken.
    let (session, _) = create_session(&api, "sim-1", "iso5-close", "table-c").await;
    let backed_up = Arc::new(AtomicBool::new(false));
    let capturing = tokio::spawn({
        let api = Api::new(&base, api.token.as_deref());
        let backed_up = backed_up.clone();
        async move {
            let mut rounds = 0;
            while rounds < 5 || !backed_up.load(Ordering::SeqCst) {
                let marker = common::FIVE[rounds % 5];
                rounds += 1;
                for step in ["sim/guide", "captures"] {
                    let r = api
                        .post(
                            &format!("/api/v1/sessions/{session}/{step}"),
                            json!({"marker": marker}),
                        )
                        .await;
                    assert!(r.status.is_success(), "{step} {marker}: {}", r.json);
                }
            }
            rounds
        }
    });
    tokio::time::sleep(Duration::from_millis(100)).await;
    let backup = dir.path().join("backup.db");
    let said = tokio::task::spawn_blocking({
        let (database, backup) = (database.clone(), backup.clone());
        move || {
            let output = common::uframe()
                .args(["admin", "backup"])
                .arg(&backup)
                .arg("--database")
                .arg(&database)
                .timeout(Duration::from_secs(60))
                .output()
                .unwrap();
            assert!(output.status.success(), "{output:?}");
            String::from_utf8(output.stdout).unwrap()
        }
    })
    .await
    .unwrap();
    assert!(said.contains("passes SQLite's quick check"), "{said}");
    println!("{said}");
    backed_up.store(true, Ordering::SeqCst);
    let rounds = capturing.await.unwrap();
    println!("{rounds} captures while the backup was taken");
    server.stop().await.unwrap();

    // A second backup to the same file is refused: a backup never overwrites.
    let again = common::uframe()
        .args(["admin", "backup"])
        .arg(&backup)
        .arg("--database")
        .arg(&database)
        .output()
        .unwrap();
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("exists already"));

    let options = sqlx::sqlite::SqliteConnectOptions::new()
        .filename(&backup)
        .read_only(true);
    let pool = sqlx::SqlitePool::connect_with(options).await.unwrap();
    let (check,): (String,) = sqlx::query_as("PRAGMA integrity_check")
        .fetch_one(&pool)
        .await
        .unwrap();
    assert_eq!(check, "ok");
    pool.close().await;

    // Restore: the copy where `database` points, then start.
    let restored_dir = tempfile::tempdir().unwrap();
    let restored = common::db_path(&restored_dir);
    std::fs::copy(&backup, &restored).unwrap();
    let (server, base) = common::start_on_simulator(&restored).await;
    let api = Api::new(&base, api.token.as_deref());
    for id in accepted {
        let frame = api.get(&format!("/api/v1/frames/{id}")).await;
        assert_eq!(frame.status, StatusCode::OK, "frame {id}: {}", frame.json);
    }
    let open = api.get(&format!("/api/v1/sessions/{session}")).await;
    assert_eq!(open.status, StatusCode::OK, "{}", open.json);
    server.stop().await.unwrap();
}
