use axum::Json;
use axum::extract::State;
use serde_json::{Value, json};

use crate::gateway::AppState;

/// Liveness and readiness: answers 200 with `"database": "ok"` when SQLite answers.
pub async fn healthz(State(state): State<AppState>) -> Json<Value> {
    let database = match state.store.user_count().await {
        Ok(_) => "ok",
        Err(_) => "unavailable",
    };
    Json(json!({ "status": "ok", "database": database }))
}
