//! Verification and reference runs (ISO 9283): start one, then poll it. The runs are the
//! server's own background tasks ([`crate::verifier::Verifier`]), the same ones the
//! verification pages start and show, so a run started here appears on `/verifications/{id}`
//! and the other way round; the figures are the domain's, never computed here.

use axum::Json;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::PREFIX;
use super::auth::{Reader, Writer};
use super::error::{ApiError, ApiResult, Problem};
use super::json::{ApiJson, whole_number};
use super::path::ApiPath;
use crate::calib::repeatability::PoseRepeatability;
use crate::gateway::AppState;
use crate::iso9283::{ISO_CYCLES, Measurement};
use crate::kinds::Timestamp;
use crate::store::StoredRunKind;
use crate::verifier::{Mode, Reference, RunVerdict, RunView, VerificationError};

/// How the frame is verified.
#[derive(Clone, Copy, Debug, Default, Deserialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum VerificationMode {
    /// The frame as accepted: M · u commanded every cycle.
    #[default]
    Fixed,
    /// The study's procedure: the markers re-captured and the frame re-fitted every cycle
    /// (only where the robot can re-capture unattended: the simulator).
    Reteach,
}

impl From<VerificationMode> for Mode {
    fn from(mode: VerificationMode) -> Self {
        match mode {
            VerificationMode::Fixed => Mode::FrameFixed,
            VerificationMode::Reteach => Mode::Reteach,
        }
    }
}

fn iso_cycles() -> i64 {
    ISO_CYCLES as i64
}

#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NewVerification {
    /// Cycles over every marker of the frame's session, 2 to 1000 (default: ISO 9283's 30).
    #[serde(default = "iso_cycles", deserialize_with = "whole_number")]
    #[schema(minimum = 2, maximum = 1000)]
    pub cycles: i64,
    /// Default `fixed`.
    #[serde(default)]
    pub mode: VerificationMode,
}

#[derive(Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NewReferenceRun {
    /// Cycles over the markers of the robot's newest frame, 2 to 1000 (default: 30).
    #[serde(default = "iso_cycles", deserialize_with = "whole_number")]
    #[schema(minimum = 2, maximum = 1000)]
    pub cycles: i64,
}

/// A run, while it runs and once it has ended.
#[derive(Serialize, ToSchema)]
pub struct VerificationView {
    pub id: i64,
    /// `reference` (the robot's own repeatability, no frame), `frame_fixed` or `reteach`.
    #[schema(value_type = String)]
    pub kind: StoredRunKind,
    pub robot: String,
    /// The frame version verified; none for a reference run.
    pub frame_version_id: Option<i64>,
    pub session_id: Option<i64>,
    /// `running`, `paused`, `cancelled`, `interrupted`, `completed` or `discarded`.
    pub state: &'static str,
    #[schema(value_type = String)]
    pub created_at: Timestamp,
    /// When the run entered its state.
    #[schema(value_type = String)]
    pub state_at: Timestamp,
    /// Cycles requested.
    pub cycles: usize,
    pub progress: ProgressView,
    /// Why the run stopped, when an error stopped it.
    pub error: Option<String>,
    /// The figures, once completed.
    pub result: Option<ResultView>,
    /// What the result is compared with; none for a reference run or before completion.
    pub reference: Option<ReferenceView>,
    /// Green, amber or red against the configured ratio thresholds, once completed.
    pub verdict: Option<RunVerdict>,
}

#[derive(Serialize, ToSchema)]
pub struct ProgressView {
    /// Samples taken and stored (one per pose and cycle).
    pub samples_done: usize,
    pub samples_total: usize,
    /// Whether a task of this server drives the run now.
    pub live: bool,
    /// While live: the cycle (1-based) and pose about to be measured.
    pub cycle: Option<usize>,
    pub pose: Option<String>,
    /// While live: estimated seconds left, from the pace so far.
    pub time_left_s: Option<f64>,
}

/// The study's Tables 4/5 for this run.
#[derive(Serialize, ToSchema)]
pub struct ResultView {
    pub measurement: Measurement,
    /// Cycles completed for every pose.
    pub cycles: usize,
    /// Whether every requested sample was taken.
    pub complete: bool,
    pub poses: Vec<PoseView>,
    /// RMS of the per-pose RP, mm.
    pub rp_all_mm: f64,
    /// The reference RP_all compared with, mm.
    pub reference_rp_all_mm: Option<f64>,
    /// RP_all / reference RP_all: 1.0 is the robot's physical limit.
    pub ratio_to_reference: Option<f64>,
    /// When the result was computed (RFC 3339, UTC).
    #[schema(value_type = Option<String>)]
    pub computed_at: Option<Timestamp>,
}

/// One pose: n, mean, RP, AP and box statistics (mm), next to the reference run's RP.
#[derive(Serialize, ToSchema)]
pub struct PoseView {
    pub name: String,
    #[serde(flatten)]
    pub repeatability: PoseRepeatability,
    /// The reference run's RP at this pose, mm, when it measured the same poses.
    pub reference_rp_mm: Option<f64>,
}

#[derive(Serialize, ToSchema)]
pub struct ReferenceView {
    /// `measured` (a reference run: `run_id`, `measured_at`) or `configured`.
    #[serde(flatten)]
    pub reference: Reference,
    /// Where the value comes from, as the run page says it.
    pub description: String,
}

