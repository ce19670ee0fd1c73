//! `/stations/{name}/target`: a station's required positioning accuracy over its work area,
//! mm, set by a supervisor (empty clears it); the wizard advises against it at placement and
//! from the fourth capture.

use askama::Template;
use axum::extract::{Path, State};
use axum::response::{Html, Redirect};
use serde::Deserialize;

use super::super::pages::{Chrome, mm, typed_number};
use crate::gateway::{AppState, CsrfForm, HasCsrf, SignedIn, Supervisor, WebError, WebResult};
use crate::session::{SessionError, TARGET_MAX_MM};

#[derive(Template)]
#[template(path = "station_target.html")]
struct StationTargetPage {
    chrome: Chrome,
    station: String,
    /// The target in force, mm, as typed into the field ("" when none).
    accuracy: String,
    /// Who set the target in force and when, in words.
    set: Option<String>,
    max_mm: f64,
}

pub async fn page(
    State(state): State<AppState>,
    SignedIn { user, .. }: SignedIn<Supervisor>,
    Path(station): Path<String>,
) -> WebResult<Html<String>> {
    let now = state.sessions().station_target(&station).await?;
    let page = StationTargetPage {
        chrome: Chrome::from(&user),
        accuracy: now
            .as_ref()
            .and_then(|t| t.accuracy_mm)
            .map_or(String::new(), mm),
        set: now.map(|t| {
            let what = t
                .accuracy_mm
                .map_or("cleared".to_owned(), |a| format!("{} mm", mm(a)));
            format!("{what} by {} at {}", t.set_by_name, t.set_at)
        }),
        max_mm: TARGET_MAX_MM,
        station,
    };
    Ok(Html(page.render()?))
}

#[derive(Deserialize)]
pub struct TargetForm {
    csrf: String,
    #[serde(default)]
    accuracy: String,
}

impl HasCsrf for TargetForm {
    fn csrf(&self) -> &str {
        &self.csrf
    }
}

pub async fn save(
    State(state): State<AppState>,
    Path(station): Path<String>,
    CsrfForm { user, form, .. }: CsrfForm<TargetForm, Supervisor>,
) -> WebResult<Redirect> {
    let accuracy_mm = typed_number(&form.accuracy).map_err(|_| {
        WebError::from(SessionError::BadTarget(format!(
            "the accuracy must be a number of mm, not {:?}",
            form.accuracy.trim()
        )))
    })?;
    state
        .sessions()
        .set_station_target(user.id, &station, accuracy_mm)
        .await?;
    Ok(Redirect::to(&format!("/stations/{station}/target")))
}
