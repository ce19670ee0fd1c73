//! The wizard's screens, one per step. Every screen is reachable by its URL at any time: a
//! request for a step the session is not at redirects to the one it is at, so a reload, a
//! second tablet or a restart always lands on the right screen.

pub mod capture;
mod key_figures;
pub mod placement;
pub mod result;
pub mod start;

use axum::extract::{Path, State};
use axum::response::Redirect;
use serde::Deserialize;

use crate::gateway::{AppState, WebResult};
use crate::gateway::{CurrentUser, HasCsrf};
use crate::session::{SessionStatus, Step};
use crate::store::CalibSession;

/// Where a session's current screen is.
pub fn location(session: &CalibSession) -> String {
    let id = session.id;
    if session.status != SessionStatus::Open {
        return format!("/wizard/{id}/done");
    }
    match session.step {
        Step::Start | Step::Placement => format!("/wizard/{id}/placement"),
        Step::Capture => format!("/wizard/{id}/capture"),
        Step::Result => format!("/wizard/{id}/result"),
    }
}

/// Resume: go to wherever the session stands.
pub async fn resume(
    State(state): State<AppState>,
    _user: CurrentUser,
    Path(id): Path<i64>,
) -> WebResult<Redirect> {
    let session = state.sessions().session(id).await?;
    Ok(Redirect::to(&location(&session)))
}

/// The session, or a redirect to its screen when it is not at `step` (or is closed).
async fn at_step(
    state: &AppState,
    id: i64,
    step: Step,
) -> WebResult<Result<CalibSession, Redirect>> {
    let session = state.sessions().session(id).await?;
    if session.status == SessionStatus::Open && session.step == step {
        Ok(Ok(session))
    } else {
        Ok(Err(Redirect::to(&location(&session))))
    }
}

/// A form whose only content is the CSRF token.
#[derive(Deserialize)]
pub struct ActionForm {
    pub csrf: String,
}

impl HasCsrf for ActionForm {
    fn csrf(&self) -> &str {
        &self.csrf
    }
}

/// A form that names a marker.
#[derive(Deserialize)]
pub struct MarkerForm {
    pub csrf: String,
    pub marker: String,
}

impl HasCsrf for MarkerForm {
    fn csrf(&self) -> &str {
        &self.csrf
    }
}
