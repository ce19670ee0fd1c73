//! A station's required positioning accuracy over its work area, mm: read by any caller, set
//! by a supervisor's write token (`null` clears it). Stored append-only with who and when.

use axum::Json;
use axum::extract::{Path, State};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::auth::{Reader, Writer};
use super::error::{ApiResult, Problem};
use super::json::ApiJson;
use crate::gateway::{AppState, require_role};
use crate::kinds::{Role, Timestamp};
use crate::store::StationTarget;

/// The target in force at a station.
#[derive(Serialize, ToSchema)]
pub struct TargetView {
    pub station: String,
    /// The worst expected RP of a re-taught frame over the work area it requires, mm; `null`:
    /// no target.
    pub accuracy_mm: Option<f64>,
    /// Who set it and when; `null` when none was ever set.
    pub set_by: Option<String>,
    #[schema(value_type = Option<String>)]
    pub set_at: Option<Timestamp>,
}

impl TargetView {
    fn of(station: String, target: Option<StationTarget>) -> Self {
        match target {
            Some(t) => Self {
                station,
                accuracy_mm: t.accuracy_mm,
                set_by: Some(t.set_by_name),
                set_at: Some(t.set_at),
            },
            None => Self {
                station,
                accuracy_mm: None,
                set_by: None,
                set_at: None,
            },
        }
    }
}

#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SetTarget {
    /// mm, above 0 and at most 50; `null` clears the target.
    pub accuracy_mm: Option<f64>,
}

/// The target accuracy in force at a station.
#[utoipa::path(get, path = "/stations/{name}/target", tag = "catalog",
    params(("name" = String, Path, description = "Station name")),
    responses(
        (status = 200, description = "The target, mm (null: none)", body = TargetView),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Unknown station", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn get(
    State(state): State<AppState>,
    _caller: Reader,
    Path(name): Path<String>,
) -> ApiResult<Json<TargetView>> {
    let target = state.sessions().station_target(&name).await?;
    Ok(Json(TargetView::of(name, target)))
}

/// Sets (or clears) a station's target accuracy; the old ones are kept.
#[utoipa::path(put, path = "/stations/{name}/target", tag = "catalog", request_body = SetTarget,
    params(("name" = String, Path, description = "Station name")),
    responses(
        (status = 200, description = "The target now in force", body = TargetView),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "A read token, or not a supervisor", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Unknown station; an accuracy not above 0 or over 50 mm", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn set(
    State(state): State<AppState>,
    Writer(caller): Writer,
    Path(name): Path<String>,
    ApiJson(body): ApiJson<SetTarget>,
) -> ApiResult<Json<TargetView>> {
    require_role(&caller.name, caller.role, Role::Supervisor)?;
    let target = state
        .sessions()
        .set_station_target(caller.user_id, &name, body.accuracy_mm)
        .await?;
    Ok(Json(TargetView::of(name, Some(target))))
}
