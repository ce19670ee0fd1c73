//! The CLI's computations over HTTP, with exactly the CLI's documents (`crate::contract`):
//! a file that works with `uframe solve` works against `POST /api/v1/solve`.

use axum::Json;
use axum::extract::State;

use super::auth::Reader;
use super::error::{ApiResult, Problem};
use super::json::ApiJson;
use crate::contract::{
    self, ConvertRequest, FrameFormats, LandmarkSolveRequest, LandmarkSolveResponse,
    RepeatabilityRequest, RepeatabilityResponse, SolveRequest, SolveResponse,
};
use crate::gateway::AppState;

/// Computes a frame and its quality from captured points (the `uframe solve` document).
#[utoipa::path(post, path = "/solve", tag = "compute", request_body = SolveRequest,
    responses(
        (status = 200, description = "The frame (P_robot = M · P_user, mm), its quality and every vendor format", body = SolveResponse),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid geometry (collinear, too close, ...)", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn solve(
    State(state): State<AppState>,
    _caller: Reader,
    ApiJson(request): ApiJson<SolveRequest>,
) -> ApiResult<Json<SolveResponse>> {
    let limits = state.sessions().limits();
    Ok(Json(contract::solve(&request, &limits)?))
}

/// Computes a frame from detected vision landmarks: a single landmark's pose (the Sawyer's RPS)
/// or a weighted fit of two or more, for a line whose own camera detects them.
#[utoipa::path(post, path = "/solve/landmarks", tag = "compute", request_body = LandmarkSolveRequest,
    responses(
        (status = 200, description = "The frame (P_robot = M · P_user, mm), each landmark's residual (mm, degrees) and every vendor format", body = LandmarkSolveResponse),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid landmarks (too few, one id twice, too close, not a unit quaternion, ...)", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn solve_landmarks(
    State(state): State<AppState>,
    _caller: Reader,
    ApiJson(request): ApiJson<LandmarkSolveRequest>,
) -> ApiResult<Json<LandmarkSolveResponse>> {
    let limits = state.sessions().limits();
    Ok(Json(contract::landmarks(&request, &limits)?))
}

/// Converts a vendor pose to the frame matrix and every vendor format (`uframe convert`).
#[utoipa::path(post, path = "/convert", tag = "compute", request_body = ConvertRequest,
    responses(
        (status = 200, description = "The frame and every vendor format", body = FrameFormats),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid pose", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn convert(
    _caller: Reader,
    ApiJson(request): ApiJson<ConvertRequest>,
) -> ApiResult<Json<FrameFormats>> {
    Ok(Json(contract::convert(&request)?))
}

/// ISO 9283 repeatability RP and accuracy AP per pose and RP_all (`uframe repeatability`).
#[utoipa::path(post, path = "/repeatability", tag = "compute", request_body = RepeatabilityRequest,
    responses(
        (status = 200, description = "RP and AP per pose (mm) and RP_all", body = RepeatabilityResponse),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Too few or invalid samples", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn repeatability(
    _caller: Reader,
    ApiJson(request): ApiJson<RepeatabilityRequest>,
) -> ApiResult<Json<RepeatabilityResponse>> {
    Ok(Json(contract::repeatability(&request)?))
}
