//! Verification pages (issue 6): verify a frame version (`/frames/{id}/verify`), a run with
//! live progress and its figures (`/verifications/{id}`), a robot's reference run
//! (`/robots/{name}/reference`) and the hold-out check. Handlers parse, call
//! [`crate::verifier`] and render.

use std::convert::Infallible;
use std::time::Duration;

use askama::Template;
use axum::Router;
use axum::extract::{Path, State};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{Html, IntoResponse, Redirect, Response};
use axum::routing::{get, post};
use futures::Stream;
use nalgebra::Vector3;
use serde::Deserialize;
use tokio::sync::watch;
use tokio_stream::StreamExt;
use tokio_stream::wrappers::WatchStream;

use super::pages::{Chrome, duration, mm};
use super::wizard::ActionForm;
use crate::charts::{BoxPlot, BoxSeries, repeatability_axis};
use crate::gateway::{AppState, WebError, WebResult};
use crate::gateway::{CsrfForm, CurrentUser, HasCsrf};
use crate::iso9283::ISO_CYCLES;
use crate::store::StoredRunKind;
use crate::verifier::{Live, Mode, RunReport, RunView, VerificationError};

/// Progress needs no more than ten updates a second on a tablet.
const LIVE_INTERVAL: Duration = Duration::from_millis(100);

/// The pages; the live stream is separate because it must not time out.
pub fn pages() -> Router<AppState> {
    Router::new()
        .route("/frames/{id}/verify", get(frame_page).post(start_frame_run))
        .route("/frames/{id}/holdout", post(holdout))
        .route("/verifications/{id}", get(run_page))
        .route("/verifications/{id}/{action}", post(control))
        .route(
            "/robots/{name}/reference",
            get(reference_page).post(start_reference_run),
        )
}

pub fn live() -> Router<AppState> {
    Router::new().route("/verifications/{id}/live", get(live_events))
}

/// One run in a list.
struct RunRow {
    id: i64,
    kind: &'static str,
    state: &'static str,
    date: String,
}

/// What can be started here, or why nothing can.
struct OfferView {
    can_run: bool,
    reteach: bool,
    missing: Option<String>,
}

impl OfferView {
    fn of(state: &AppState, robot: &str) -> WebResult<Self> {
        let offer = state.verifier.offer(robot)?;
        Ok(Self {
            can_run: !offer.measurements.is_empty(),
            reteach: offer.reteach_per_cycle,
            missing: offer.missing,
        })
    }
}

struct HoldoutRow {
    marker: String,
    user: String,
    error: String,
    date: String,
}

#[derive(Template)]
#[template(path = "verify_frame.html")]
struct FramePage {
    chrome: Chrome,
    frame_id: i64,
    robot: String,
    station: String,
    frame_name: String,
    version: i64,
    offer: OfferView,
    cycles: usize,
    reference: String,
    runs: Vec<RunRow>,
    holdouts: Vec<HoldoutRow>,
    simulated: bool,
}

fn kind_label(kind: StoredRunKind) -> &'static str {
    match kind {
        StoredRunKind::Reference => "reference run",
        StoredRunKind::Reteach => "re-teach per cycle",
        StoredRunKind::FrameFixed => "frame fixed",
    }
}

pub async fn frame_page(
    State(state): State<AppState>,
    user: CurrentUser,
    Path(id): Path<i64>,
) -> WebResult<Response> {
    let verifier = &state.verifier;
    let frame = verifier.frame_version(id).await?;
    let runs = state.store.frame_verification_runs(id).await?;
    let holdouts = state.store.holdout_checks(id).await?;
    let page = FramePage {
        chrome: Chrome::from(&user),
        frame_id: id,
        offer: OfferView::of(&state, &frame.robot)?,
        cycles: ISO_CYCLES,
        reference: verifier.reference(&frame.robot).await?.describe(),
        runs: runs
            .iter()
            .map(|r| RunRow {
                id: r.id,
                kind: kind_label(r.kind),
                state: r.state.as_str(),
                date: r.created_at.date().to_string(),
            })
            .collect(),
        holdouts: holdouts
            .iter()
            .map(|h| HoldoutRow {
                marker: h.marker.clone(),
                user: format!("{}, {}, {}", mm(h.user_x), mm(h.user_y), mm(h.user_z)),
                error: mm(h.error_mm),
                date: h.checked_at.date().to_string(),
            })
            .collect(),
        simulated: verifier.robot(&frame.robot)?.backend.sim().is_some(),
        robot: frame.robot,
        station: frame.station,
        frame_name: frame.frame_name,
        version: frame.version,
    };
    Ok(Html(page.render()?).into_response())
}

