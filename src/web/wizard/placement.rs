use askama::Template;
use axum::extract::{Path, State};
use axum::response::{Html, IntoResponse, Redirect, Response};

use super::super::drawing::{Drawing, MarkerLook};
use super::super::pages::{Chrome, StepMark, step_marks};
use super::{ActionForm, at_step};
use crate::gateway::{AppState, WebResult};
use crate::gateway::{CsrfForm, CurrentUser};
use crate::session::Step;
use crate::store::CalibSession;

#[derive(Template)]
#[template(path = "placement.html")]
struct PlacementPage {
    chrome: Chrome,
    steps: Vec<StepMark>,
    session: CalibSession,
    drawing: Drawing,
}

pub async fn page(
    State(state): State<AppState>,
    user: CurrentUser,
    Path(id): Path<i64>,
) -> WebResult<Response> {
    let session = match at_step(&state, id, Step::Placement).await? {
        Ok(session) => session,
        Err(redirect) => return Ok(redirect.into_response()),
    };
    let page = PlacementPage {
        chrome: Chrome::from(&user),
        steps: step_marks(Step::Placement),
        drawing: Drawing::new(&session.markers, |_| MarkerLook::Todo, |_| None),
        session,
    };
    Ok(Html(page.render()?).into_response())
}

pub async fn confirm(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    CsrfForm { .. }: CsrfForm<ActionForm>,
) -> WebResult<Redirect> {
    state.sessions().confirm_placement(id).await?;
    Ok(Redirect::to(&format!("/wizard/{id}/capture")))
}
