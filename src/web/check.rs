//! "Check frame": the operator picks a frame (from the home screen or the frame page), touches
//! one marker and reads pass or fail with the deviation in the user axes. A failed check offers
//! re-teaching at once: a new session of the same robot, station, frame name and layout.

use askama::Template;
use axum::Router;
use axum::extract::{Path, Query, State};
use axum::response::{Html, Redirect};
use axum::routing::{get, post};
use serde::Deserialize;

use super::pages::{Chrome, mm};
use crate::contract::CheckView;
use crate::gateway::{AppState, CsrfForm, CurrentUser, HasCsrf, WebError, WebResult};
use crate::kinds::Timestamp;
use crate::layouts::Marker;
use crate::session::CheckRequest;
use crate::store::FrameFilter;

pub fn pages() -> Router<AppState> {
    Router::new()
        .route("/checks/new", get(pick_frame))
        .route("/checks/{id}", get(result))
        .route("/frames/{id}/check", get(check_screen).post(check))
        .route("/frames/{id}/check/guide", post(guide))
}

/// One active frame to pick.
struct FrameChoice {
    id: i64,
    label: String,
}

#[derive(Template)]
#[template(path = "check_pick.html")]
struct PickPage {
    chrome: Chrome,
    frames: Vec<FrameChoice>,
}

/// The active frames, one button each.
async fn pick_frame(State(state): State<AppState>, user: CurrentUser) -> WebResult<Html<String>> {
    let frames = state
        .store
        .active_frames(&FrameFilter::default())
        .await?
        .into_iter()
        .map(|f| FrameChoice {
            id: f.id,
            label: format!(
                "{} · {} · {} · v{}",
                f.frame_name, f.robot, f.station, f.version
            ),
        })
        .collect();
    Ok(Html(
        PickPage {
            chrome: Chrome::from(&user),
            frames,
        }
        .render()?,
    ))
}

#[derive(Template)]
#[template(path = "check.html")]
struct CheckPage {
    chrome: Chrome,
    frame_id: i64,
    title: String,
    markers: Vec<Marker>,
    tolerance: String,
    tolerance_source: String,
    simulated: bool,
    /// The marker the simulator guided the tip onto.
    guided: Option<String>,
    /// When this screen was first opened (kept across the guide), for the check's duration.
    opened_at: String,
}

#[derive(Deserialize)]
struct CheckQuery {
    guided: Option<String>,
    opened_at: Option<String>,
}

async fn check_screen(
    State(state): State<AppState>,
    user: CurrentUser,
    Path(id): Path<i64>,
    Query(q): Query<CheckQuery>,
) -> WebResult<Html<String>> {
    let subject = state.sessions().check_subject(id).await?;
    let f = &subject.frame;
    let opened_at = q
        .opened_at
        .filter(|t| t.parse::<Timestamp>().is_ok())
        .unwrap_or_else(|| Timestamp::now().to_string());
    let page = CheckPage {
        chrome: Chrome::from(&user),
        frame_id: id,
        title: format!(
            "{} · version {} · {} · {}",
            f.frame_name, f.version, f.robot, f.station
        ),
        tolerance: mm(subject.tolerance_mm),
        tolerance_source: subject.tolerance_source,
        simulated: subject.simulated,
        guided: q.guided,
        markers: subject.markers,
        opened_at,
    };
    Ok(Html(page.render()?))
}

#[derive(Deserialize)]
struct CheckForm {
    csrf: String,
    marker: String,
    #[serde(default)]
    opened_at: String,
}

impl HasCsrf for CheckForm {
    fn csrf(&self) -> &str {
        &self.csrf
    }
}

/// Simulator only: the tip onto the marker, then back to the check screen.
async fn guide(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    CsrfForm { form, .. }: CsrfForm<CheckForm>,
) -> WebResult<Redirect> {
    state.sessions().guide_for_check(id, &form.marker).await?;
    let query = serde_urlencoded::to_string([
        ("guided", form.marker.as_str()),
        ("opened_at", form.opened_at.as_str()),
    ])
    .map_err(|e| WebError::bad_request(e.to_string()))?;
    Ok(Redirect::to(&format!("/frames/{id}/check?{query}")))
}

async fn check(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    CsrfForm { user, form, .. }: CsrfForm<CheckForm>,
) -> WebResult<Redirect> {
    let check = state
        .sessions()
        .check_frame(
            user.id,
            id,
            CheckRequest {
                marker: &form.marker,
                robot_mm: None,
                opened_at: form.opened_at.parse().ok(),
            },
        )
        .await?;
    Ok(Redirect::to(&format!("/checks/{}", check.id)))
}

#[derive(Template)]
#[template(path = "check_result.html")]
struct ResultPage {
    chrome: Chrome,
    check: CheckView,
    deviation: String,
    /// dx, dy, dz in the user axes, mm, with the direction in words.
    axes: Vec<(&'static str, String)>,
    tolerance: String,
    duration: Option<String>,
    /// The layout of the frame's session, for "Re-teach now".
    layout: Option<String>,
    /// The check touched one of that layout's markers: the re-teach skips placement.
    markers_in_place: bool,
}

async fn result(
    State(state): State<AppState>,
    user: CurrentUser,
    Path(id): Path<i64>,
) -> WebResult<Html<String>> {
    let stored = state
        .store
        .frame_check(id)
        .await?
        .ok_or_else(|| WebError::not_found(format!("check {id} does not exist")))?;
    let subject = state
        .sessions()
        .check_subject(stored.frame_version_id)
        .await?;
    let check = CheckView::from(&stored);
    let [dx, dy, dz] = check.deviation_user_mm;
    let page = ResultPage {
        chrome: Chrome::from(&user),
        deviation: mm(check.deviation_mm),
        axes: vec![("dx", signed(dx)), ("dy", signed(dy)), ("dz", signed(dz))],
        tolerance: mm(check.tolerance_mm),
        duration: check.duration_s.map(super::pages::duration),
        markers_in_place: subject.touched_layout_marker(&check.marker),
        layout: subject.layout_name,
        check,
    };
    Ok(Html(page.render()?))
}

/// mm with two decimals and a sign, so the direction reads at a glance.
fn signed(value: f64) -> String {
    format!("{value:+.2}")
}