#[derive(Deserialize)]
pub struct StartForm {
    csrf: String,
    #[serde(default = "frame_fixed")]
    mode: Mode,
    cycles: usize,
}

fn frame_fixed() -> Mode {
    Mode::FrameFixed
}

impl HasCsrf for StartForm {
    fn csrf(&self) -> &str {
        &self.csrf
    }
}

pub async fn start_frame_run(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    CsrfForm { user, form, .. }: CsrfForm<StartForm>,
) -> WebResult<Redirect> {
    let run = state
        .verifier
        .start_frame(user.id, id, form.mode, form.cycles)
        .await?;
    Ok(Redirect::to(&format!("/verifications/{run}")))
}

#[derive(Deserialize)]
pub struct HoldoutForm {
    csrf: String,
    marker: String,
    x: f64,
    y: f64,
    #[serde(default)]
    z: f64,
    /// "on" when the simulator is to guide the tip onto the marker first.
    guide: Option<String>,
}

impl HasCsrf for HoldoutForm {
    fn csrf(&self) -> &str {
        &self.csrf
    }
}

pub async fn holdout(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    CsrfForm { user, form, .. }: CsrfForm<HoldoutForm>,
) -> WebResult<Redirect> {
    let outcome = state
        .verifier
        .holdout(
            user.id,
            id,
            &form.marker,
            Vector3::new(form.x, form.y, form.z),
            form.guide.is_some(),
        )
        .await?;
    tracing::info!(frame_version = id, marker = %outcome.marker, error_mm = outcome.error_mm, "hold-out check");
    Ok(Redirect::to(&format!("/frames/{id}/verify#holdout")))
}

/// One row of the study's Tables 4/5: a pose, the reference's RP, this run's RP and AP.
struct PoseRow {
    name: String,
    reference_rp: Option<String>,
    rp: String,
    ap: String,
    n: usize,
}

struct Figures {
    rp_all: String,
    reference_rp_all: Option<String>,
    ratio: Option<String>,
    reference: Option<String>,
    level: Option<&'static str>,
    verdict: Option<String>,
    cycles: usize,
    date: String,
    rows: Vec<PoseRow>,
    svg: String,
}

#[derive(Template)]
#[template(path = "verification.html")]
struct RunPage {
    chrome: Chrome,
    id: i64,
    kind: &'static str,
    robot: String,
    frame_id: Option<i64>,
    state: &'static str,
    live: bool,
    cycle: usize,
    cycles: usize,
    time_left: String,
    taken: usize,
    total: usize,
    error: Option<String>,
    figures: Option<Figures>,
}

fn figures(state: &AppState, report: &RunReport) -> WebResult<Option<Figures>> {
    let Some(result) = &report.result else {
        return Ok(None);
    };
    let is_reference = report.run.kind == StoredRunKind::Reference;
    let mut series = Vec::new();
    if let Some(reference) = &report.reference_result {
        series.push(BoxSeries::of_run("reference", reference));
    }
    series.push(BoxSeries::of_run(
        if is_reference {
            "reference"
        } else {
            "this frame"
        },
        result,
    ));
    let plot = BoxPlot {
        title: format!("Repeatability per pose · run #{}", report.run.id),
        y_label: repeatability_axis(result.measurement).into(),
        poses: result.poses.iter().map(|p| p.name.clone()).collect(),
        series,
    };
    let svg = plot
        .svg()
        .map_err(|e| WebError::internal(format!("box plot: {e}")))?;
    let verdict = report.verdict(&state.settings.thresholds);
    Ok(Some(Figures {
        rp_all: mm(result.rp_all_mm),
        reference_rp_all: result.reference_rp_all_mm.map(mm),
        ratio: result.ratio_to_reference.map(|r| format!("{r:.2}")),
        reference: report.reference.as_ref().map(|r| r.describe()),
        level: verdict.as_ref().map(|v| v.level),
        verdict: verdict.map(|v| v.text),
        cycles: result.cycles,
        date: report
            .computed_at
            .map(|at| at.date().to_string())
            .unwrap_or_default(),
        rows: result
            .poses
            .iter()
            .enumerate()
            .map(|(i, p)| PoseRow {
                name: p.name.clone(),
                reference_rp: report.reference_rp_mm(i).map(mm),
                rp: mm(p.repeatability.rp_mm),
                ap: p.repeatability.ap_mm.map_or("—".into(), mm),
                n: p.repeatability.n,
            })
            .collect(),
        svg,
    }))
}

