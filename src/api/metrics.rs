//! `/metrics`: the Prometheus text of [`crate::metrics::Metrics`], behind a credential on the
//! main listener and open on the separate `metrics_bind` listener.

use axum::extract::State;
use axum::http::header;
use axum::response::{IntoResponse, Response};

use super::auth::Machine;
use super::error::{ApiError, ApiResult};
use crate::gateway::AppState;

/// `/metrics` on the main listener: any API token (a scraper is a machine; a browser's login
/// is refused, as the README says).
pub async fn guarded(State(state): State<AppState>, _caller: Machine) -> ApiResult<Response> {
    open(State(state)).await
}

/// `/metrics` on the separate `metrics_bind` listener: no credentials.
pub async fn open(State(state): State<AppState>) -> ApiResult<Response> {
    let text = state
        .metrics
        .render(&state.store)
        .await
        .map_err(ApiError::internal)?;
    Ok((
        [(
            header::CONTENT_TYPE,
            "text/plain; version=0.0.4; charset=utf-8",
        )],
        text,
    )
        .into_response())
}
