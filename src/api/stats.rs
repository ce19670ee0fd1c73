//! The supervisor's figures as JSON: `/stats/times` is what `/times` shows, `/stats/methods`
//! what `/methods` shows and `/stats/drift` what `/drift` shows, from the same `review` functions with the same filter.

use crate::kinds::Timestamp;
use axum::Json;
use axum::extract::State;
use serde::Serialize;
use utoipa::ToSchema;

use super::auth::Supervisor;
use super::error::{ApiResult, Problem};
use super::query::ApiQuery;
use crate::gateway::AppState;
use crate::reports::{self, FrameDrift, HistoryFilter, LayoutComparison, TimesReport};

/// Calibration time (seconds) of accepted sessions per method and step, per operator and
/// per week; the history's filters apply (`outcome` is ignored: only accepted sessions count).
#[utoipa::path(get, path = "/stats/times", tag = "stats", params(HistoryFilter),
    responses(
        (status = 200, description = "Times per method and step, per operator, per week", body = TimesReport),
        (status = 400, description = "A bad filter", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "A signed-in operator: these are the supervisor's figures", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn times(
    State(state): State<AppState>,
    _caller: Supervisor,
    ApiQuery(filter): ApiQuery<HistoryFilter>,
) -> ApiResult<Json<TimesReport>> {
    Ok(Json(reports::times(&state.store, &filter).await?))
}

/// The methods compared, as `/methods` shows them: per layout, per method (touched points and
/// vision landmarks), the accepted sessions' mean RMS residual, the mean RP_all of the
/// verified frames, and the mean time; the history's filters apply (`outcome` is ignored).
#[utoipa::path(get, path = "/stats/methods", tag = "stats", params(HistoryFilter),
    responses(
        (status = 200, description = "Per layout, one row per method", body = [LayoutComparison]),
        (status = 400, description = "A bad filter", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "A signed-in operator: these are the supervisor's figures", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn methods(
    State(state): State<AppState>,
    _caller: Supervisor,
    ApiQuery(filter): ApiQuery<HistoryFilter>,
) -> ApiResult<Json<Vec<LayoutComparison>>> {
    Ok(Json(reports::methods(&state.store, &filter).await?))
}

#[derive(Serialize, ToSchema)]
pub struct DriftReport {
    pub thresholds: DriftThresholds,
    /// Every robot, station and frame name with its versions, oldest first.
    pub frames: Vec<FrameDriftView>,
}

/// Beyond these a change between versions means the cobot was moved or bumped.
#[derive(Serialize, ToSchema)]
pub struct DriftThresholds {
    pub translation_mm: f64,
    pub rotation_deg: f64,
    /// An active version older than this is due.
    pub max_frame_age_days: u32,
}

#[derive(Serialize, ToSchema)]
pub struct FrameDriftView {
    #[serde(flatten)]
    pub drift: FrameDrift,
    /// The drift page's sentence for each entry of `due`, in the same order.
    pub due_text: Vec<String>,
}

/// The drift of every frame: each version's change from the previous one (origin distance,
/// mm; rotation angle, degrees), jumps beyond the thresholds, and why a frame is due.
#[utoipa::path(get, path = "/stats/drift", tag = "stats",
    responses(
        (status = 200, description = "Drift per frame", body = DriftReport),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "A signed-in operator: these are the supervisor's figures", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn drift(
    State(state): State<AppState>,
    _caller: Supervisor,
) -> ApiResult<Json<DriftReport>> {
    let t = &state.settings.thresholds;
    let frames = reports::drift(&state.store, t, Timestamp::now())
        .await?
        .into_iter()
        .map(|drift| FrameDriftView {
            due_text: drift.due.iter().map(|d| d.text()).collect(),
            drift,
        })
        .collect();
    Ok(Json(DriftReport {
        thresholds: DriftThresholds {
            translation_mm: t.drift_translation_mm,
            rotation_deg: t.drift_rotation_deg,
            max_frame_age_days: t.max_frame_age_days,
        },
        frames,
    }))
}
