//! The headless wizard: the same `session` domain calls as the tablet's screens, in JSON.
//! A session started here stands at Capture at once (the caller has placed the markers).

use axum::Json;
use axum::extract::State;
use axum::http::StatusCode;
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use super::auth::{Reader, Supervisor, Writer};
use super::error::{ApiError, ApiResult, Problem};
use super::frames::frame_view;
use super::json::ApiJson;
use super::path::ApiPath;
use super::query::ApiQuery;
use super::session_view::{SessionSummary, SessionView};
use crate::calib::Evidence;
use crate::contract::FrameView;
use crate::contract::SolveResponse;
use crate::gateway::AppState;
use crate::reports::{self, Cursor, DEFAULT_PAGE_SIZE, HistoryFilter};
use crate::session::{Acceptor, FarCapture, StartRequest, StepTimes, Touch, Verdict, check_owner};

#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NewSession {
    /// A robot name from `GET /robots`.
    #[schema(example = "sim-1")]
    pub robot: String,
    /// A station name from `GET /stations`.
    #[schema(example = "station-1")]
    pub station: String,
    /// 1–40 letters, digits, `-`, `_`, `.`, beginning with a letter or a digit.
    #[schema(
        example = "table-A",
        max_length = 40,
        pattern = "^[A-Za-z0-9][A-Za-z0-9._-]*$"
    )]
    pub frame_name: String,
    /// A layout name from `GET /layouts`.
    #[schema(example = "iso5-close")]
    pub layout: String,
}

#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CaptureRequest {
    /// A marker of the session's layout.
    #[schema(example = "P1")]
    pub marker: String,
    /// A robot position measured elsewhere, robot frame, mm. Absent: capture from the robot.
    #[serde(default)]
    #[schema(min_items = 3, max_items = 3)]
    pub robot: Option<[f64; 3]>,
    /// `true`: one more touch of a captured marker, fitted with its touches so far (409
    /// `not_touched_yet` without one). Absent or `false`: the capture replaces every touch
    /// of the marker (a recapture).
    #[serde(default)]
    pub again: bool,
}

#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct GuideRequest {
    #[schema(example = "P1")]
    pub marker: String,
}

#[derive(Serialize, ToSchema)]
pub struct GuideResponse {
    pub marker: String,
    /// Where the simulated tip is now, robot frame, mm.
    pub tcp_mm: [f64; 3],
}

impl GuideResponse {
    /// Where `robot`'s tip is after it was guided onto `marker`.
    pub async fn after_guide(
        state: &AppState,
        robot: &str,
        marker: String,
    ) -> ApiResult<Json<Self>> {
        let tcp = state.sessions().robot(robot)?.backend.tcp().await?;
        Ok(Json(Self {
            marker,
            tcp_mm: tcp.position_mm.into(),
        }))
    }
}

/// The fit of a session and what it means.
#[derive(Serialize, ToSchema)]
pub struct SessionSolution {
    pub session: SessionView,
    /// The same document as `POST /solve` answers.
    pub solution: SolveResponse,
    pub verdict: Verdict,
    /// What the fit's figures can judge: `exact` (three points; the residuals only show how
    /// far the touches disagree with the layout's distances, no RMS judges the frame) or
    /// `fitted` (RMS and leave-one-out judge it).
    pub evidence: Evidence,
    /// The frame's summary figure in the words every screen uses.
    pub summary: String,
    /// How far the fit is from the active frame of the same robot, station and name.
    pub previous: Option<PreviousFrame>,
    pub times: StepTimes,
    /// The robot's reference repeatability the verdict compares with, mm.
    pub reference_rp_mm: f64,
}

#[derive(Serialize, ToSchema)]
pub struct PreviousFrame {
    pub frame_version_id: i64,
    pub version: i64,
    /// Distance between the two origins, mm.
    pub translation_mm: f64,
    pub rotation_deg: f64,
    /// Beyond a drift threshold: the cobot or the table was moved or bumped (as `/drift`
    /// flags it).
    pub moved_or_bumped: bool,
}

/// The paging half of the session list's query; the filter half is the history's
/// [`HistoryFilter`].
#[derive(Deserialize, IntoParams, Default)]
#[serde(default)]
#[into_params(parameter_in = Query)]
pub struct PageQuery {
    /// The previous page's `next_cursor`.
    pub cursor: Option<String>,
    /// Page size, 1–200 (default 50).
    #[param(minimum = 1, maximum = 200)]
    pub limit: Option<i64>,
}

#[derive(Serialize, ToSchema)]
pub struct SessionPage {
    /// Newest first.
    pub items: Vec<SessionSummary>,
    /// Pass as `cursor` for the next page; `null` on the last page.
    pub next_cursor: Option<String>,
}

const MAX_PAGE: i64 = 200;

