//! Load benchmark of the REST API on loopback, beside a bare axum baseline measured in the
//! same process and the same run: a second router whose one handler deserialises and
//! re-serialises the solve body. Drives `POST /api/v1/solve` (a five-point best fit with
//! leave-one-out), `GET /api/v1/frames/{id}` (Bearer token, the frame with every format and an
//! ETag) and `GET /livez`, at each connection count, and prints req/s, p50, p99 and the ratio
//! of req/s to the baseline's at the same connection count.
//!
//! Bounded: each endpoint runs for `UFRAME_BENCH_SECONDS` (default 3) or at most 1 000 000
//! requests, at each of `UFRAME_BENCH_CONNECTIONS` (default `16,64`). Loopback only. The load
//! generator runs in the same process, so it shares the cores with both servers alike.
//!
//! `cargo bench --bench api_load`

// A panic in a test or a bench is its failure, with the place it failed.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use axum::Json;
use axum::body::Bytes;
use axum::routing::post;
use reqwest::header::CONTENT_TYPE;
use reqwest::{Client, Method};
use serde_json::{Value, json};
use uframe::auth::{ensure_admin, issue_api_token};
use uframe::config::Settings;
use uframe::contract::SolveRequest;
use uframe::fleet::Fleet;
use uframe::kinds::TokenScope;
use uframe::store::Store;

const MAX_REQUESTS: usize = 1_000_000;

struct Target {
    name: &'static str,
    method: Method,
    url: String,
    body: Option<Bytes>,
}

struct Figures {
    requests: usize,
    errors: usize,
    seconds: f64,
    p50_ms: f64,
    p99_ms: f64,
}

impl Figures {
    fn per_second(&self) -> f64 {
        self.requests as f64 / self.seconds
    }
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
            let authorization = format!("Bearer {token}");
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
                    let mut request = client
                        .request(method.clone(), &url)
                        .header(reqwest::header::AUTHORIZATION, &authorization);
                    if let Some(body) = &body {
                        request = request
                            .header(CONTENT_TYPE, "application/json")
                            .body(body.clone());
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

/// The baseline: bare axum 0.8, one handler that parses the solve body and echoes it.
async fn start_baseline() -> String {
    async fn echo(Json(body): Json<SolveRequest>) -> Json<SolveRequest> {
        Json(body)
    }
    let app = axum::Router::new().route("/solve", post(echo));
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
        .await
        .expect("baseline listener");
    let addr = listener.local_addr().expect("baseline address");
    tokio::spawn(async move { axum::serve(listener, app).await });
    format!("http://{addr}/solve")
}

/// One accepted frame to read, through the API (manual captures of the three-point layout).
async fn accept_a_frame(client: &Client, base: &str, token: &str) -> i64 {
    let post = |path: &str, body: Value| {
        client
            .post(format!("{base}{path}"))
            .bearer_auth(token)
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
    frame["id"].as_i64().expect("frame id")
}

/// The machine, as the figures must name it.
fn machine() -> String {
    let cores = std::thread::available_parallelism().map_or(0, usize::from);
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|l| l.split_whitespace().next().map(str::to_owned))
        .unwrap_or_else(|| "unknown".into());
    format!("{cores} cores, load average {load} at start")
}

#[tokio::main]
async fn main() {
    let connection_counts: Vec<usize> = std::env::var("UFRAME_BENCH_CONNECTIONS")
        .unwrap_or_else(|_| "16,64".into())
        .split(',')
        .filter_map(|c| c.trim().parse().ok())
        .collect();
    let run_for = Duration::from_secs(
        std::env::var("UFRAME_BENCH_SECONDS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(3),
    );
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
    let baseline = start_baseline().await;
    let most = connection_counts.iter().copied().max().unwrap_or(1);
    let client = Client::builder()
        .pool_max_idle_per_host(most)
        .build()
        .expect("client");
    let frame_id = accept_a_frame(&client, &base, &token).await;

    let solve = Bytes::from(
        json!({"method": "best_fit", "points": [
            {"name": "P1", "user": [0.0, 0.0, 0.0], "robot": [400.0, 100.0, 20.0]},
            {"name": "P2", "user": [200.0, 0.0, 0.0], "robot": [600.0, 100.1, 20.0]},
            {"name": "P3", "user": [200.0, 150.0, 0.0], "robot": [600.0, 250.0, 20.1]},
            {"name": "P4", "user": [0.0, 150.0, 0.0], "robot": [400.1, 250.0, 20.0]},
            {"name": "P5", "user": [100.0, 75.0, 0.0], "robot": [500.0, 175.0, 20.0]}
        ]})
        .to_string(),
    );
    let reference = Target {
        name: "bare axum echo (baseline)",
        method: Method::POST,
        url: baseline,
        body: Some(solve.clone()),
    };
    let targets = [
        Target {
            name: "POST /api/v1/solve",
            method: Method::POST,
            url: format!("{base}/api/v1/solve"),
            body: Some(solve),
        },
        Target {
            name: "GET /api/v1/frames/{id}",
            method: Method::GET,
            url: format!("{base}/api/v1/frames/{frame_id}"),
            body: None,
        },
        Target {
            name: "GET /livez",
            method: Method::GET,
            url: format!("{base}/livez"),
            body: None,
        },
    ];
    println!(
        "uframe API load: loopback, {} s per endpoint, client in the same process; {}",
        run_for.as_secs(),
        machine()
    );
    println!(
        "{:>5} {:<28} {:>9} {:>7} {:>9} {:>8} {:>8} {:>12}",
        "conns", "endpoint", "requests", "errors", "req/s", "p50 ms", "p99 ms", "of baseline"
    );
    let row = |connections: usize, name: &str, f: &Figures, ratio: f64| {
        println!(
            "{:>5} {:<28} {:>9} {:>7} {:>9.0} {:>8.2} {:>8.2} {:>11.0} %",
            connections,
            name,
            f.requests,
            f.errors,
            f.per_second(),
            f.p50_ms,
            f.p99_ms,
            ratio * 100.0
        );
    };
    for &connections in &connection_counts {
        let base_figures = drive(&client, &token, &reference, connections, run_for).await;
        row(connections, reference.name, &base_figures, 1.0);
        for target in &targets {
            let f = drive(&client, &token, target, connections, run_for).await;
            row(
                connections,
                target.name,
                &f,
                f.per_second() / base_figures.per_second(),
            );
        }
    }
    server.stop().await.expect("stop");
}
