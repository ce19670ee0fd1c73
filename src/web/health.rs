//! Liveness and readiness, for a load balancer or an orchestrator: `/livez` says the process
//! answers HTTP (no database, no robot, so a slow disk never gets the server restarted);
//! `/healthz` says whether it is ready to work: SQLite answers, and which robots are connected.

use axum::Json;
use axum::extract::State;
use serde_json::{Map, Value, json};

use crate::gateway::AppState;

/// Liveness: 200 `ok` whenever the server answers at all.
pub async fn livez() -> &'static str {
    "ok"
}

/// Readiness: 200 with `"database": "ok"` when SQLite answers, and each robot's connection
/// (`"connected"`, or why not).
pub async fn healthz(State(state): State<AppState>) -> Json<Value> {
    let database = match state.store.user_count().await {
        Ok(_) => "ok",
        Err(_) => "unavailable",
    };
    let robots: Map<String, Value> = state
        .fleet
        .iter()
        .map(|robot| {
            let connection = robot.backend.watch().borrow().connection.clone();
            let shown = connection.reason().unwrap_or("connected").to_owned();
            (robot.settings.name.clone(), Value::String(shown))
        })
        .collect();
    Json(json!({ "status": "ok", "database": database, "robots": robots }))
}
