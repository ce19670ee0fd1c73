//! `POST /sessions/{id}/markers`: a marker the layout does not have, added to a best-fit
//! session at its capture step (the advice's `add_marker`, or the caller's own choice), then
//! captured like the layout's own under the name the answer gives it.

use axum::Json;
use axum::extract::State;
use axum::http::StatusCode;
use serde::Deserialize;
use utoipa::ToSchema;

use super::auth::Writer;
use super::error::{ApiResult, Problem};
use super::json::ApiJson;
use super::path::ApiPath;
use super::session_view::SessionView;
use crate::gateway::AppState;

#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AddMarkerRequest {
    /// Where the marker goes on the table, user frame, mm (its z is 0: on the table).
    #[schema(example = 600.0)]
    pub x_mm: f64,
    #[schema(example = 400.0)]
    pub y_mm: f64,
}

/// Adds a marker to the session (named A1, A2, …: the last of the answer's `markers`).
#[utoipa::path(post, path = "/sessions/{id}/markers", tag = "sessions", request_body = AddMarkerRequest,
    params(("id" = i64, Path, description = "Session id")),
    responses(
        (status = 201, description = "The session with the marker added, the last of its `markers` (`added`: true)", body = SessionView),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "A read token; an operator's token on another user's session", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such session", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The session is closed or not capturing", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "`fixed_markers`: a three-point or landmark session; `outside_work_area`; `too_close`: within 30 mm of a marker; `too_many_markers`: 12 added already; coordinates not finite", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn add(
    State(state): State<AppState>,
    Writer(caller): Writer,
    ApiPath(id): ApiPath<i64>,
    ApiJson(request): ApiJson<AddMarkerRequest>,
) -> ApiResult<(StatusCode, Json<SessionView>)> {
    let ctx = state.sessions();
    ctx.add_marker(caller.edit(), id, (request.x_mm, request.y_mm))
        .await?;
    let after = ctx.state(id).await?;
    Ok((StatusCode::CREATED, Json(SessionView::from(&after))))
}
