//! Frame checks: one touched marker compared with M · u, stored with its verdict. A check holds
//! the robot like a session or a run does, so it is refused while either uses the robot.

use axum::Json;
use axum::extract::State;
use axum::http::StatusCode;
use serde::Deserialize;
use utoipa::ToSchema;

use super::auth::{Supervisor, Writer};
use super::error::{ApiError, ApiResult, Problem};
use super::json::ApiJson;
use super::path::ApiPath;
use super::sessions::{GuideRequest, GuideResponse};
use crate::contract::CheckView;
use crate::gateway::AppState;
use crate::session::CheckRequest;

#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NewCheck {
    /// A marker of the frame's layout, or the station's check marker.
    pub marker: String,
    /// The robot position measured at the marker, mm; absent: read from the robot (a burst).
    #[serde(default)]
    #[schema(min_items = 3, max_items = 3)]
    pub robot_mm: Option<[f64; 3]>,
}

/// Checks the frame at one marker: pass or fail against the tolerance (the station's, else
/// 3 × the robot's reference repeatability), with the deviation in the user axes.
#[utoipa::path(post, path = "/frames/{id}/checks", tag = "frames", request_body = NewCheck,
    params(("id" = i64, Path, description = "Frame version id")),
    responses(
        (status = 201, description = "The check, stored, with its verdict", body = CheckView),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "A read token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such frame", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The robot is busy with a session or a run, or moving", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Unknown marker; a position that is not finite", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "The robot is not connected", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn create(
    State(state): State<AppState>,
    Writer(caller): Writer,
    ApiPath(id): ApiPath<i64>,
    ApiJson(request): ApiJson<NewCheck>,
) -> ApiResult<(StatusCode, Json<CheckView>)> {
    let check = state
        .sessions()
        .check_frame(
            caller.user_id,
            id,
            CheckRequest {
                marker: &request.marker,
                robot_mm: request.robot_mm,
                opened_at: None,
            },
        )
        .await?;
    Ok((StatusCode::CREATED, Json(CheckView::from(&check))))
}

/// The checks of every version of the frame this version belongs to, newest first.
#[utoipa::path(get, path = "/frames/{id}/checks", tag = "frames",
    params(("id" = i64, Path, description = "Any version id of the frame")),
    responses(
        (status = 200, description = "The checks, newest first", body = Vec<CheckView>),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "An operator: a frame's record is the supervisor's, as on the frame page", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such frame", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn list(
    State(state): State<AppState>,
    _caller: Supervisor,
    ApiPath(id): ApiPath<i64>,
) -> ApiResult<Json<Vec<CheckView>>> {
    let frame = state
        .store
        .frame_version(id)
        .await?
        .ok_or_else(|| ApiError::not_found(format!("frame {id} does not exist")))?;
    let checks = state
        .store
        .frame_checks_of(&frame.robot, &frame.station, &frame.frame_name)
        .await?;
    Ok(Json(checks.iter().map(CheckView::from).collect()))
}

/// Simulator only: puts the simulated tip on a check marker (stands in for hand guiding).
#[utoipa::path(post, path = "/frames/{id}/checks/sim/guide", tag = "frames", request_body = GuideRequest,
    params(("id" = i64, Path, description = "Frame version id")),
    responses(
        (status = 200, description = "The tip is on the marker", body = GuideResponse),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "A read token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such frame, or its robot is not the simulator", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The robot is busy with a session or a run", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Unknown marker", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn sim_guide(
    State(state): State<AppState>,
    _caller: Writer,
    ApiPath(id): ApiPath<i64>,
    ApiJson(request): ApiJson<GuideRequest>,
) -> ApiResult<Json<GuideResponse>> {
    let ctx = state.sessions();
    ctx.guide_for_check(id, &request.marker).await?;
    let robot = ctx.check_subject(id).await?.frame.robot;
    GuideResponse::after_guide(&state, &robot, request.marker).await
}