/// Starts a calibration session; it stands at Capture, with its markers.
#[utoipa::path(post, path = "/sessions", tag = "sessions", request_body = NewSession,
    responses(
        (status = 201, description = "The new session with its markers", body = SessionView),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "A read token", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The robot has an open session (`robot_in_use`) or a verification run (`robot_busy`)", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Unknown robot, station or layout; bad frame name", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn create(
    State(state): State<AppState>,
    Writer(caller): Writer,
    ApiJson(new): ApiJson<NewSession>,
) -> ApiResult<(StatusCode, Json<SessionView>)> {
    let ctx = state.sessions();
    let id = ctx
        .start(
            caller.user_id,
            StartRequest {
                robot: &new.robot,
                station: &new.station,
                frame_name: &new.frame_name,
                layout: &new.layout,
                start_opened_at: None,
            },
        )
        .await?;
    ctx.confirm_placement(caller.edit(), id).await?;
    let view = SessionView::from(&ctx.state(id).await?);
    Ok((StatusCode::CREATED, Json(view)))
}

/// Sessions, newest first, filtered and paged by the supervisor history's own query.
#[utoipa::path(get, path = "/sessions", tag = "sessions", params(HistoryFilter, PageQuery),
    responses(
        (status = 200, description = "One page of sessions", body = SessionPage),
        (status = 400, description = "A bad filter or limit", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "A cursor this server did not give", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "An operator: the history is the supervisor's, as on the pages", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn list(
    State(state): State<AppState>,
    _caller: Supervisor,
    ApiQuery(filter): ApiQuery<HistoryFilter>,
    ApiQuery(paging): ApiQuery<PageQuery>,
) -> ApiResult<Json<SessionPage>> {
    let limit = paging.limit.unwrap_or(DEFAULT_PAGE_SIZE);
    if !(1..=MAX_PAGE).contains(&limit) {
        return Err(ApiError::bad_request(
            "invalid_query",
            format!("limit must be 1 to {MAX_PAGE}, not {limit}"),
        ));
    }
    let after = paging.cursor.as_deref().map(decode_cursor).transpose()?;
    let page = reports::history_page(&state.store, &filter, after.as_ref(), limit).await?;
    Ok(Json(SessionPage {
        items: page.entries.iter().map(SessionSummary::from).collect(),
        next_cursor: page.next.as_ref().map(encode_cursor),
    }))
}

/// The history's keyset position, hex-encoded: opaque, so clients pass it back rather than
/// build one, and safe in a URL as it is.
fn encode_cursor(cursor: &Cursor) -> String {
    hex::encode(cursor.encode())
}

fn decode_cursor(text: &str) -> ApiResult<Cursor> {
    hex::decode(text)
        .ok()
        .and_then(|bytes| String::from_utf8(bytes).ok())
        .and_then(|plain| Cursor::decode(&plain))
        // Any text is a well-formed cursor to the schema (it is opaque): one this server did
        // not give is refused as unusable, a 422, like an unknown robot.
        .ok_or_else(|| {
            ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "invalid_cursor",
                format!("cursor {text:?} is not one this server gave; start from the first page"),
            )
        })
}

/// A session with its markers, captures, distance check and predictions.
#[utoipa::path(get, path = "/sessions/{id}", tag = "sessions",
    params(("id" = i64, Path, description = "Session id")),
    responses(
        (status = 200, description = "The session", body = SessionView),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "An operator reading another user's session (`not_your_session`)", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such session", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn get(
    State(state): State<AppState>,
    Reader(caller): Reader,
    ApiPath(id): ApiPath<i64>,
) -> ApiResult<Json<SessionView>> {
    let s = state.sessions().state(id).await?;
    check_owner(&s.session, caller.edit())?;
    Ok(Json(SessionView::from(&s)))
}

/// Captures a marker: from the robot (`{"marker"}`), or a position measured elsewhere
/// (`{"marker", "robot": [x, y, z]}`, mm). A recapture replaces the marker's touches;
/// `"again": true` adds one more touch of it.
#[utoipa::path(post, path = "/sessions/{id}/captures", tag = "sessions", request_body = CaptureRequest,
    params(("id" = i64, Path, description = "Session id")),
    responses(
        (status = 201, description = "The session after the capture: distance check, and from three captures on the predictions", body = SessionView),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "A read token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such session", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The session is closed or not capturing; the robot is moving; `not_moved`: the position is where another marker was captured; `not_touched_yet`: `again` on a marker without a capture", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Unknown marker; coordinates not finite", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "The robot is not connected", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn capture(
    State(state): State<AppState>,
    Writer(caller): Writer,
    ApiPath(id): ApiPath<i64>,
    ApiJson(request): ApiJson<CaptureRequest>,
) -> ApiResult<(StatusCode, Json<SessionView>)> {
    let ctx = state.sessions();
    // A machine is not asked about a capture far from its prediction (it has no one to ask);
    // the distance check and the verdict still judge it, and the session shows the prediction.
    let far = FarCapture::Confirmed;
    let touch = if request.again {
        Touch::Again
    } else {
        Touch::Replace
    };
    let marker = (request.marker.as_str(), touch);
    let after = match request.robot {
        Some(robot_mm) => {
            ctx.capture_manual(caller.edit(), id, marker, robot_mm, far)
                .await?
        }
        None => {
            ctx.capture_from_robot(caller.edit(), id, marker, far)
                .await?
        }
    };
    Ok((StatusCode::CREATED, Json(SessionView::from(&after))))
}

/// Simulator only: puts the simulated tip on a marker (stands in for hand guiding).
#[utoipa::path(post, path = "/sessions/{id}/sim/guide", tag = "sessions", request_body = GuideRequest,
    params(("id" = i64, Path, description = "Session id")),
    responses(
        (status = 200, description = "The tip is on the marker", body = GuideResponse),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "A read token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such session, or its robot is not the simulator", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The session is not capturing", body = Problem, content_type = "application/problem+json"),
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
    ctx.guide_to_marker(id, &request.marker).await?;
    let robot = ctx.session(id).await?.robot;
    GuideResponse::after_guide(&state, &robot, request.marker).await
}

/// Fits the captured markers: the frame, its quality, the verdict. Moves the session to its
/// Result step (again answers the same fit when it is there already).
#[utoipa::path(post, path = "/sessions/{id}/solve", tag = "sessions",
    params(("id" = i64, Path, description = "Session id")),
    responses(
        (status = 200, description = "The fit and its verdict", body = SessionSolution),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "A read token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such session", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Markers still missing; session closed", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid geometry", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn solve(
    State(state): State<AppState>,
    Writer(caller): Writer,
    ApiPath(id): ApiPath<i64>,
) -> ApiResult<Json<SessionSolution>> {
    let ctx = state.sessions();
    if ctx.session(id).await?.step == crate::session::Step::Capture {
        ctx.finish_capture(caller.edit(), id).await?;
    }
    let result = ctx.result(id).await?;
    let quality = &result.solution.quality;
    let points = quality.residuals_mm.len();
    let evidence = Evidence::of(result.solution.method, points);
    Ok(Json(SessionSolution {
        session: SessionView::from(&result.state),
        solution: SolveResponse::from(&result.solution),
        verdict: result.verdict,
        evidence,
        summary: evidence.summary(points as i64, Some(quality.rms_mm)),
        previous: result.previous.map(|p| PreviousFrame {
            frame_version_id: p.frame.id,
            version: p.frame.version,
            translation_mm: p.change.translation_mm,
            rotation_deg: p.change.rotation_deg,
            moved_or_bumped: p.moved_or_bumped,
        }),
        times: result.times,
        reference_rp_mm: result.reference_rp_mm,
    }))
}

/// What an accept may carry: the reason a supervisor accepts a red result.
#[derive(Debug, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AcceptRequest {
    /// Required (5 to 500 characters) to accept a red verdict ("do not use"), which only a
    /// supervisor or admin may do; stored with the frame version. Ignored otherwise.
    #[schema(min_length = 5, max_length = 500)]
    pub reason: Option<String>,
}

/// Accepts the fit: a new immutable frame version, active at once. A red verdict is refused
/// (409 `red_verdict`) to an operator; a supervisor, an admin or a token (which acts for the
/// admin who created it) accepts it only with a `reason` (else 422 `reason_needed`).
#[utoipa::path(post, path = "/sessions/{id}/accept", tag = "sessions",
    params(("id" = i64, Path, description = "Session id")),
    request_body(content = Option<AcceptRequest>, description = "Optional; `reason` to accept a red result"),
    responses(
        (status = 201, description = "The new frame version", body = FrameView),
        (status = 422, description = "A red result without a reason", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "A read token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such session", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Not solved yet, closed, or a red result refused to an operator", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn accept(
    State(state): State<AppState>,
    Writer(caller): Writer,
    ApiPath(id): ApiPath<i64>,
    request: Option<ApiJson<Option<AcceptRequest>>>,
) -> ApiResult<(StatusCode, Json<FrameView>)> {
    // No body and a JSON `null` both mean no reason.
    let request = request.and_then(|ApiJson(r)| r).unwrap_or_default();
    let by = Acceptor {
        user_id: caller.user_id,
        role: caller.role,
        reason: request.reason.as_deref(),
        seen: None,
    };
    let frame_id = state.sessions().accept(by, id).await?;
    Ok((
        StatusCode::CREATED,
        Json(frame_view(&state, frame_id).await?),
    ))
}

/// Ends the session without a frame.
#[utoipa::path(post, path = "/sessions/{id}/discard", tag = "sessions",
    params(("id" = i64, Path, description = "Session id")),
    responses(
        (status = 200, description = "The discarded session", body = SessionView),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "A read token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such session", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Accepted or discarded already", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn discard(
    State(state): State<AppState>,
    Writer(caller): Writer,
    ApiPath(id): ApiPath<i64>,
) -> ApiResult<Json<SessionView>> {
    let ctx = state.sessions();
    ctx.session(id).await?;
    ctx.discard(caller.edit(), id).await?;
    Ok(Json(SessionView::from(&ctx.state(id).await?)))
}
