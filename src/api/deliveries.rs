//! The webhook outbox as an admin sees it: every delivery with each attempt.

use axum::Json;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use super::auth::Admin;
use super::error::{ApiError, ApiResult, Problem};
use super::query::ApiQuery;
use crate::gateway::AppState;
use crate::kinds::Timestamp;
use crate::store::{DeliveryStatus, EventKind};

#[derive(Serialize, ToSchema)]
pub struct DeliveryView {
    pub id: i64,
    pub event_id: i64,
    /// `frame.accepted` or `frame.due`.
    #[schema(value_type = String)]
    pub event: EventKind,
    pub frame_version_id: i64,
    pub url: String,
    /// `pending`, `delivered` or `failed` (gave up).
    #[schema(value_type = String)]
    pub status: DeliveryStatus,
    pub attempts: i64,
    #[schema(value_type = String)]
    pub next_attempt_at: Timestamp,
    pub last_error: Option<String>,
    #[schema(value_type = String)]
    pub created_at: Timestamp,
    #[schema(value_type = Option<String>)]
    pub delivered_at: Option<Timestamp>,
    pub attempt_log: Vec<AttemptView>,
}

#[derive(Serialize, ToSchema)]
pub struct AttemptView {
    #[schema(value_type = String)]
    pub attempted_at: Timestamp,
    /// The receiver's status; `null` when it could not be reached.
    pub http_status: Option<i64>,
    pub error: Option<String>,
    pub duration_ms: i64,
}

#[derive(Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct DeliveryQuery {
    /// How many of the newest deliveries, 1–500 (default 100).
    #[param(minimum = 1, maximum = 500)]
    pub limit: Option<i64>,
}

/// Webhook deliveries, newest first, with every attempt (admins only).
#[utoipa::path(get, path = "/webhooks/deliveries", tag = "webhooks", params(DeliveryQuery),
    responses(
        (status = 200, description = "Deliveries and their attempts", body = Vec<DeliveryView>),
        (status = 400, description = "A bad limit", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "Neither an admin nor a write token", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn list(
    State(state): State<AppState>,
    _admin: Admin,
    ApiQuery(q): ApiQuery<DeliveryQuery>,
) -> ApiResult<Json<Vec<DeliveryView>>> {
    let limit = q.limit.unwrap_or(100);
    if !(1..=500).contains(&limit) {
        return Err(ApiError::bad_request(
            "invalid_query",
            format!("limit must be 1 to 500, not {limit}"),
        ));
    }
    let (deliveries, attempts) = state.store.webhook_deliveries(limit).await?;
    Ok(Json(
        deliveries
            .into_iter()
            .map(|d| DeliveryView {
                attempt_log: attempts
                    .iter()
                    .filter(|a| a.delivery_id == d.id)
                    .map(|a| AttemptView {
                        attempted_at: a.attempted_at,
                        http_status: a.http_status,
                        error: a.error.clone(),
                        duration_ms: a.duration_ms,
                    })
                    .collect(),
                id: d.id,
                event_id: d.event_id,
                event: d.kind,
                frame_version_id: d.frame_version_id,
                url: d.url,
                status: d.status,
                attempts: d.attempts,
                next_attempt_at: d.next_attempt_at,
                last_error: d.last_error,
                created_at: d.created_at,
                delivered_at: d.delivered_at,
            })
            .collect(),
    ))
}
