use axum::Json;
use axum::extract::State;
use axum::http::StatusCode;
use serde_json::{Value, json};

use crate::gateway::AppState;
use crate::store::Integrity;

/// Liveness and readiness: 200 with `"database": "ok"` when SQLite answers a cheap read and
/// the last quick check of the whole file (at start, then every
/// `integrity_check_interval_s`) found nothing; otherwise 503 with `"unavailable"` or
/// `"damaged"` and the reason.
pub async fn healthz(State(state): State<AppState>) -> (StatusCode, Json<Value>) {
    let (database, reason) = match state.store.user_count().await {
        Err(e) => ("unavailable", e.to_string()),
        Ok(_) => match state.store.last_integrity() {
            Integrity::Ok => {
                return (
                    StatusCode::OK,
                    Json(json!({ "status": "ok", "database": "ok" })),
                );
            }
            Integrity::Damaged(problems) => ("damaged", problems),
        },
    };
    let body = json!({ "status": "unavailable", "database": database, "reason": reason });
    (StatusCode::SERVICE_UNAVAILABLE, Json(body))
}
