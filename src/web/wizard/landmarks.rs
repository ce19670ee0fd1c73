//! The capture screen of a landmark session: one landmark at a time, where it lies on the
//! table (mm, on the drawing), one big Capture button for the wrist camera, and what the
//! camera saw of each landmark (its id, distance and view angle). From the first capture on,
//! a robot that can move brings the camera above the next landmark by itself.

use askama::Template;
use axum::extract::{Path, Query, State};
use axum::response::{Html, IntoResponse, Redirect, Response};
use serde::Deserialize;

use super::super::drawing::{Drawing, MarkerLook};
use super::super::pages::{Chrome, StepMark, mm, step_marks};
use super::capture::{compute, urlencode};
use super::{MarkerForm, at_step, chrome, edit_by, refused_change, sentence};
use crate::gateway::{AppState, CsrfForm, CurrentUser, HasCsrf, WebResult};
use crate::session::{CAMERA_HEIGHT_MM, FarCapture, Seen, SessionError, SessionState, Step};

/// One landmark of the list.
struct LandmarkRow {
    name: String,
    user: String,
    /// What the camera saw, once captured.
    seen: Option<SeenText>,
    current: bool,
}

/// What the camera saw of a landmark, in words and numbers with their units.
struct SeenText {
    id: String,
    distance: String,
    view_angle: String,
    position: String,
}

impl SeenText {
    fn new(seen: &Seen, position_mm: [f64; 3]) -> Self {
        let [x, y, z] = position_mm;
        Self {
            id: seen.seen_id.clone().unwrap_or_else(|| "not read".into()),
            distance: seen
                .distance_mm
                .map_or("—".into(), |d| format!("{d:.0} mm")),
            view_angle: seen
                .view_angle_deg
                .map_or("—".into(), |a| format!("{a:.1}°")),
            position: format!("{}, {}, {}", mm(x), mm(y), mm(z)),
        }
    }
}

struct CurrentLandmark {
    name: String,
    user: String,
    recapture: bool,
    /// The next landmark to capture (not a redo chosen from the list): the robot can bring
    /// the camera above it.
    next: bool,
}

#[derive(Template)]
#[template(path = "landmark_capture.html")]
struct LandmarkPage {
    chrome: Chrome,
    steps: Vec<StepMark>,
    session_id: i64,
    robot: String,
    frame_name: String,
    drawing: Drawing,
    rows: Vec<LandmarkRow>,
    current: Option<CurrentLandmark>,
    /// What the camera saw in the latest capture, and of which landmark.
    last: Option<(String, SeenText)>,
    captured: usize,
    total: usize,
    /// The robot brings the camera above the next landmark by itself: it can move, and a
    /// captured landmark or the frame's previous version places it.
    robot_places: bool,
    simulated: bool,
    camera_height: String,
    error: Option<String>,
    revision: i64,
}

#[derive(Deserialize)]
pub struct LandmarkQuery {
    marker: Option<String>,
    /// The revision of a refused stale screen (see [`super::ChangedQuery`]).
    changed: Option<i64>,
}

fn build(
    chrome: Chrome,
    state: &AppState,
    s: &SessionState,
    chosen: Option<&str>,
    error: Option<String>,
) -> WebResult<LandmarkPage> {
    let session = &s.session;
    let next = s.next_marker().map(|m| m.name.clone());
    let current_name = match chosen {
        Some(name) => Some(s.marker(name)?.name.clone()),
        None => next.clone(),
    };
    let seen = s.seen();
    let seen_of = |name: &str| {
        let capture = s.capture_of(name)?;
        let seen = seen.iter().find(|l| l.marker == name)?;
        Some(SeenText::new(seen, capture.robot_mm))
    };
    let drawing = Drawing::new(
        &session.markers,
        |m| {
            if Some(&m.name) == current_name.as_ref() {
                MarkerLook::Current
            } else if s.capture_of(&m.name).is_some() {
                MarkerLook::Captured
            } else {
                MarkerLook::Todo
            }
        },
        |_| None,
    );
    let rows = session
        .markers
        .iter()
        .map(|m| LandmarkRow {
            name: m.name.clone(),
            user: format!("{}, {}", mm(m.x), mm(m.y)),
            seen: seen_of(&m.name),
            current: Some(&m.name) == current_name.as_ref(),
        })
        .collect();
    let current = current_name
        .as_deref()
        .map(|name| -> WebResult<CurrentLandmark> {
            let marker = s.marker(name)?;
            Ok(CurrentLandmark {
                name: name.to_owned(),
                user: format!("X {} · Y {} mm", mm(marker.x), mm(marker.y)),
                recapture: s.capture_of(name).is_some(),
                next: next.as_deref() == Some(name),
            })
        })
        .transpose()?;
    let last = s
        .captures
        .iter()
        .max_by_key(|c| c.id)
        .and_then(|c| Some((c.marker.clone(), seen_of(&c.marker)?)));
    let robot = state.sessions().robot(&session.robot)?;
    let capabilities = robot.backend.capabilities();
    Ok(LandmarkPage {
        chrome,
        steps: step_marks(Step::Capture),
        session_id: session.id,
        robot: session.robot.clone(),
        frame_name: session.frame_name.clone(),
        drawing,
        rows,
        current,
        last,
        captured: s.captures.len(),
        total: session.markers.len(),
        robot_places: capabilities.can_move
            && (!s.captures.is_empty() || !s.analysis.predictions.is_empty()),
        simulated: capabilities.simulated && robot.backend.sim().is_some(),
        camera_height: format!("{CAMERA_HEIGHT_MM:.0}"),
        error,
        revision: session.revision,
    })
}

