//! A landmark session over the API: a detection per landmark, from the robot's wrist camera
//! or from the line's own vision system; then `solve` and `accept` as for touched markers.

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
use super::sessions::{GuideRequest, GuideResponse};
use crate::contract::DetectionInput;
use crate::gateway::AppState;
use crate::session::FarCapture;

#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LandmarkCaptureRequest {
    /// A landmark of the session's layout (its id).
    #[schema(example = "L1")]
    pub landmark: String,
    /// A detection made elsewhere. Absent: detect with the robot's wrist camera now.
    #[serde(default)]
    pub detection: Option<DetectionInput>,
}

/// Captures a landmark: the robot's camera detects it now (`{"landmark"}`), or the caller
/// sends a detection (`{"landmark", "detection": {...}}`). A recapture replaces the landmark's
/// capture.
#[utoipa::path(post, path = "/sessions/{id}/landmark-captures", tag = "sessions", request_body = LandmarkCaptureRequest,
    params(("id" = i64, Path, description = "Session id")),
    responses(
        (status = 201, description = "The session after the capture, with what the camera saw of each landmark", body = SessionView),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "A read token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such session", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The session is closed or not capturing; the robot is moving; `wrong_landmark`: the camera reads another landmark's id; `not_moved`: the detection is where another landmark was captured", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Unknown landmark; a session of touched markers (`touched_session`); the camera sees no landmark; the detection is not finite or not a rotation", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "The robot is not connected", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn capture(
    State(state): State<AppState>,
    Writer(caller): Writer,
    ApiPath(id): ApiPath<i64>,
    ApiJson(request): ApiJson<LandmarkCaptureRequest>,
) -> ApiResult<(StatusCode, Json<SessionView>)> {
    let ctx = state.sessions();
    // As for touched captures: a machine has no one to ask about a capture far from its
    // prediction; the distance check and the verdict still judge it.
    let far = FarCapture::Confirmed;
    let landmark = &request.landmark;
    let after = match &request.detection {
        Some(detection) => {
            let detected = detection.detected(landmark)?;
            ctx.capture_landmark_detection(caller.edit(), id, landmark, &detected, far)
                .await?
        }
        None => {
            ctx.capture_landmark(caller.edit(), id, landmark, far)
                .await?
        }
    };
    Ok((StatusCode::CREATED, Json(SessionView::from(&after))))
}

/// Simulator only: brings the simulated wrist camera above a landmark (stands in for hand
/// guiding it there).
#[utoipa::path(post, path = "/sessions/{id}/sim/camera-guide", tag = "sessions", request_body = GuideRequest,
    params(("id" = i64, Path, description = "Session id")),
    responses(
        (status = 200, description = "The camera is above the landmark (`marker` names it)", body = GuideResponse),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "A read token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such session, or its robot is not the simulator", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The session is not capturing", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Unknown landmark", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn sim_camera_guide(
    State(state): State<AppState>,
    _caller: Writer,
    ApiPath(id): ApiPath<i64>,
    ApiJson(request): ApiJson<GuideRequest>,
) -> ApiResult<Json<GuideResponse>> {
    let ctx = state.sessions();
    ctx.guide_camera_to(id, &request.marker).await?;
    let robot = ctx.session(id).await?.robot;
    GuideResponse::after_guide(&state, &robot, request.marker).await
}
