//! Frames: the active ones, each immutable version with its matrix, quality and every vendor
//! format, one format alone, and points transformed between the user and the robot frame.
//! A frame id is the id of one immutable version; `active` says whether it is still the
//! newest of its robot, station and name. Reads carry an ETag for cheap polling.

use axum::Json;
use axum::extract::State;
use axum::http::HeaderMap;
use axum::response::Response;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use super::auth::Supervisor;
use super::error::{ApiError, ApiResult, Problem};
use super::etag::conditional_json;
use super::json::ApiJson;
use super::path::ApiPath;
use super::query::ApiQuery;
use crate::calib::surface::SurfaceCorrection;
use crate::calib::{Frame, Vendor, check_vector};
use crate::contract::{CONVENTION, FrameView, frame_document};

use crate::gateway::AppState;
use crate::reports::SurfaceExport;
use crate::store::FrameFilter;

/// `Frame::to_robot` or `Frame::to_user`.
type PointMap = fn(&Frame, &Vector3<f64>) -> Vector3<f64>;

/// Most points one transform call takes.
const MAX_TRANSFORM_POINTS: usize = 10_000;

/// One vendor format of a frame (`?format=`).
#[derive(Serialize, ToSchema)]
pub struct FrameExport {
    pub id: i64,
    pub version: i64,
    pub active: bool,
    pub convention: &'static str,
    pub format: FormatName,
    /// Value names with units, in order; for `matrix`, the 16 entries row by row.
    pub fields: Vec<String>,
    pub values: Vec<f64>,
}

/// A frame in full, or in one format.
#[derive(Serialize, ToSchema)]
#[serde(untagged)]
pub enum FrameResponse {
    Full(Box<FrameView>),
    Export(FrameExport),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum FormatName {
    Matrix,
    Ur,
    Abb,
    Kuka,
    Fanuc,
    Ros,
}

impl FormatName {
    fn vendor(self) -> Option<Vendor> {
        match self {
            FormatName::Matrix => None,
            FormatName::Ur => Some(Vendor::Ur),
            FormatName::Abb => Some(Vendor::Abb),
            FormatName::Kuka => Some(Vendor::Kuka),
            FormatName::Fanuc => Some(Vendor::Fanuc),
            FormatName::Ros => Some(Vendor::Ros),
        }
    }
}

#[derive(Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct FrameListQuery {
    pub robot: Option<String>,
    pub station: Option<String>,
    /// The frame name.
    pub name: Option<String>,
}

#[derive(Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct FormatQuery {
    /// `matrix`, `ur`, `abb`, `kuka`, `fanuc` or `ros`; absent: the whole frame.
    pub format: Option<FormatName>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Space {
    User,
    Robot,
}

#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TransformRequest {
    /// Points in the `from` frame, mm.
    #[schema(schema_with = crate::contract::schema::points)]
    pub points: Vec<[f64; 3]>,
    pub from: Space,
    /// Through the rigid frame and the surface correction the version's markers call for
    /// (nine or more, on a table that is not flat): P_robot = M · (x, y, z + h(x, y)). Without
    /// one, 422 `no_surface` says why.
    #[serde(default)]
    pub compensated: bool,
}

#[derive(Serialize, ToSchema)]
pub struct TransformResponse {
    pub frame_id: i64,
    pub convention: &'static str,
    pub from: Space,
    pub to: Space,
    /// The same points in the `to` frame, mm, in order.
    pub points: Vec<[f64; 3]>,
    /// The height correction used, when `compensated` was asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub surface: Option<SurfaceCorrection>,
}

/// The view of a stored version, or 404.
pub(super) async fn frame_view(state: &AppState, id: i64) -> ApiResult<FrameView> {
    frame_document(&state.store, id)
        .await?
        .ok_or_else(|| ApiError::not_found(format!("frame {id} does not exist")))
}