/// Where a landmark session's capture screen is, on `marker` when given.
pub(super) fn screen(id: i64, marker: Option<&str>) -> Redirect {
    match marker {
        Some(m) => Redirect::to(&format!("/wizard/{id}/landmarks?marker={}", urlencode(m))),
        None => Redirect::to(&format!("/wizard/{id}/landmarks")),
    }
}

pub async fn page(
    State(state): State<AppState>,
    user: CurrentUser,
    Path(id): Path<i64>,
    Query(query): Query<LandmarkQuery>,
) -> WebResult<Response> {
    if let Err(redirect) = at_step(&state, id, Step::Capture).await? {
        return Ok(redirect.into_response());
    }
    let s = state.sessions().state(id).await?;
    if s.session.method.landmark().is_none() {
        return Ok(Redirect::to(&format!("/wizard/{id}/capture")).into_response());
    }
    let chrome = chrome(&state, &user, id, query.changed).await?;
    let page = build(chrome, &state, &s, query.marker.as_deref(), None)?;
    Ok(Html(page.render()?).into_response())
}

/// The screen again with why an action was refused (or the current screen, for a stale one).
async fn refused(
    state: &AppState,
    user: &CurrentUser,
    id: i64,
    (seen, marker): (Option<i64>, Option<&str>),
    error: SessionError,
) -> WebResult<Response> {
    let error = match refused_change(state, id, seen, error).await {
        Err(error) => error,
        redirect => return redirect,
    };
    let s = state.sessions().state(id).await?;
    if s.session.status != crate::session::SessionStatus::Open || s.session.step != Step::Capture {
        return Err(error);
    }
    let known = marker.filter(|m| s.marker(m).is_ok());
    let reason = Some(sentence(&error.reason()));
    let page = build(Chrome::from(user), state, &s, known, reason)?;
    Ok((error.status(), Html(page.render()?)).into_response())
}

#[derive(Deserialize)]
pub struct LandmarkForm {
    csrf: String,
    marker: String,
    revision: Option<i64>,
}

impl HasCsrf for LandmarkForm {
    fn csrf(&self) -> &str {
        &self.csrf
    }
}

/// Capture: the camera's detection of the landmark; the last one computes the frame, any
/// other sends the camera on to the next landmark where the robot can move.
pub async fn capture(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    CsrfForm { user, form, .. }: CsrfForm<LandmarkForm>,
) -> WebResult<Response> {
    let sessions = state.sessions();
    let edit = edit_by(&user, form.revision);
    let at = (form.revision, Some(form.marker.as_str()));
    match sessions
        .capture_landmark(edit, id, &form.marker, FarCapture::Confirmed)
        .await
    {
        Ok(s) if s.next_marker().is_none() => {
            compute(&state, &user, id, Some(s.session.revision)).await
        }
        Ok(_) => match sessions.approach_next_landmark(id).await {
            Ok(_) => Ok(screen(id, None).into_response()),
            Err(e) => refused(&state, &user, id, (None, None), e).await,
        },
        Err(e) => refused(&state, &user, id, at, e).await,
    }
}

/// "Move the camera above" the next landmark, by the robot itself.
pub async fn approach(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    CsrfForm { user, form, .. }: CsrfForm<MarkerForm>,
) -> WebResult<Response> {
    match state.sessions().approach_next_landmark(id).await {
        Ok(_) => Ok(screen(id, Some(&form.marker)).into_response()),
        Err(e) => refused(&state, &user, id, (form.revision, Some(&form.marker)), e).await,
    }
}

/// Simulator only: stands in for guiding the camera above the landmark by hand.
pub async fn guide(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    CsrfForm { user, form, .. }: CsrfForm<MarkerForm>,
) -> WebResult<Response> {
    match state.sessions().guide_camera_to(id, &form.marker).await {
        Ok(()) => Ok(screen(id, Some(&form.marker)).into_response()),
        Err(e) => refused(&state, &user, id, (form.revision, Some(&form.marker)), e).await,
    }
}
