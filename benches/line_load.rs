//! A line of operators at once: the release server (`uframe serve`, a child process, so its
//! memory is its own) with 16 simulated robots at `time_scale = 0`, and 64 concurrent API
//! clients each doing full five-point calibrations for 30 s: create a session, guide the
//! simulator onto each marker and capture it, solve, accept, again. Four clients share each
//! robot, as operators share cobots; a robot held by another session answers `robot_in_use`,
//! a refusal the wizard documents, and the client tries again 20 ms later. A red result is
//! refused at accept without a written reason (`reason_needed`, documented too): the client
//! discards that session.
//!
//! Prints sessions completed, requests, answers by kind (documented refusals apart from
//! errors), any "database is locked" (in an answer or in the server's log), p50 and p99 per
//! request kind and overall, and the server's peak RSS (VmHWM of the child).
//!
//! `cargo bench --bench line_load` (`UFRAME_LINE_SECONDS`, `UFRAME_LINE_CLIENTS`,
//! `UFRAME_LINE_ROBOTS` change the defaults 30, 64, 16; under `cargo test` it runs 3 s with 8
//! clients on 4 robots, as a smoke test).

// A panic in a test or a bench is its failure, with the place it failed.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use reqwest::{Client, StatusCode};
use serde_json::{Value, json};
use uframe::auth::{ensure_admin, issue_api_token};
use uframe::kinds::TokenScope;
use uframe::store::Store;

const PASSWORD: &str = "line-load-password";
/// The refusals the wizard documents, not faults: a robot held by another session or a
/// verification run, and a red result accepted without a supervisor's written reason (the
/// client then discards the session, as an operator would call a supervisor or redo it).
const REFUSALS: [&str; 3] = ["robot_in_use", "robot_busy", "reason_needed"];

fn setting(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

#[derive(Default)]
struct Tally {
    sessions: usize,
    /// Milliseconds per request kind.
    latencies: BTreeMap<&'static str, Vec<f64>>,
    /// `200 ok`, `409 robot_in_use`, … per answer.
    answers: BTreeMap<String, usize>,
    locked: usize,
}

impl Tally {
    fn merge(&mut self, other: Tally) {
        self.sessions += other.sessions;
        self.locked += other.locked;
        for (kind, mut ms) in other.latencies {
            self.latencies.entry(kind).or_default().append(&mut ms);
        }
        for (answer, n) in other.answers {
            *self.answers.entry(answer).or_default() += n;
        }
    }
}

struct Line {
    client: Client,
    base: String,
    token: String,
}

impl Line {
    /// One request, timed and tallied; the answer's status and body.
    async fn post(
        &self,
        tally: &mut Tally,
        kind: &'static str,
        path: &str,
        body: Value,
    ) -> (StatusCode, Value) {
        let start = Instant::now();
        let response = self
            .client
            .post(format!("{}{path}", self.base))
            .bearer_auth(&self.token)
            .json(&body)
            .send()
            .await;
        let (status, text) = match response {
            Ok(r) => (r.status(), r.text().await.unwrap_or_default()),
            Err(e) => {
                *tally.answers.entry(format!("transport: {e}")).or_default() += 1;
                return (StatusCode::SERVICE_UNAVAILABLE, Value::Null);
            }
        };
        tally
            .latencies
            .entry(kind)
            .or_default()
            .push(start.elapsed().as_secs_f64() * 1000.0);
        if text.contains("database is locked") {
            tally.locked += 1;
        }
        let json: Value = serde_json::from_str(&text).unwrap_or(Value::Null);
        let code = json["code"].as_str().unwrap_or("ok");
        *tally
            .answers
            .entry(format!("{} {code}", status.as_u16()))
            .or_default() += 1;
        (status, json)
    }

    /// Calibrations on `robot` until `until`.
    async fn operator(&self, robot: String, until: Instant) -> Tally {
        let mut tally = Tally::default();
        while Instant::now() < until {
            let (status, created) = self
                .post(
                    &mut tally,
                    "create session",
                    "/api/v1/sessions",
                    json!({"robot": robot, "station": "station-1",
                           "frame_name": format!("line-{robot}"), "layout": "iso5-close"}),
                )
                .await;
            if status != StatusCode::CREATED {
                tokio::time::sleep(Duration::from_millis(20)).await;
                continue;
            }
            let id = created["id"].as_i64().unwrap();
            let markers: Vec<String> = created["markers"]
                .as_array()
                .unwrap()
                .iter()
                .map(|m| m["name"].as_str().unwrap().to_owned())
                .collect();
            let mut ok = true;
            for marker in &markers {
                for (kind, step) in [("guide", "sim/guide"), ("capture", "captures")] {
                    let path = format!("/api/v1/sessions/{id}/{step}");
                    let (status, _) = self
                        .post(&mut tally, kind, &path, json!({"marker": marker}))
                        .await;
                    ok &= status.is_success();
                }
            }
            let path = format!("/api/v1/sessions/{id}/solve");
            ok &= self.post(&mut tally, "solve", &path, json!({})).await.0 == StatusCode::OK;
            let path = format!("/api/v1/sessions/{id}/accept");
            if ok
                && self.post(&mut tally, "accept", &path, json!({})).await.0 == StatusCode::CREATED
            {
                tally.sessions += 1;
            } else {
                // Free the robot for the next operator; the failure is tallied already.
                let path = format!("/api/v1/sessions/{id}/discard");
                self.post(&mut tally, "discard", &path, json!({})).await;
            }
        }
        tally
    }
}

/// The server's robots and station, as a settings file.
fn config(robots: usize) -> String {
    let mut toml = String::new();
    for n in 1..=robots {
        toml.push_str(&format!(
            "[[robots]]\nname = \"sim-{n}\"\nbrand = \"ur\"\nbackend = \"sim\"\n\
             [robots.sim]\nname = \"sim-{n}\"\nseed = {n}\ntime_scale = 0.0\n\n"
        ));
    }
    toml.push_str("[[stations]]\nname = \"station-1\"\n");
    toml
}

fn status_kb(pid: u32, key: &str) -> u64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .unwrap_or_default()
        .lines()
        .find_map(|l| l.strip_prefix(&format!("{key}:")))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0)
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    sorted[((sorted.len() as f64 * p).ceil() as usize).clamp(1, sorted.len()) - 1]
}