pub async fn run_page(
    State(state): State<AppState>,
    user: CurrentUser,
    Path(id): Path<i64>,
) -> WebResult<Response> {
    let RunView {
        report,
        live,
        error,
    } = state.verifier.view(id).await?;
    let progress = live.as_ref().and_then(|l| l.progress.clone());
    let page = RunPage {
        chrome: Chrome::from(&user),
        id,
        kind: kind_label(report.run.kind),
        robot: report.run.robot.clone(),
        frame_id: report.run.frame_version_id,
        state: report.run.state.as_str(),
        live: live.is_some(),
        cycle: progress.as_ref().map_or(1, |p| p.cycle),
        cycles: report.run.spec.cycles,
        time_left: progress
            .as_ref()
            .and_then(|p| p.time_left_s)
            .map_or("—".into(), duration),
        taken: report.samples_taken,
        total: report.samples_total,
        error,
        figures: figures(&state, &report)?,
    };
    Ok(Html(page.render()?).into_response())
}

/// Pause, resume, cancel or discard: each a CSRF-protected form post.
pub async fn control(
    State(state): State<AppState>,
    Path((id, action)): Path<(i64, String)>,
    CsrfForm { user, .. }: CsrfForm<ActionForm>,
) -> WebResult<Redirect> {
    let verifier = &state.verifier;
    match action.as_str() {
        "pause" => verifier.pause(user.id, id).await?,
        "resume" => verifier.resume(user.id, id).await?,
        "cancel" => verifier.cancel(user.id, id).await?,
        "discard" => verifier.discard(user.id, id).await?,
        other => {
            return Err(WebError::not_found(format!(
                "a run cannot be told to {other:?}; it can be paused, resumed, cancelled or \
                 discarded"
            )));
        }
    }
    Ok(Redirect::to(&format!("/verifications/{id}")))
}

/// The run's progress as server-sent events `progress`; the stream ends with the task or
/// when the server stops. A run
/// without a task sends one event saying so.
pub async fn live_events(
    State(state): State<AppState>,
    _user: CurrentUser,
    Path(id): Path<i64>,
) -> WebResult<Sse<impl Stream<Item = Result<Event, Infallible>>>> {
    state.verifier.run(id).await?;
    // Without a task, a closed channel holding "finished": one event, then the stream ends.
    let rx = state.verifier.live(id).unwrap_or_else(|| {
        watch::channel(Live {
            finished: true,
            ..Live::default()
        })
        .1
    });
    let updates = WatchStream::new(rx);
    let stream = updates.throttle(LIVE_INTERVAL).map(|live| {
        Ok(Event::default()
            .event("progress")
            .json_data(&live)
            .unwrap_or_else(|_| Event::default().comment("unserialisable progress")))
    });
    Ok(Sse::new(state.shutdown.ends(stream)).keep_alive(KeepAlive::default()))
}

#[derive(Template)]
#[template(path = "reference.html")]
struct ReferencePage {
    chrome: Chrome,
    robot: String,
    offer: OfferView,
    cycles: usize,
    reference: String,
    latest: Option<(i64, String, String)>,
    no_frame: Option<String>,
}

pub async fn reference_page(
    State(state): State<AppState>,
    user: CurrentUser,
    Path(name): Path<String>,
) -> WebResult<Response> {
    let verifier = &state.verifier;
    let offer = OfferView::of(&state, &name)?;
    let latest = state
        .store
        .latest_reference_run(&name)
        .await?
        .map(|(run, result)| {
            (
                run.id,
                mm(result.rp_all_mm),
                result.computed_at.date().to_string(),
            )
        });
    let no_frame = match verifier.newest_frame(&name).await? {
        Some(_) => None,
        None => Some(VerificationError::NoFrame(name.clone()).to_string()),
    };
    let page = ReferencePage {
        chrome: Chrome::from(&user),
        offer,
        cycles: ISO_CYCLES,
        reference: verifier.reference(&name).await?.describe(),
        latest,
        no_frame,
        robot: name,
    };
    Ok(Html(page.render()?).into_response())
}

#[derive(Deserialize)]
pub struct ReferenceForm {
    csrf: String,
    cycles: usize,
}

impl HasCsrf for ReferenceForm {
    fn csrf(&self) -> &str {
        &self.csrf
    }
}

pub async fn start_reference_run(
    State(state): State<AppState>,
    Path(name): Path<String>,
    CsrfForm { user, form, .. }: CsrfForm<ReferenceForm>,
) -> WebResult<Redirect> {
    let run = state
        .verifier
        .start_reference(user.id, &name, form.cycles)
        .await?;
    Ok(Redirect::to(&format!("/verifications/{run}")))
}