impl VerificationView {
    fn new(state: &AppState, view: RunView) -> Self {
        let RunView {
            report,
            live,
            error,
        } = view;
        let progress = live.as_ref().and_then(|l| l.progress.as_ref());
        let result = report.result.as_ref().map(|r| ResultView {
            measurement: r.measurement,
            cycles: r.cycles,
            complete: r.complete,
            poses: r
                .poses
                .iter()
                .enumerate()
                .map(|(i, p)| PoseView {
                    name: p.name.clone(),
                    repeatability: p.repeatability.clone(),
                    reference_rp_mm: report.reference_rp_mm(i),
                })
                .collect(),
            rp_all_mm: r.rp_all_mm,
            reference_rp_all_mm: r.reference_rp_all_mm,
            ratio_to_reference: r.ratio_to_reference,
            computed_at: report.computed_at,
        });
        Self {
            progress: ProgressView {
                samples_done: report.samples_taken,
                samples_total: report.samples_total,
                live: live.is_some(),
                cycle: progress.map(|p| p.cycle),
                pose: progress.map(|p| p.pose.clone()),
                time_left_s: progress.and_then(|p| p.time_left_s),
            },
            error,
            result,
            reference: report.reference.as_ref().map(|r| ReferenceView {
                description: r.describe(),
                reference: r.clone(),
            }),
            verdict: report.verdict(&state.settings.thresholds),
            id: report.run.id,
            state: report.run.state.as_str(),
            cycles: report.run.spec.cycles,
            kind: report.run.kind,
            robot: report.run.robot,
            frame_version_id: report.run.frame_version_id,
            session_id: report.run.session_id,
            created_at: report.run.created_at,
            state_at: report.run.state_at,
        }
    }
}

/// A negative count is refused here; the range itself is the domain's to check.
fn cycles(requested: i64) -> Result<usize, VerificationError> {
    usize::try_from(requested).map_err(|_| {
        VerificationError::BadInput(format!(
            "{requested} cycles requested; a run needs a positive number of cycles \
             (ISO 9283 uses {ISO_CYCLES})"
        ))
    })
}

/// 202 with the new run, and where to poll it.
async fn started(
    state: &AppState,
    id: i64,
) -> ApiResult<(StatusCode, HeaderMap, Json<VerificationView>)> {
    let view = VerificationView::new(state, state.verifier.view(id).await?);
    let mut headers = HeaderMap::new();
    let location = format!("{PREFIX}/verifications/{id}");
    headers.insert(
        header::LOCATION,
        HeaderValue::from_str(&location).map_err(ApiError::internal)?,
    );
    Ok((StatusCode::ACCEPTED, headers, Json(view)))
}

/// Starts a verification run of a frame version over its session's markers, in the
/// background; poll the answer's `Location`.
#[utoipa::path(post, path = "/frames/{id}/verifications", tag = "verification",
    request_body = NewVerification,
    params(("id" = i64, Path, description = "Frame version id")),
    responses(
        (status = 202, description = "The run, started", body = VerificationView, headers(("Location" = String, description = "/api/v1/verifications/{id}"))),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "A read token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such frame", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The robot has an open session (`robot_in_use`) or a run already (`robot_busy`)", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Cycles out of range; the robot cannot do this run (no probe, cannot re-teach); the frame's markers are unknown", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn start_frame(
    State(state): State<AppState>,
    Writer(caller): Writer,
    ApiPath(id): ApiPath<i64>,
    ApiJson(request): ApiJson<NewVerification>,
) -> ApiResult<(StatusCode, HeaderMap, Json<VerificationView>)> {
    let run = state
        .verifier
        .start_frame(
            caller.user_id,
            id,
            request.mode.into(),
            cycles(request.cycles)?,
        )
        .await?;
    started(&state, run).await
}

/// Starts a reference run of a robot: the robot coordinates above the markers of its newest
/// accepted frame, commanded straight (no frame involved). Its RP_all becomes the reference
/// every later verdict of the robot compares with.
#[utoipa::path(post, path = "/robots/{name}/reference-runs", tag = "verification",
    request_body = NewReferenceRun,
    params(("name" = String, Path, description = "Robot name")),
    responses(
        (status = 202, description = "The run, started", body = VerificationView, headers(("Location" = String, description = "/api/v1/verifications/{id}"))),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 403, description = "A read token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such robot", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The robot has an open session (`robot_in_use`) or a run already (`robot_busy`)", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Cycles out of range; the robot cannot do this run (no probe); it has no accepted frame yet", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn start_reference(
    State(state): State<AppState>,
    Writer(caller): Writer,
    ApiPath(name): ApiPath<String>,
    ApiJson(request): ApiJson<NewReferenceRun>,
) -> ApiResult<(StatusCode, HeaderMap, Json<VerificationView>)> {
    // The robot is the resource here: unknown, it is a 404 rather than a bad body's 422.
    state
        .verifier
        .robot(&name)
        .map_err(|e| ApiError::new(StatusCode::NOT_FOUND, "robot_not_found", e.to_string()))?;
    let run = state
        .verifier
        .start_reference(caller.user_id, &name, cycles(request.cycles)?)
        .await?;
    started(&state, run).await
}

/// A run: its progress while it runs; once completed, RP and AP per pose, RP_all, the
/// reference it is compared with, the ratio and the verdict (what `/verifications/{id}`
/// shows).
#[utoipa::path(get, path = "/verifications/{id}", tag = "verification",
    params(("id" = i64, Path, description = "Verification (or reference) run id")),
    responses(
        (status = 200, description = "The run", body = VerificationView),
        (status = 401, description = "No credentials", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such run", body = Problem, content_type = "application/problem+json"),
    ),
    security(("bearer" = [])))]
pub async fn get(
    State(state): State<AppState>,
    _caller: Reader,
    ApiPath(id): ApiPath<i64>,
) -> ApiResult<Json<VerificationView>> {
    let view = state.verifier.view(id).await?;
    Ok(Json(VerificationView::new(&state, view)))
}