/// Ends the server as an operator's Ctrl-C would, and waits for it.
fn stop(mut server: Child) {
    let _ = Command::new("kill")
        .args(["-TERM", &server.id().to_string()])
        .status();
    let _ = server.wait();
}

#[tokio::main]
async fn main() {
    let benching = std::env::args().any(|a| a == "--bench");
    let (seconds, clients, robots) = if benching {
        (
            setting("UFRAME_LINE_SECONDS", 30),
            setting("UFRAME_LINE_CLIENTS", 64),
            setting("UFRAME_LINE_ROBOTS", 16),
        )
    } else {
        (3, 8, 4)
    };
    let dir = tempfile::tempdir().expect("a temporary directory");
    let database = dir.path().join("line.db");
    let config_file = dir.path().join("line.toml");
    std::fs::write(&config_file, config(robots)).unwrap();
    // The token is issued before the server starts, as `uframe admin create-token` would.
    let store = Store::open(&database).await.expect("the database");
    ensure_admin(&store, Some(PASSWORD)).await.expect("admin");
    let admin = store.user_by_name("admin").await.unwrap().unwrap();
    let token = issue_api_token(&store, "line", TokenScope::Write, admin.id)
        .await
        .unwrap()
        .token;
    store.close().await;

    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let log = dir.path().join("server.log");
    let server = Command::new(env!("CARGO_BIN_EXE_uframe"))
        .args(["serve", "--config"])
        .arg(&config_file)
        .args(["--bind", &format!("127.0.0.1:{port}"), "--database"])
        .arg(&database)
        .env("UFRAME_ADMIN_PASSWORD", PASSWORD)
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .expect("uframe serve");
    let pid = server.id();
    let base = format!("http://127.0.0.1:{port}");
    let client = Client::builder()
        .pool_max_idle_per_host(clients)
        .build()
        .unwrap();
    let started = Instant::now();
    while client.get(format!("{base}/livez")).send().await.is_err() {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "the server did not start: {}",
            std::fs::read_to_string(&log).unwrap_or_default()
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let idle_kb = status_kb(pid, "VmRSS");

    let begun = Instant::now();
    let until = begun + Duration::from_secs(seconds as u64);
    let line = std::sync::Arc::new(Line {
        client,
        base,
        token,
    });
    let tasks: Vec<_> = (0..clients)
        .map(|c| {
            let line = line.clone();
            tokio::spawn(async move {
                line.operator(format!("sim-{}", c % robots + 1), until)
                    .await
            })
        })
        .collect();
    let mut tally = Tally::default();
    for task in tasks {
        tally.merge(task.await.unwrap());
    }
    let ran = begun.elapsed();
    let peak_kb = status_kb(pid, "VmHWM");
    stop(server);
    let server_log = std::fs::read_to_string(&log).unwrap_or_default();
    let locked_in_log = server_log.matches("database is locked").count();

    let cores = std::thread::available_parallelism().map_or(0, usize::from);
    println!(
        "line load: {clients} clients on {robots} simulated robots (time_scale 0), {:.1} s, \
         {cores} cores, the server a child process (`uframe serve`)",
        ran.as_secs_f64()
    );
    let requests: usize = tally.latencies.values().map(Vec::len).sum();
    println!(
        "sessions completed {}   requests {requests} ({:.0} req/s)",
        tally.sessions,
        requests as f64 / ran.as_secs_f64()
    );
    let mut all = Vec::new();
    for (kind, ms) in &mut tally.latencies {
        ms.sort_by(f64::total_cmp);
        all.extend_from_slice(ms);
        println!(
            "  {kind:<16} n {:>7}   p50 {:>7.2} ms   p99 {:>7.2} ms   max {:>8.2} ms",
            ms.len(),
            percentile(ms, 0.5),
            percentile(ms, 0.99),
            ms.last().copied().unwrap_or(0.0)
        );
    }
    all.sort_by(f64::total_cmp);
    println!(
        "  {:<16} n {:>7}   p50 {:>7.2} ms   p99 {:>7.2} ms",
        "every request",
        all.len(),
        percentile(&all, 0.5),
        percentile(&all, 0.99)
    );
    let (refused, other): (Vec<_>, Vec<_>) = tally
        .answers
        .iter()
        .filter(|(answer, _)| !answer.starts_with("20"))
        .partition(|(answer, _)| REFUSALS.iter().any(|r| answer.ends_with(r)));
    println!("documented refusals: {refused:?}");
    println!("errors: {other:?}");
    println!(
        "\"database is locked\": {} in answers, {locked_in_log} in the server's log",
        tally.locked
    );
    println!(
        "server RSS: {:.1} MB idle, peak {:.1} MB (VmHWM)",
        idle_kb as f64 / 1024.0,
        peak_kb as f64 / 1024.0
    );
    assert!(tally.sessions > 0, "no calibration completed");
}