/// The active frames (the newest version of each robot, station and name), filtered.
#[utoipa::path(get, path = "/frames", tag = "frames", params(FrameListQuery),
    responses(
        (status = 200, description = "The active frames", body = Vec<FrameView>, headers(("ETag" = String))),
        (status = 304, description = "Unchanged since the ETag in If-None-Match"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "An operator: frames are read by supervisors, admins and tokens, as on the pages", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn list(
    State(state): State<AppState>,
    _caller: Supervisor,
    headers: HeaderMap,
    ApiQuery(q): ApiQuery<FrameListQuery>,
) -> ApiResult<Response> {
    let frames = state
        .store
        .active_frames(&FrameFilter {
            robot: q.robot,
            station: q.station,
            frame_name: q.name,
        })
        .await?;
    let views = frames
        .into_iter()
        .map(|f| FrameView::of(f, true))
        .collect::<Result<Vec<_>, _>>()?;
    conditional_json(&headers, &views)
}

/// One frame version, whole or in one format.
#[utoipa::path(get, path = "/frames/{id}", tag = "frames",
    params(("id" = i64, Path, description = "Frame version id"), FormatQuery),
    responses(
        (status = 200, description = "The frame, or one format of it", body = FrameResponse, headers(("ETag" = String))),
        (status = 304, description = "Unchanged since the ETag in If-None-Match"),
        (status = 400, description = "Unknown format", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "An operator: frames are read by supervisors, admins and tokens, as on the pages", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such frame", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn get(
    State(state): State<AppState>,
    _caller: Supervisor,
    headers: HeaderMap,
    ApiPath(id): ApiPath<i64>,
    ApiQuery(q): ApiQuery<FormatQuery>,
) -> ApiResult<Response> {
    let full = frame_view(&state, id).await?;
    let response = match q.format {
        None => FrameResponse::Full(Box::new(full)),
        Some(format) => FrameResponse::Export(export(&full, format)),
    };
    conditional_json(&headers, &response)
}

fn export(full: &FrameView, format: FormatName) -> FrameExport {
    let (fields, values) = match format.vendor() {
        Some(vendor) => (
            vendor.fields().iter().map(|f| (*f).to_owned()).collect(),
            full.formats.values(vendor),
        ),
        None => (
            (1..=4)
                .flat_map(|r| (1..=4).map(move |c| format!("m{r}{c}")))
                .collect(),
            full.matrix.iter().flatten().copied().collect(),
        ),
    };
    FrameExport {
        id: full.id,
        version: full.version,
        active: full.active,
        convention: CONVENTION,
        format,
        fields,
        values,
    }
}

/// Every version of the frame this version belongs to, newest first.
#[utoipa::path(get, path = "/frames/{id}/versions", tag = "frames",
    params(("id" = i64, Path, description = "Any version id of the frame")),
    responses(
        (status = 200, description = "The versions, newest first", body = Vec<FrameView>, headers(("ETag" = String))),
        (status = 304, description = "Unchanged since the ETag in If-None-Match"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "An operator: frames are read by supervisors, admins and tokens, as on the pages", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such frame", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn versions(
    State(state): State<AppState>,
    _caller: Supervisor,
    headers: HeaderMap,
    ApiPath(id): ApiPath<i64>,
) -> ApiResult<Response> {
    let versions = state.store.sibling_versions(id).await?;
    if versions.is_empty() {
        return Err(ApiError::not_found(format!("frame {id} does not exist")));
    }
    let views = versions
        .into_iter()
        .enumerate()
        .map(|(i, f)| FrameView::of(f, i == 0))
        .collect::<Result<Vec<_>, _>>()?;
    conditional_json(&headers, &views)
}

/// The version's surface correction as exported: a grid every 10 mm over its markers'
/// rectangle (user x, y mm → dz mm) and the quadratic, or `surface: null` with why none was
/// chosen.
#[utoipa::path(get, path = "/frames/{id}/surface", tag = "frames",
    params(("id" = i64, Path, description = "Frame version id")),
    responses(
        (status = 200, description = "The correction's grid and quadratic, or why there is none", body = SurfaceExport),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "An operator: frames are read by supervisors, admins and tokens, as on the pages", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such frame", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn surface(
    State(state): State<AppState>,
    _caller: Supervisor,
    ApiPath(id): ApiPath<i64>,
) -> ApiResult<Json<SurfaceExport>> {
    let surface = state.sessions().surface_or_why(id).await?;
    Ok(Json(SurfaceExport::new(
        id,
        surface.as_ref().map_err(String::as_str),
    )))
}

/// Transforms points between the user frame and the robot frame with this version (mm).
#[utoipa::path(post, path = "/frames/{id}/transform", tag = "frames", request_body = TransformRequest,
    params(("id" = i64, Path, description = "Frame version id")),
    responses(
        (status = 200, description = "The points in the other frame", body = TransformResponse),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "An operator: frames are read by supervisors, admins and tokens, as on the pages", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such frame", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body over the limit", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "A coordinate that is not a finite number of mm; too many points; `compensated` for a frame without a surface correction (`no_surface`)", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn transform(
    State(state): State<AppState>,
    _caller: Supervisor,
    ApiPath(id): ApiPath<i64>,
    ApiJson(request): ApiJson<TransformRequest>,
) -> ApiResult<Json<TransformResponse>> {
    if request.points.len() > MAX_TRANSFORM_POINTS {
        return Err(crate::calib::CalibError::InvalidInput(format!(
            "{} points given; at most {MAX_TRANSFORM_POINTS} per call",
            request.points.len()
        ))
        .into());
    }
    let stored = state
        .store
        .frame_version(id)
        .await?
        .ok_or_else(|| ApiError::not_found(format!("frame {id} does not exist")))?;
    let frame = stored.frame()?;
    let surface = match request.compensated {
        true => Some(state.sessions().surface(id).await?),
        false => None,
    };
    let (to, map): (Space, PointMap) = match request.from {
        Space::User => (Space::Robot, Frame::to_robot),
        Space::Robot => (Space::User, Frame::to_user),
    };
    let points = request
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let v = Vector3::from(*p);
            check_vector(&format!("point {}", i + 1), &v)?;
            let mapped = match (&surface, request.from) {
                (Some(s), Space::User) => s.to_robot(&frame, &v),
                // h depends on x and y only, so taking it off the rigid user point is exact.
                (Some(s), Space::Robot) => {
                    let u = frame.to_user(&v);
                    Vector3::new(u.x, u.y, u.z - s.height_mm(u.x, u.y))
                }
                (None, _) => map(&frame, &v),
            };
            Ok(mapped.into())
        })
        .collect::<ApiResult<Vec<[f64; 3]>>>()?;
    Ok(Json(TransformResponse {
        frame_id: id,
        convention: CONVENTION,
        from: request.from,
        to,
        points,
        surface,
    }))
}
