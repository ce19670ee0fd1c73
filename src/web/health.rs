//! Liveness and readiness, for a load balancer or an orchestrator: `/livez` says the process
//! answers HTTP (no database, no robot, so a slow disk never gets the server restarted);
//! `/healthz` says whether it is ready to work: SQLite answers, and which robots are connected.

use axum::Json;
use axum::extract::State;
use axum::http::StatusCode;
use serde_json::{Map, Value, json};

use crate::gateway::AppState;
use crate::store::Integrity;

/// Liveness: 200 `ok` whenever the server answers at all (no database, no robots).
pub async fn livez() -> &'static str {
    "ok"
}

/// Readiness: 200 with `"database": "ok"` when SQLite answers a cheap read and the last quick
/// check of the whole file (at start, then every `integrity_check_interval_s`) found nothing,
/// with each robot's connection (`"connected"`, or why not); otherwise 503 with
/// `"unavailable"` or `"damaged"` and the reason.
pub async fn healthz(State(state): State<AppState>) -> (StatusCode, Json<Value>) {
    let robots: Map<String, Value> = state
        .fleet
        .iter()
        .map(|robot| {
            let connection = robot.backend.watch().borrow().connection.clone();
            let shown = connection.reason().unwrap_or("connected").to_owned();
            (robot.settings.name.clone(), Value::String(shown))
        })
        .collect();
    let (database, reason) = match state.store.user_count().await {
        Err(e) => ("unavailable", e.to_string()),
        Ok(_) => match state.store.last_integrity() {
            Integrity::Ok => {
                let body = json!({ "status": "ok", "database": "ok", "robots": robots });
                return (StatusCode::OK, Json(body));
            }
            Integrity::Damaged(problems) => ("damaged", problems),
        },
    };
    let body = json!({
        "status": "unavailable",
        "database": database,
        "reason": reason,
        "robots": robots,
    });
    (StatusCode::SERVICE_UNAVAILABLE, Json(body))
}
