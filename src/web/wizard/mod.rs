//! The wizard's screens, one per step. Every screen is reachable by its URL at any time: a
//! request for a step the session is not at redirects to the one it is at, so a reload, a
//! second tablet or a restart always lands on the right screen.

pub mod add_marker;
mod advice_note;
pub mod capture;
mod heat_map;
mod key_figures;
pub mod landmarks;
pub mod placement;
pub mod result;
pub mod start;

use axum::extract::{Path, State};
use axum::response::{IntoResponse, Redirect, Response};
use serde::Deserialize;

use super::pages::Chrome;
use crate::gateway::{AppState, WebError, WebResult};
use crate::gateway::{CurrentUser, HasCsrf};
use crate::session::{Edit, SessionError, SessionStatus, Step};
use crate::store::{CalibSession, StoreError};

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

/// `?changed=N` on a wizard screen: a change from a screen that showed revision N was refused,
/// and this screen says what changed since.
#[derive(Deserialize)]
pub struct ChangedQuery {
    changed: Option<i64>,
}

/// The page chrome, with the stale-screen notice when the screen was reached after a refusal.
async fn chrome(
    state: &AppState,
    user: &CurrentUser,
    id: i64,
    changed: Option<i64>,
) -> WebResult<Chrome> {
    let mut chrome = Chrome::from(user);
    if let Some(seen) = changed {
        chrome.notice = state
            .sessions()
            .stale_screen(id, seen)
            .await?
            .map(|refusal| sentence(&refusal.to_string()));
    }
    Ok(chrome)
}

/// A domain message (lower case, no final stop, as errors are written) as a sentence on screen.
fn sentence(text: &str) -> String {
    let mut chars = text.chars();
    let mut sentence: String = chars
        .next()
        .map(|first| first.to_uppercase().chain(chars).collect())
        .unwrap_or_default();
    if !sentence.ends_with(['.', '!', '?']) {
        sentence.push('.');
    }
    sentence
}

/// The answer to a refused change. One from a stale screen (a second tablet, browser Back)
/// goes to the session's screen as it is now, which says what changed; any other refusal is
/// the error page.
async fn refused_change(
    state: &AppState,
    id: i64,
    seen: Option<i64>,
    error: SessionError,
) -> WebResult<Response> {
    let stale = matches!(
        error,
        SessionError::StaleScreen { .. } | SessionError::Store(StoreError::Stale { .. })
    );
    match seen {
        Some(seen) if stale => {
            let session = state.sessions().session(id).await?;
            let at = location(&session);
            Ok(Redirect::to(&format!("{at}?changed={seen}")).into_response())
        }
        _ => Err(WebError::from(error)),
    }
}

/// A change by the signed-in user from a screen that showed revision `seen`.
fn edit_by(user: &CurrentUser, seen: Option<i64>) -> Edit {
    Edit {
        by: user.id,
        role: user.role,
        seen,
    }
}

/// A form whose only content is the CSRF token and the revision its screen showed.
#[derive(Deserialize)]
pub struct ActionForm {
    pub csrf: String,
    pub revision: Option<i64>,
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
    pub revision: Option<i64>,
}

impl HasCsrf for MarkerForm {
    fn csrf(&self) -> &str {
        &self.csrf
    }
}
