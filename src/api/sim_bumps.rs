//! Practice in the simulator: a supervisor bumps a simulated robot's table (shift and turn);
//! stored as an event of the robot, not as a calibration.

use axum::Json;
use axum::extract::State;
use axum::http::StatusCode;
use serde::Serialize;
use utoipa::ToSchema;

use super::auth::{Reader, Writer};
use super::error::{ApiResult, Problem};
use super::json::ApiJson;
use super::path::ApiPath;
use crate::gateway::{AppState, require_role};
use crate::kinds::{Role, Timestamp};
use crate::robot::SimBump;
use crate::store::SimBumpRow;

#[derive(Serialize, ToSchema)]
pub struct BumpView {
    pub id: i64,
    pub robot: String,
    pub bump: SimBump,
    pub bumped_by: String,
    #[schema(value_type = String)]
    pub bumped_at: Timestamp,
}

impl From<SimBumpRow> for BumpView {
    fn from(row: SimBumpRow) -> Self {
        Self {
            id: row.id,
            robot: row.robot,
            bump: row.bump,
            bumped_by: row.bumped_by_name,
            bumped_at: row.bumped_at,
        }
    }
}

/// Shifts (mm, user axes) and turns (degrees, about the user axes) the simulated table.
#[utoipa::path(post, path = "/robots/{name}/sim/bumps", tag = "catalog", request_body = SimBump,
    params(("name" = String, Path, description = "Robot name")),
    responses(
        (status = 201, description = "The table was bumped; the bump as stored", body = BumpView),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "A read token, or not a supervisor", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "The robot is not the simulator", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Unknown robot; a shift over 50 mm or a turn over 10°; nothing to bump", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn create(
    State(state): State<AppState>,
    Writer(caller): Writer,
    ApiPath(name): ApiPath<String>,
    ApiJson(bump): ApiJson<SimBump>,
) -> ApiResult<(StatusCode, Json<BumpView>)> {
    require_role(&caller.name, caller.role, Role::Supervisor)?;
    let row = state
        .sessions()
        .bump_simulator(caller.user_id, &name, bump)
        .await?;
    Ok((StatusCode::CREATED, Json(BumpView::from(row))))
}

/// The bumps of a simulated robot, oldest first.
#[utoipa::path(get, path = "/robots/{name}/sim/bumps", tag = "catalog",
    params(("name" = String, Path, description = "Robot name")),
    responses(
        (status = 200, description = "The bumps, oldest first", body = Vec<BumpView>),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "The robot is not the simulator", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Unknown robot", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn list(
    State(state): State<AppState>,
    _caller: Reader,
    ApiPath(name): ApiPath<String>,
) -> ApiResult<Json<Vec<BumpView>>> {
    let bumps = state.sessions().sim_bumps(&name).await?;
    Ok(Json(bumps.into_iter().map(BumpView::from).collect()))
}
