//! Load benchmark of the REST API on loopback: concurrent connections drive `POST
//! /api/v1/solve` (a five-point best fit) and `GET /api/v1/frames/{id}` (with a Bearer token
//! checked against the database), next to `GET /healthz` as the baseline of the same server,
//! measured in the same run. Prints throughput and p50/p99 latency per endpoint.
//!
//! Bounded: each endpoint runs for `UFRAME_BENCH_SECONDS` (default 3) or at most 50 000
//! requests, with `UFRAME_BENCH_CONNECTIONS` (default 16) connections. Loopback only.
//!
//! `cargo bench --bench api_load`

// A panic in a test or a bench is its failure, with the place it failed.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use reqwest::{Client, Method};
use serde_json::{Value, json};
use uframe::auth::{ensure_admin, issue_api_token};
use uframe::config::Settings;
use uframe::fleet::Fleet;
use uframe::kinds::TokenScope;
use uframe::store::Store;

const MAX_REQUESTS: usize = 50_000;

fn env_or(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

struct Target {
    name: &'static str,
    method: Method,
    url: String,
    body: Option<Value>,
}

struct Figures {
    requests: usize,
    errors: usize,
    seconds: f64,
    p50_ms: f64,
    p99_ms: f64,
}

async fn drive(
    client: &Client,
    token: &str,
    target: &Target,
    connections: usize,
    run_for: Duration,
) -> Figures {
    let issued = Arc::new(AtomicUsize::new(0));
    let started = Instant::now();
    let workers: Vec<_> = (0..connections)
        .map(|_| {
            let client = client.clone();
            let token = token.to_owned();
            let (method, url, body) = (
                target.method.clone(),
                target.url.clone(),
                target.body.clone(),
            );
            let issued = issued.clone();
            tokio::spawn(async move {
                let mut latencies = Vec::new();
                let mut errors = 0;
                while started.elapsed() < run_for
                    && issued.fetch_add(1, Ordering::Relaxed) < MAX_REQUESTS
                {
                    let mut request = client.request(method.clone(), &url).bearer_auth(&token);
                    if let Some(body) = &body {
                        request = request.json(body);
                    }
                    let t = Instant::now();
                    match request.send().await {
                        Ok(response) if response.status().is_success() => {
                            let _ = response.bytes().await;
                        }
                        _ => errors += 1,
                    }
                    latencies.push(t.elapsed().as_secs_f64() * 1000.0);
                }
                (latencies, errors)
            })
        })
        .collect();
    let mut latencies = Vec::new();
    let mut errors = 0;
    for worker in workers {
        let (l, e) = worker.await.expect("worker");
        latencies.extend(l);
        errors += e;
    }
    let seconds = started.elapsed().as_secs_f64();
    latencies.sort_by(f64::total_cmp);
    let quantile = |q: f64| latencies[((latencies.len() - 1) as f64 * q).round() as usize];
    Figures {
        requests: latencies.len(),
        errors,
        seconds,
        p50_ms: quantile(0.50),
        p99_ms: quantile(0.99),
    }
}

#[tokio::main]
async fn main() {
    let connections = env_or("UFRAME_BENCH_CONNECTIONS", 16) as usize;
    let run_for = Duration::from_secs(env_or("UFRAME_BENCH_SECONDS", 3));
    let dir = tempfile::tempdir().expect("temp dir");
    let settings = Settings {
        bind: "127.0.0.1:0".parse().expect("address"),
        database: dir.path().join("bench.db"),
        admin_password: Some("bench-password".into()),
        ..Settings::default()
    };
    // The token is issued before the server starts, as `uframe admin create-token` would.
    let store = Store::open(&settings.database).await.expect("database");
    ensure_admin(
        &store,
        settings
            .admin_password
            .as_ref()
            .map(uframe::config::Secret::expose),
    )
    .await
    .expect("admin");
    let admin = store
        .user_by_name("admin")
        .await
        .expect("admin")
        .expect("admin");
    let token = issue_api_token(&store, "bench", TokenScope::Write, admin.id)
        .await
        .expect("token")
        .token;
    store.close().await;

    let fleet = Fleet::from_settings(&settings).expect("simulator");
    let server = uframe::server::start(settings, fleet)
        .await
        .expect("server");
    let base = format!("http://{}", server.addr);
    let client = Client::builder()
        .pool_max_idle_per_host(connections)
        .build()
        .expect("client");

    // One accepted frame to read, through the API (manual captures of the three-point layout).
    let post = |path: &str, body: Value| {
        client
            .post(format!("{base}{path}"))
            .bearer_auth(&token)
            .json(&body)
            .send()
    };
    let session: Value = post("/api/v1/sessions", json!({"robot": "sim-1", "station": "station-1", "frame_name": "bench", "layout": "three-point"}))
        .await.expect("session").json().await.expect("json");
    let id = session["id"].as_i64().expect("session id");
    for (marker, robot) in [
        ("P1", [400.0, 100.0, 20.0]),
        ("P2", [600.0, 100.0, 20.0]),
        ("P3", [400.0, 250.0, 20.0]),
    ] {
        post(
            &format!("/api/v1/sessions/{id}/captures"),
            json!({"marker": marker, "robot": robot}),
        )
        .await
        .expect("capture");
    }
    post(&format!("/api/v1/sessions/{id}/solve"), json!({}))
        .await
        .expect("solve");
    let frame: Value = post(&format!("/api/v1/sessions/{id}/accept"), json!({}))
        .await
        .expect("accept")
        .json()
        .await
        .expect("json");
    let frame_id = frame["id"].as_i64().expect("frame id");

    let solve = json!({"method": "best_fit", "points": [
        {"name": "P1", "user": [0.0, 0.0, 0.0], "robot": [400.0, 100.0, 20.0]},
        {"name": "P2", "user": [200.0, 0.0, 0.0], "robot": [600.0, 100.1, 20.0]},
        {"name": "P3", "user": [200.0, 150.0, 0.0], "robot": [600.0, 250.0, 20.1]},
        {"name": "P4", "user": [0.0, 150.0, 0.0], "robot": [400.1, 250.0, 20.0]},
        {"name": "P5", "user": [100.0, 75.0, 0.0], "robot": [500.0, 175.0, 20.0]}
    ]});
    let targets = [
        Target {
            name: "GET /healthz (baseline)",
            method: Method::GET,
            url: format!("{base}/healthz"),
            body: None,
        },
        Target {
            name: "GET /api/v1/frames/{id}",
            method: Method::GET,
            url: format!("{base}/api/v1/frames/{frame_id}"),
            body: None,
        },
        Target {
            name: "POST /api/v1/solve",
            method: Method::POST,
            url: format!("{base}/api/v1/solve"),
            body: Some(solve),
        },
    ];
    println!(
        "uframe API load: {connections} connections, {} s per endpoint, loopback",
        run_for.as_secs()
    );
    println!(
        "{:<28} {:>9} {:>7} {:>11} {:>9} {:>9}",
        "endpoint", "requests", "errors", "req/s", "p50 ms", "p99 ms"
    );
    for target in &targets {
        let f = drive(&client, &token, target, connections, run_for).await;
        println!(
            "{:<28} {:>9} {:>7} {:>11.0} {:>9.2} {:>9.2}",
            target.name,
            f.requests,
            f.errors,
            f.requests as f64 / f.seconds,
            f.p50_ms,
            f.p99_ms
        );
    }
    server.stop().await.expect("stop");
}
