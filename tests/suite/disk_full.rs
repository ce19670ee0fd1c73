//! A full disk under the database: while it is full every write is refused with 503
//! `storage_full` and the reason, `/healthz` says so, and nothing is confirmed that was not
//! stored; once space is freed the server works again by itself, and every id it answered
//! 201 for can be read.
//!
//! The disk is a 4 MB tmpfs mounted for the test (root, or a user allowed to mount), filled
//! with a filler file; without the right to mount the test is skipped, and fails under `CI`.

use std::io::Write;
use std::path::PathBuf;
use std::process::Command;

use reqwest::StatusCode;
use serde_json::{Value, json};
use uframe::config::RobotSettings;

use crate::common;
use crate::common::api::{Api, assert_problem, create_session, writer};

/// A tmpfs of 4 MB mounted on `path`, unmounted when dropped.
struct SmallDisk {
    path: PathBuf,
}

impl SmallDisk {
    fn mount(path: PathBuf) -> Option<Self> {
        std::fs::create_dir(&path).unwrap();
        let mounted = Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=4m", "tmpfs"])
            .arg(&path)
            .output()
            .is_ok_and(|o| o.status.success());
        mounted.then_some(Self { path })
    }

    /// Writes a filler file until the disk refuses more; returns where it is.
    fn fill(&self) -> PathBuf {
        let filler = self.path.join("filler");
        let mut file = std::fs::File::create(&filler).unwrap();
        let chunk = vec![0x5a_u8; 4096];
        while file.write_all(&chunk).is_ok() {}
        let _ = file.sync_all();
        filler
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        // Lazily: a server still holding its files (a failed test) must not keep the mount.
        let _ = Command::new("umount").arg("-l").arg(&self.path).status();
    }
}

/// The server on the simulator with a second simulated robot, `sim-2`, for a session left
/// open while `sim-1` takes new ones.
async fn start(database: &std::path::Path) -> (uframe::server::RunningServer, String) {
    let mut settings = common::settings(database);
    settings.robots.push(RobotSettings {
        name: "sim-2".into(),
        ..RobotSettings::default_sim()
    });
    let (server, base, _fleet) = common::start_with(settings).await;
    (server, base)
}

async fn healthz(base: &str) -> (StatusCode, Value) {
    let reply = reqwest::get(format!("{base}/healthz")).await.unwrap();
    (reply.status(), reply.json().await.unwrap())
}

/// A create that is refused for the full disk, with the reason an admin acts on.
fn refused_for_full_disk(reply: &common::api::Reply) {
    assert_problem(reply, StatusCode::SERVICE_UNAVAILABLE, "storage_full");
    let detail = reply.json["detail"].as_str().unwrap();
    assert!(detail.contains("nothing was stored"), "{detail}");
    assert!(detail.contains("free space"), "{detail}");
}

async fn create(api: &Api, frame_name: &str) -> common::api::Reply {
    api.post(
        "/api/v1/sessions",
        json!({"robot": "sim-1", "station": "station-1", "frame_name": frame_name,
               "layout": "iso5-close"}),
    )
    .await
}

#[tokio::test]
async fn a_full_disk_is_refused_with_503_and_the_server_recovers_once_space_is_freed() {
    let dir = tempfile::tempdir().unwrap();
    let Some(disk) = SmallDisk::mount(dir.path().join("disk")) else {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI is set but a tmpfs cannot be mounted here: the disk-full test needs root or \
             the right to mount"
        );
        println!("skipped: cannot mount a small tmpfs here (needs root or the right to mount)");
        return;
    };
    let database = disk.path.join("uframe.db");
    let (server, base) = start(&database).await;
    let api = writer(&base).await;
    let browser = common::signed_in(&base).await;
    let (open, _) = create_session(&api, "sim-2", "iso5-close", "table-open").await;

    let filler = disk.fill();
    // Every connection of the pool meets the full disk more than once.
    for attempt in 0..8 {
        refused_for_full_disk(&create(&api, &format!("table-full-{attempt}")).await);
        let capture = api
            .post(
                &format!("/api/v1/sessions/{open}/captures"),
                json!({"marker": "P1", "robot": [100.0, 50.0, 0.0]}),
            )
            .await;
        refused_for_full_disk(&capture);
    }
    let page = browser.submit_start("iso5-close", "table-page").await;
    assert_eq!(
        page.status,
        StatusCode::SERVICE_UNAVAILABLE,
        "{}",
        page.html
    );
    assert!(page.html.contains("is full"), "{}", page.html);
    let (status, health) = healthz(&base).await;
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE, "{health}");
    assert_eq!(health["database"], "storage_full", "{health}");
    let reason = health["reason"].as_str().unwrap();
    assert!(reason.contains(&database.display().to_string()), "{reason}");

    std::fs::remove_file(&filler).unwrap();
    let (status, health) = healthz(&base).await;
    assert_eq!(status, StatusCode::OK, "{health}");
    let discarded = api
        .post(&format!("/api/v1/sessions/{open}/discard"), json!({}))
        .await;
    assert_eq!(discarded.status, StatusCode::OK, "{}", discarded.json);
    let mut created = Vec::new();
    for n in 0..6 {
        let reply = create(&api, &format!("table-after-{n}")).await;
        assert_eq!(reply.status, StatusCode::CREATED, "{}", reply.json);
        let id = reply.json["id"].as_i64().unwrap();
        let gone = api
            .post(&format!("/api/v1/sessions/{id}/discard"), json!({}))
            .await;
        assert_eq!(gone.status, StatusCode::OK, "{}", gone.json);
        created.push(id);
    }
    // Read back by another client after a restart: every 201 was stored.
    server.stop().await.unwrap();
    let (server, base) = start(&database).await;
    let reader = writer(&base).await;
    for id in created.iter().chain([&open]) {
        let read = reader.get(&format!("/api/v1/sessions/{id}")).await;
        assert_eq!(read.status, StatusCode::OK, "session {id}: {}", read.json);
    }
    server.stop().await.unwrap();
    drop(disk);
}
