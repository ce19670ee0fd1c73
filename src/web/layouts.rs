//! Marker layouts: every operator sees them; supervisors define custom ones (names and user
//! coordinates in mm, optional marker heights). A layout is never edited in place: sessions
//! snapshot the markers they used, and a new layout gets a new name.

use askama::Template;
use axum::extract::State;
use axum::http::StatusCode;
use axum::response::{Html, IntoResponse, Redirect, Response};
use serde::Deserialize;

use super::pages::{Chrome, mm};
use crate::gateway::{AppState, WebError, WebResult};
use crate::gateway::{CsrfForm, CurrentUser, HasCsrf, Supervisor, require_role};
use crate::kinds::Role;
use crate::layouts::{self, Layout};

#[derive(Template)]
#[template(path = "layouts.html")]
struct LayoutsPage {
    chrome: Chrome,
    layouts: Vec<Layout>,
    can_define: bool,
    error: Option<String>,
    form: LayoutForm,
}

impl LayoutsPage {
    fn mm(&self, v: &f64) -> String {
        mm(*v)
    }
}

#[derive(Default, Deserialize)]
pub struct LayoutForm {
    #[serde(default)]
    csrf: String,
    #[serde(default)]
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    markers: String,
}

impl HasCsrf for LayoutForm {
    fn csrf(&self) -> &str {
        &self.csrf
    }
}

async fn render(
    state: &AppState,
    user: &CurrentUser,
    error: Option<String>,
    form: LayoutForm,
) -> WebResult<String> {
    Ok(LayoutsPage {
        chrome: Chrome::from(user),
        layouts: state.sessions().layouts().await?,
        can_define: require_role(&user.name, user.role, Role::Supervisor).is_ok(),
        error,
        form,
    }
    .render()?)
}

pub async fn page(State(state): State<AppState>, user: CurrentUser) -> WebResult<Html<String>> {
    Ok(Html(
        render(&state, &user, None, LayoutForm::default()).await?,
    ))
}

/// Defines a layout; a refused one comes back on the page with the reason and the typed text.
pub async fn create(
    State(state): State<AppState>,
    CsrfForm { user, form, .. }: CsrfForm<LayoutForm, Supervisor>,
) -> WebResult<Response> {
    let min_separation = crate::calib::Limits::default().min_separation_mm;
    let parsed =
        layouts::parse_custom(&form.name, &form.description, &form.markers, min_separation);
    let refused = match parsed {
        Ok(layout) => match state
            .store
            .create_layout(&layout.name, &layout.description, &layout.markers, user.id)
            .await
        {
            Ok(_) => return Ok(Redirect::to("/layouts").into_response()),
            Err(crate::store::StoreError::Conflict(why)) => (StatusCode::CONFLICT, why),
            Err(e) => return Err(WebError::from(e)),
        },
        Err(why) => (StatusCode::UNPROCESSABLE_ENTITY, why.to_string()),
    };
    let (status, why) = refused;
    let html = render(&state, &user, Some(why), form).await?;
    Ok((status, Html(html)).into_response())
}
