use askama::Template;
use axum::extract::{Path, Query, State};
use axum::response::{Html, IntoResponse, Response};

use super::super::drawing::{Drawing, MarkerLook};
use super::super::pages::{Chrome, StepMark, mm, step_marks};
use super::heat_map;
use super::{ActionForm, ChangedQuery, at_step, chrome, edit_by, refused_change};
use crate::gateway::{AppState, WebResult};
use crate::gateway::{CsrfForm, CurrentUser};
use crate::session::{SessionError, Step, TargetAdvice};
use crate::store::CalibSession;

#[derive(Template)]
#[template(path = "placement.html")]
struct PlacementPage {
    chrome: Chrome,
    steps: Vec<StepMark>,
    session: CalibSession,
    drawing: Drawing,
    /// What these markers are expected to give on this robot (none when the forecast cannot
    /// judge them).
    expected: Option<Expected>,
    revision: i64,
}

struct Expected {
    /// RP_all at the markers, mm, and its ratio to the robot's repeatability, as text.
    rp_all: String,
    ratio: String,
    /// The heat map.
    svg: String,
    /// Whether this layout reaches the station's target and which layouts do.
    target: Option<TargetAdvice>,
}

pub async fn page(
    State(state): State<AppState>,
    user: CurrentUser,
    Path(id): Path<i64>,
    Query(query): Query<ChangedQuery>,
) -> WebResult<Response> {
    let session = match at_step(&state, id, Step::Placement).await? {
        Ok(session) => session,
        Err(redirect) => return Ok(redirect.into_response()),
    };
    let sessions = state.sessions();
    let expected = match sessions.session_forecast(&session).await {
        Ok(f) => Some(Expected {
            rp_all: mm(f.rp_all_mm),
            ratio: format!("{:.1}", f.ratio_to_reference),
            svg: heat_map::svg(&f, &session.markers, f.map.min_rp_mm..f.map.max_rp_mm)?,
            target: sessions.target_advice(&session, &f).await?,
        }),
        // Markers the forecast cannot judge (no spread) simply have no map here.
        Err(SessionError::Calib(_)) => None,
        Err(other) => return Err(other.into()),
    };
    let page = PlacementPage {
        expected,
        chrome: chrome(&state, &user, id, query.changed).await?,
        steps: step_marks(Step::Placement),
        drawing: Drawing::new(&session.markers, |_| MarkerLook::Todo, |_| None),
        revision: session.revision,
        session,
    };
    Ok(Html(page.render()?).into_response())
}

pub async fn confirm(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    CsrfForm { user, form, .. }: CsrfForm<ActionForm>,
) -> WebResult<Response> {
    placed(&state, &user, id, form.revision).await
}

/// The markers are placed (confirmed on a screen at revision `seen`): on to the first capture.
pub(super) async fn placed(
    state: &AppState,
    user: &CurrentUser,
    id: i64,
    seen: Option<i64>,
) -> WebResult<Response> {
    match state
        .sessions()
        .confirm_placement(edit_by(user, seen), id)
        .await
    {
        Ok(()) => super::capture::approach_next(state, user, id).await,
        Err(e) => refused_change(state, id, seen, e).await,
    }
}
