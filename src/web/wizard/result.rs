//! The result screen (the frame, its quality, the verdict, the move against the active frame,
//! the time per step), accept or discard, and the closing screen.

use askama::Template;
use axum::extract::{Path, Query, State};
use axum::response::{Html, IntoResponse, Redirect, Response};
use serde::Deserialize;

use super::super::drawing::{Drawing, MarkerLook};
use super::super::pages::{Chrome, StepMark, duration, mm, step_marks};
use super::key_figures::{KeyFigure, key_figures};
use super::{ActionForm, ChangedQuery, MarkerForm, at_step, chrome, edit_by, refused_change};
use crate::calib::{Evidence, Formats, Vendor};
use crate::config::Brand;
use crate::gateway::{AppState, WebResult};
use crate::gateway::{CsrfForm, CurrentUser, HasCsrf};
use crate::kinds::Role;
use crate::session::{Acceptor, Level, SessionStatus, Step};

struct PointRow {
    name: String,
    residual: String,
    loo: String,
    /// A landmark's orientation residual, degrees.
    tilt: String,
}

struct VendorView {
    name: &'static str,
    fields: Vec<(&'static str, String)>,
}

#[derive(Template)]
#[template(path = "result.html")]
struct ResultPage {
    chrome: Chrome,
    steps: Vec<StepMark>,
    session_id: i64,
    robot: String,
    station: String,
    frame_name: String,
    method: &'static str,
    level: &'static str,
    /// "Do not use": Accept is not offered to an operator.
    red: bool,
    /// A supervisor may accept a red result, with a written reason.
    may_overrule: bool,
    headline: String,
    explanation: String,
    key_figures: Vec<KeyFigure>,
    matrix: Vec<Vec<String>>,
    vendor: VendorView,
    drawing: Drawing,
    points: Vec<PointRow>,
    /// The per-point column's heading, by [`Evidence`]: residuals judge only a fitted frame.
    residual_heading: &'static str,
    /// More points than the method needs: RMS, max and leave-one-out judge the fit.
    fitted: bool,
    /// A landmark frame: each landmark's orientation residual is shown too.
    tilted: bool,
    /// The frame's summary figure in the words every screen uses.
    summary: String,
    max: String,
    flatness: String,
    reference_rp: String,
    reference_source: String,
    outlier: Option<String>,
    notes: Vec<String>,
    /// Against the active frame: its version, moved (mm), turned (°), moved or bumped.
    moved: Option<(i64, String, String, bool)>,
    /// The drift thresholds "moved or bumped" is judged by, e.g. "0.50 mm or 0.100°".
    drift_limits: String,
    times: Vec<(&'static str, String)>,
    total_time: String,
    revision: i64,
}

/// The vendor format of the robot's brand; generic robots get the ROS transform.
fn vendor_for(brand: Brand) -> Vendor {
    match brand {
        Brand::Ur => Vendor::Ur,
        Brand::Abb => Vendor::Abb,
        Brand::Kuka => Vendor::Kuka,
        Brand::Fanuc => Vendor::Fanuc,
        Brand::Generic => Vendor::Ros,
    }
}

pub async fn page(
    State(state): State<AppState>,
    user: CurrentUser,
    Path(id): Path<i64>,
    Query(query): Query<ChangedQuery>,
) -> WebResult<Response> {
    if let Err(redirect) = at_step(&state, id, Step::Result).await? {
        return Ok(redirect.into_response());
    }
    let sessions = state.sessions();
    let result = sessions.result(id).await?;
    let session = &result.state.session;
    let quality = &result.solution.quality;
    let residual_of = |name: &str| {
        session
            .markers
            .iter()
            .position(|m| m.name == name)
            .and_then(|i| quality.residuals_mm.get(i).copied())
    };
    let loo_of = |i: usize| {
        quality
            .loo_mm
            .as_ref()
            .and_then(|loo| loo.get(i).copied().flatten())
    };
    let tilt_of = |i: usize| {
        quality
            .rotation_residuals_deg
            .as_ref()
            .and_then(|tilts| tilts.get(i).copied())
    };
    let outlier = quality.outlier.as_ref().map(|o| o.name.clone());
    let drawing = Drawing::new(
        &session.markers,
        |m| {
            if Some(&m.name) == outlier.as_ref() {
                MarkerLook::Suspect
            } else {
                MarkerLook::Captured
            }
        },
        |m| residual_of(&m.name),
    );
    let rows = result.solution.frame.rows();
    let brand = sessions.robot(&session.robot)?.settings.brand;
    let vendor = vendor_for(brand);
    let values = Formats::from_frame(&result.solution.frame).values(vendor);
    let points = quality.residuals_mm.len();
    let evidence = Evidence::of(result.solution.method, points);
    let page = ResultPage {
        chrome: chrome(&state, &user, id, query.changed).await?,
        revision: session.revision,
        steps: step_marks(Step::Result),
        session_id: id,
        robot: session.robot.clone(),
        station: session.station.clone(),
        frame_name: session.frame_name.clone(),
        method: result.solution.method.name(),
        level: result.verdict.level.as_str(),
        red: result.verdict.level == Level::Red,
        may_overrule: user.role >= Role::Supervisor,
        headline: result.verdict.headline.clone(),
        explanation: result.verdict.explanation.clone(),
        key_figures: key_figures(&result),
        matrix: rows
            .iter()
            .map(|row| row.iter().map(|v| format!("{v:.6}")).collect())
            .collect(),
        vendor: VendorView {
            name: vendor.name(),
            fields: vendor
                .fields()
                .iter()
                .zip(values)
                .map(|(field, value)| (*field, super::super::pages::vendor_value(field, value)))
                .collect(),
        },
        drawing,
        points: session
            .markers
            .iter()
            .enumerate()
            .map(|(i, m)| PointRow {
                name: m.name.clone(),
                residual: residual_of(&m.name).map_or("—".into(), mm),
                loo: loo_of(i).map_or("—".into(), mm),
                tilt: tilt_of(i).map_or("—".into(), |deg| format!("{deg:.2}")),
            })
            .collect(),
        tilted: quality.rotation_residuals_deg.is_some(),
        residual_heading: evidence.residual_heading(),
        fitted: evidence == Evidence::Fitted,
        summary: evidence.summary(points as i64, Some(quality.rms_mm)),
        max: mm(quality.max_mm),
        flatness: mm(quality.flatness_mm),
        reference_rp: mm(result.reference_rp_mm),
        reference_source: result.reference_source.clone(),
        outlier,
        notes: quality.notes.clone(),
        moved: result.previous.as_ref().map(|p| {
            (
                p.frame.version,
                mm(p.change.translation_mm),
                format!("{:.3}", p.change.rotation_deg),
                p.moved_or_bumped,
            )
        }),
        drift_limits: format!(
            "{} mm or {:.3}°",
            mm(state.settings.thresholds.drift_translation_mm),
            state.settings.thresholds.drift_rotation_deg
        ),
        times: result
            .times
            .steps
            .iter()
            .map(|s| (s.step.title(), duration(s.seconds)))
            .collect(),
        total_time: duration(result.times.total_seconds),
    };
    Ok(Html(page.render()?).into_response())
}

/// "Recapture Pn": back to the capture screen on that marker.
pub async fn recapture(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    CsrfForm { user, form, .. }: CsrfForm<MarkerForm>,
) -> WebResult<Response> {
    let sessions = state.sessions();
    let marker = sessions.state(id).await?.marker(&form.marker)?.name.clone();
    match sessions
        .back_to_capture(edit_by(&user, form.revision), id)
        .await
    {
        Ok(()) => Ok(Redirect::to(&format!(
            "/wizard/{id}/capture?marker={}",
            super::capture::urlencode(&marker)
        ))
        .into_response()),
        Err(e) => refused_change(&state, id, form.revision, e).await,
    }
}

/// The accept form: its reason is for a supervisor accepting a red result.
#[derive(Deserialize)]
pub struct AcceptForm {
    csrf: String,
    revision: Option<i64>,
    #[serde(default)]
    reason: String,
}

impl HasCsrf for AcceptForm {
    fn csrf(&self) -> &str {
        &self.csrf
    }
}

pub async fn accept(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    CsrfForm { user, form, .. }: CsrfForm<AcceptForm>,
) -> WebResult<Response> {
    let by = Acceptor {
        user_id: user.id,
        role: user.role,
        reason: Some(form.reason.as_str()).filter(|r| !r.trim().is_empty()),
        seen: form.revision,
    };
    match state.sessions().accept(by, id).await {
        Ok(_) => Ok(Redirect::to(&format!("/wizard/{id}/done")).into_response()),
        Err(e) => refused_change(&state, id, form.revision, e).await,
    }
}

#[derive(Template)]
#[template(path = "discard.html")]
struct DiscardPage {
    chrome: Chrome,
    session_id: i64,
    robot: String,
    station: String,
    frame_name: String,
    /// The revision of the screen Discard was tapped on: the discard is refused if the
    /// session changed since.
    revision: i64,
}

/// The screen a Discard link came from.
#[derive(Deserialize)]
pub struct DiscardQuery {
    revision: Option<i64>,
}

/// Discard asks first: it sits beside Accept, and a discarded session cannot be taken back.
pub async fn confirm_discard(
    State(state): State<AppState>,
    user: CurrentUser,
    Path(id): Path<i64>,
    Query(query): Query<DiscardQuery>,
) -> WebResult<Response> {
    let session = state.sessions().session(id).await?;
    if session.status != SessionStatus::Open {
        return Ok(Redirect::to(&format!("/wizard/{id}/done")).into_response());
    }
    let page = DiscardPage {
        chrome: Chrome::from(&user),
        revision: query.revision.unwrap_or(session.revision),
        session_id: id,
        robot: session.robot,
        station: session.station,
        frame_name: session.frame_name,
    };
    Ok(Html(page.render()?).into_response())
}

pub async fn discard(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    CsrfForm { user, form, .. }: CsrfForm<ActionForm>,
) -> WebResult<Response> {
    match state
        .sessions()
        .discard(edit_by(&user, form.revision), id)
        .await
    {
        Ok(()) => Ok(Redirect::to(&format!("/wizard/{id}/done")).into_response()),
        Err(e) => refused_change(&state, id, form.revision, e).await,
    }
}

#[derive(Template)]
#[template(path = "done.html")]
struct DonePage {
    chrome: Chrome,
    session_id: i64,
    accepted: bool,
    robot: String,
    station: String,
    frame_name: String,
    version: Option<i64>,
    frame_version_id: Option<i64>,
    /// The frame's newest completed verification: run id, RP_all and ratio as text.
    verification: Option<(i64, String, Option<String>)>,
    /// Why a supervisor accepted this version despite a red verdict.
    red_override_reason: Option<String>,
    /// The accepted result's figures; none for a discarded session.
    key_figures: Vec<KeyFigure>,
}

pub async fn done(
    State(state): State<AppState>,
    user: CurrentUser,
    Path(id): Path<i64>,
    Query(query): Query<ChangedQuery>,
) -> WebResult<Response> {
    let session = state.sessions().session(id).await?;
    if session.status == SessionStatus::Open {
        return Ok(Redirect::to(&super::location(&session)).into_response());
    }
    let frame = match session.frame_version_id {
        Some(frame_id) => state.store.frame_version(frame_id).await?,
        None => None,
    };
    let version = frame.as_ref().map(|f| f.version);
    let key_figures = if session.status == SessionStatus::Accepted {
        key_figures(&state.sessions().result(id).await?)
    } else {
        Vec::new()
    };
    let red_override_reason = frame.and_then(|f| f.red_override_reason);
    // verification_results is the one source of "RP_all (if verified)".
    let verification = match session.frame_version_id {
        Some(frame_id) => state
            .store
            .latest_frame_verification(frame_id)
            .await?
            .map(|v| {
                (
                    v.run_id,
                    mm(v.rp_all_mm),
                    v.ratio_to_reference.map(|r| format!("{r:.2}")),
                )
            }),
        None => None,
    };
    let page = DonePage {
        chrome: chrome(&state, &user, id, query.changed).await?,
        session_id: id,
        frame_version_id: session.frame_version_id,
        verification,
        accepted: session.status == SessionStatus::Accepted,
        robot: session.robot,
        station: session.station,
        frame_name: session.frame_name,
        version,
        red_override_reason,
        key_figures,
    };
    Ok(Html(page.render()?).into_response())
}
