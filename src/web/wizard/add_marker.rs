//! "Add a marker" on the capture screen: the advice's place, prefilled and editable (the
//! operator puts the marker near it and types where it really is), then the capture screen on
//! the new marker.

use axum::extract::{Path, State};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;

use super::capture::{back_to, parse_mm, refused, refused_session};
use super::edit_by;
use crate::gateway::{AppState, CsrfForm, HasCsrf, WebResult};
use crate::session::Touch;

#[derive(Deserialize)]
pub struct AddMarkerForm {
    csrf: String,
    revision: Option<i64>,
    /// Where the marker is on the table, user frame, mm, as typed.
    x: String,
    y: String,
}

impl HasCsrf for AddMarkerForm {
    fn csrf(&self) -> &str {
        &self.csrf
    }
}

pub async fn add(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    CsrfForm { user, form, .. }: CsrfForm<AddMarkerForm>,
) -> WebResult<Response> {
    let at = match (parse_mm("X", &form.x), parse_mm("Y", &form.y)) {
        (Ok(x), Ok(y)) => (x, y),
        (Err(e), _) | (_, Err(e)) => {
            let typed = Default::default();
            return refused(&state, &user, id, None, e, typed, (false, false)).await;
        }
    };
    let edit = edit_by(&user, form.revision);
    match state.sessions().add_marker(edit, id, at).await {
        Ok(marker) => Ok(back_to(id, Some(&marker.name)).into_response()),
        Err(e) => {
            let typed = (Default::default(), Touch::Replace);
            refused_session(&state, &user, id, (form.revision, None), e, typed).await
        }
    }
}
