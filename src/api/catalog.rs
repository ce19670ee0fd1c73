//! What the server knows about: robots (with what they can do and whether they are connected
//! now), stations and marker layouts.

use axum::Json;
use axum::extract::State;
use serde::Serialize;
use utoipa::ToSchema;

use super::auth::Reader;
use super::error::{ApiResult, Problem};
use crate::config::{BackendKind, Brand, StationSettings};
use crate::gateway::AppState;
use crate::layouts::Layout;
use crate::robot::{Capabilities, ConnectionState};
use crate::session::LayoutForecast;

#[derive(Serialize, ToSchema)]
pub struct RobotView {
    pub name: String,
    pub brand: Brand,
    pub backend: BackendKind,
    /// The robot's own repeatability (ISO 9283 RP), mm.
    pub reference_rp_mm: f64,
    pub capabilities: CapabilitiesView,
    pub connection: ConnectionView,
    /// True while the robot moves.
    pub moving: bool,
    /// The latest TCP position in the robot frame, mm.
    pub tcp_mm: Option<[f64; 3]>,
}

#[derive(Serialize, ToSchema)]
pub struct CapabilitiesView {
    pub can_move: bool,
    pub has_probe: bool,
    pub external_3d: bool,
    /// The simulator: `POST /sessions/{id}/sim/guide` exists for it.
    pub simulated: bool,
}

impl From<Capabilities> for CapabilitiesView {
    fn from(c: Capabilities) -> Self {
        Self {
            can_move: c.can_move,
            has_probe: c.has_probe,
            external_3d: c.external_3d,
            simulated: c.simulated,
        }
    }
}

#[derive(Serialize, ToSchema)]
pub struct ConnectionView {
    /// `connected`, `lost` or `reconnecting`.
    pub state: &'static str,
    pub reason: Option<String>,
    pub attempt: Option<u32>,
}

impl From<&ConnectionState> for ConnectionView {
    fn from(c: &ConnectionState) -> Self {
        match c {
            ConnectionState::Connected => Self {
                state: "connected",
                reason: None,
                attempt: None,
            },
            ConnectionState::Lost { reason } => Self {
                state: "lost",
                reason: Some(reason.clone()),
                attempt: None,
            },
            ConnectionState::Reconnecting { attempt, reason } => Self {
                state: "reconnecting",
                reason: Some(reason.clone()),
                attempt: Some(*attempt),
            },
        }
    }
}

/// The configured robots.
#[utoipa::path(get, path = "/robots", tag = "catalog",
    responses(
        (status = 200, description = "Every configured robot", body = Vec<RobotView>),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn robots(State(state): State<AppState>, _caller: Reader) -> Json<Vec<RobotView>> {
    Json(
        state
            .fleet
            .iter()
            .map(|robot| {
                let live = robot.backend.watch().borrow().clone();
                RobotView {
                    name: robot.settings.name.clone(),
                    brand: robot.settings.brand,
                    backend: robot.settings.backend,
                    reference_rp_mm: robot.settings.reference_rp_mm,
                    capabilities: robot.backend.capabilities().into(),
                    connection: (&live.connection).into(),
                    moving: live.moving,
                    tcp_mm: live.tcp.map(|t| t.position_mm.into()),
                }
            })
            .collect(),
    )
}

/// The configured stations (places on the line that own user frames).
#[utoipa::path(get, path = "/stations", tag = "catalog",
    responses(
        (status = 200, description = "Every station", body = Vec<StationSettings>),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn stations(
    State(state): State<AppState>,
    _caller: Reader,
) -> Json<Vec<StationSettings>> {
    Json(state.settings.stations.clone())
}

/// The marker layouts: built-in ones and supervisors' custom ones (user coordinates, mm).
#[utoipa::path(get, path = "/layouts", tag = "catalog",
    responses(
        (status = 200, description = "Every layout", body = Vec<Layout>),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn layouts(
    State(state): State<AppState>,
    _caller: Reader,
) -> ApiResult<Json<Vec<Layout>>> {
    Ok(Json(state.sessions().layouts().await?))
}

/// The robot a forecast is for.
#[derive(serde::Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ForecastQuery {
    /// A configured robot; its repeatability (newest reference run, or configured value) and
    /// touch noise are what the forecast starts from.
    pub robot: String,
}

/// What a layout is expected to give on a robot before the first capture: the expected RP at
/// each marker of a frame re-taught every cycle (ISO 9283, probe along z), their RP_all and
/// its ratio to the robot's own repeatability (first-order propagation of the touch noise).
#[utoipa::path(get, path = "/layouts/{name}/forecast", tag = "catalog", params(("name" = String, Path, description = "Layout name"), ForecastQuery),
    responses(
        (status = 200, description = "The forecast, mm", body = LayoutForecast),
        (status = 400, description = "No robot given", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Unknown robot or layout", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn forecast(
    State(state): State<AppState>,
    _caller: Reader,
    super::path::ApiPath(name): super::path::ApiPath<String>,
    super::query::ApiQuery(query): super::query::ApiQuery<ForecastQuery>,
) -> ApiResult<Json<LayoutForecast>> {
    Ok(Json(state.sessions().forecast(&query.robot, &name).await?))
}
