//! A database the server cannot use says why, once, and the server does not start on it: a
//! file damaged deep inside (found by SQLite's quick check), a missing directory, a path under
//! a regular file, a read-only directory. Damage done while serving shows on `/healthz`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use reqwest::StatusCode;
use serde_json::Value;

use crate::common;

const PAGE: u64 = 4096;

/// A database as the server leaves it, holding about 1 MB of kept API answers (so it has a
/// few hundred pages), checkpointed and closed.
async fn seeded_database(dir: &Path) -> PathBuf {
    let path = dir.join("uframe.db");
    let (server, _) = common::start_on_simulator(&path).await;
    server.stop().await.unwrap();
    let options = sqlx::sqlite::SqliteConnectOptions::new().filename(&path);
    let pool = sqlx::SqlitePool::connect_with(options).await.unwrap();
    for n in 0..500 {
        sqlx::query(
            "INSERT INTO idempotency_keys (principal, key, route, request_hash, status, body,
                created_at) VALUES ('p', ?, 'POST /x', 'h', 201, ?, '2026-12-15T00:00:00.000Z')",
        )
        .bind(format!("k-{n}"))
        .bind(vec![b'b'; 2000])
        .execute(&pool)
        .await
        .unwrap();
    }
    sqlx::query("PRAGMA wal_checkpoint(TRUNCATE)")
        .execute(&pool)
        .await
        .unwrap();
    pool.close().await;
    path
}

/// Overwrites four pages at 60 % of the file with garbage: the header and the schema at its
/// start stay intact, so only a check of every page finds it.
fn damage(path: &Path) {
    use std::io::{Seek, SeekFrom, Write};
    let pages = std::fs::metadata(path).unwrap().len() / PAGE;
    assert!(pages > 100, "{pages} pages");
    let mut file = std::fs::OpenOptions::new().write(true).open(path).unwrap();
    file.seek(SeekFrom::Start(pages * 6 / 10 * PAGE)).unwrap();
    file.write_all(&vec![0x5a; 4 * PAGE as usize]).unwrap();
    file.sync_all().unwrap();
}

/// `uframe serve` on `database`: it must refuse to start; its output, both streams.
fn refused_start(database: &Path) -> String {
    let output = common::uframe()
        .args(["serve", "--bind", "127.0.0.1:0", "--database"])
        .arg(database)
        .env("UFRAME_ADMIN_PASSWORD", common::ADMIN_PASSWORD)
        .timeout(Duration::from_secs(30))
        .output()
        .unwrap();
    assert!(
        !output.status.success(),
        "the server started on {database:?}"
    );
    let out = String::from_utf8_lossy(&output.stdout).into_owned();
    out + &String::from_utf8_lossy(&output.stderr)
}

/// `text` says `phrase` exactly once, and never SQLite's bare code.
fn says_once(text: &str, phrase: &str) {
    assert_eq!(
        text.matches(phrase).count(),
        1,
        "{phrase:?} once in:\n{text}"
    );
    assert!(!text.contains("code: 14"), "{text}");
}

#[tokio::test]
async fn a_copy_damaged_deep_inside_is_refused_at_start_with_the_file_and_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let original = seeded_database(dir.path()).await;
    let copy = dir.path().join("copy.db");
    std::fs::copy(&original, &copy).unwrap();
    damage(&copy);

    let said = refused_start(&copy);
    println!("{said}");
    says_once(
        &said,
        &format!("cannot open the database {}", copy.display()),
    );
    says_once(
        &said,
        "the file is damaged (SQLite's integrity check found: ",
    );
    assert!(said.contains("restore the last backup"), "{said}");
    // The undamaged original still starts.
    let (server, _) = common::start_on_simulator(&original).await;
    server.stop().await.unwrap();
}

#[tokio::test]
async fn damage_done_while_serving_shows_on_healthz() {
    let dir = tempfile::tempdir().unwrap();
    let path = seeded_database(dir.path()).await;
    let mut settings = common::settings(&path);
    settings.integrity_check_interval_s = 1;
    let (server, base, _) = common::start_with(settings).await;
    let healthz = || async {
        let r = reqwest::get(format!("{base}/healthz")).await.unwrap();
        (r.status(), r.json::<Value>().await.unwrap())
    };
    assert_eq!(healthz().await.0, StatusCode::OK);

    damage(&path);
    let started = Instant::now();
    let (status, body) = loop {
        let (status, body) = healthz().await;
        if status != StatusCode::OK || started.elapsed() > Duration::from_secs(10) {
            break (status, body);
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE, "{body}");
    assert_eq!(body["database"], "damaged", "{body}");
    assert!(!body["reason"].as_str().unwrap().is_empty(), "{body}");
    server.stop().await.unwrap();
}

#[test]
fn a_missing_directory_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no-such-dir");
    let said = refused_start(&missing.join("uframe.db"));
    says_once(
        &said,
        &format!("the directory {} does not exist", missing.display()),
    );
}

#[test]
fn a_path_under_a_regular_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    let said = refused_start(&file.join("uframe.db"));
    says_once(&said, &format!("{} is not a directory", file.display()));
}

/// A directory made read-only: a read-only bind mount of itself (root ignores permission
/// bits, but not a read-only mount), else its permission bits for a user that is not root.
struct ReadOnlyDir {
    path: PathBuf,
    mounted: bool,
}

impl ReadOnlyDir {
    fn new(path: PathBuf) -> Option<Self> {
        let mount = Command::new("mount")
            .args(["--bind", "-o", "ro"])
            .arg(&path)
            .arg(&path)
            .output();
        if mount.is_ok_and(|o| o.status.success()) {
            return Some(Self {
                path,
                mounted: true,
            });
        }
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o555)).unwrap();
        let writable = std::fs::write(path.join("probe"), "").is_ok();
        let dir = Self {
            path,
            mounted: false,
        };
        (!writable).then_some(dir)
    }
}

impl Drop for ReadOnlyDir {
    fn drop(&mut self) {
        if self.mounted {
            let _ = Command::new("umount").arg(&self.path).status();
        } else {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&self.path, std::fs::Permissions::from_mode(0o755));
        }
    }
}

#[test]
fn a_read_only_directory_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let lines = dir.path().join("line-3");
    std::fs::create_dir(&lines).unwrap();
    let Some(read_only) = ReadOnlyDir::new(lines.clone()) else {
        println!(
            "skipped: running as root without the right to mount, so no directory can be made \
             read-only here (the path-under-a-file case is tested instead)"
        );
        return;
    };
    let said = refused_start(&lines.join("uframe.db"));
    says_once(
        &said,
        &format!("the directory {} is read-only", lines.display()),
    );
    drop(read_only);
}

#[test]
fn a_file_that_is_not_a_database_is_refused_as_damaged() {
    let dir = tempfile::tempdir().unwrap();
    let garbage = dir.path().join("uframe.db");
    std::fs::write(&garbage, vec![0x5a; 2 * PAGE as usize]).unwrap();
    let said = refused_start(&garbage);
    says_once(
        &said,
        "the file is damaged (SQLite's integrity check found: ",
    );
    assert!(said.contains("not a database"), "{said}");
}
