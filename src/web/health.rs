//! Liveness and readiness, for a load balancer or an orchestrator: `/livez` says the process
//! answers HTTP (no database, no robot, so a slow disk never gets the server restarted);
//! `/healthz` says whether it is ready to work: SQLite answers, its disk has room, and which robots are connected.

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
/// and the disk holding it has room for a write, with each robot's connection (`"connected"`,
/// or why not); otherwise 503 with `"unavailable"`, `"damaged"` or `"storage_full"` and the
/// reason.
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
        Ok(_) => match (state.store.last_integrity(), state.store.room_for_writes()) {
            (Integrity::Damaged(problems), _) => ("damaged", problems),
            (Integrity::Ok, Err(no_room)) => ("storage_full", no_room),
            (Integrity::Ok, Ok(())) => {
                let body = json!({ "status": "ok", "database": "ok", "robots": robots });
                return (StatusCode::OK, Json(body));
            }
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
