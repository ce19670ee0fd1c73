//! SIGTERM to the real `uframe serve` binary while a capture screen holds its live stream and
//! a robot motion is in flight: the stream ends, the motion's request is answered, and the
//! process exits within seconds.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use reqwest::StatusCode;
use serde_json::json;

use crate::common::api::{Api, create_session, create_token};
use crate::common::{self, ADMIN_PASSWORD};

/// Starts `uframe serve` on a free port; returns the process and its base URL.
fn serve(database: &std::path::Path) -> (Child, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_uframe"))
        .args(["serve", "--bind", "127.0.0.1:0", "--database"])
        .arg(database)
        .env("UFRAME_ADMIN_PASSWORD", ADMIN_PASSWORD)
        .env("RUST_LOG", "uframe=info")
        .env("NO_COLOR", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let addr = loop {
        let line = lines
            .next()
            .expect("the server logs where it listens")
            .unwrap();
        if line.contains("uframe listening") {
            let at = line.find("127.0.0.1:").unwrap();
            let port: String = line[at + 10..]
                .chars()
                .take_while(char::is_ascii_digit)
                .collect();
            break format!("http://127.0.0.1:{port}");
        }
    };
    // Keep draining the log, so the server never blocks on a full pipe.
    std::thread::spawn(move || lines.for_each(drop));
    (child, addr)
}

/// SIGTERM through the `kill` command (no unsafe code in the tests).
fn terminate(child: &Child) {
    let sent = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
}

#[tokio::test]
async fn sigterm_ends_live_streams_and_finishes_requests_in_flight() {
    let dir = tempfile::tempdir().unwrap();
    let (mut child, base) = serve(&common::db_path(&dir));
    let admin = common::signed_in(&base).await;
    let api = Api::new(
        &base,
        Some(&create_token(&admin, "shutdown", "write").await),
    );
    let (session, _) = create_session(&api, "sim-1", "iso5-close", "shutdown").await;

    let live = admin
        .client
        .get(format!("{base}/robots/sim-1/live"))
        .send()
        .await
        .unwrap();
    assert_eq!(live.status(), StatusCode::OK);
    let mut live = live;
    let first = live.chunk().await.unwrap().unwrap();
    assert!(String::from_utf8_lossy(&first).contains("event: tcp"));

    // The simulator's hand guiding takes 4 s: still running when SIGTERM arrives.
    let guide = tokio::spawn({
        let request = api
            .request(
                reqwest::Method::POST,
                &format!("/api/v1/sessions/{session}/sim/guide"),
            )
            .json(&json!({"marker": "P1"}));
        async move { request.send().await.map(|r| r.status()) }
    });
    tokio::time::sleep(Duration::from_millis(500)).await;
    let sent = Instant::now();
    terminate(&child);

    let exited = tokio::task::spawn_blocking(move || {
        let deadline = Instant::now() + Duration::from_secs(15);
        while Instant::now() < deadline {
            if let Some(status) = child.try_wait().unwrap() {
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = child.kill();
        None
    })
    .await
    .unwrap();
    let took = sent.elapsed();
    let status = exited.expect("the server exits within 15 s of SIGTERM");
    println!("exited {took:?} after SIGTERM, with a live stream open and a 4 s motion in flight");
    assert!(status.success(), "{status}");
    assert_eq!(
        guide.await.unwrap().unwrap(),
        StatusCode::OK,
        "the motion's request is answered"
    );
    // The stream has ended (not cut with an error).
    while live
        .chunk()
        .await
        .expect("the live stream ends cleanly")
        .is_some()
    {}
    assert!(took < Duration::from_secs(8), "{took:?}");
}
