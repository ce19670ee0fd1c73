//! `/stations/{name}/checks`: a station's check marker (a name and its user coordinates) and
//! check tolerance, set by a supervisor; empty fields mean the frame's own markers and
//! 3 × the robot's reference repeatability.

use askama::Template;
use axum::extract::{Path, State};
use axum::response::{Html, Redirect};
use serde::Deserialize;

use super::super::pages::{Chrome, typed_number};
use crate::gateway::{AppState, CsrfForm, HasCsrf, SignedIn, Supervisor, WebError, WebResult};
use crate::session::{CHECK_TOLERANCE_X_RP, SessionError};
use crate::store::{CheckMarker, StationCheckSettings};

#[derive(Template)]
#[template(path = "station_checks.html")]
struct StationChecksPage {
    chrome: Chrome,
    station: String,
    marker: String,
    x: String,
    y: String,
    z: String,
    tolerance: String,
    default_factor: f64,
}

pub async fn page(
    State(state): State<AppState>,
    SignedIn { user, .. }: SignedIn<Supervisor>,
    Path(station): Path<String>,
) -> WebResult<Html<String>> {
    if state.settings.station(&station).is_none() {
        return Err(SessionError::UnknownStation(station).into());
    }
    let now = state.store.station_check_settings(&station).await?;
    let coordinate = |i: usize| {
        now.marker
            .as_ref()
            .map_or(String::new(), |m| m.user_mm[i].to_string())
    };
    let page = StationChecksPage {
        chrome: Chrome::from(&user),
        marker: now
            .marker
            .as_ref()
            .map_or(String::new(), |m| m.name.clone()),
        x: coordinate(0),
        y: coordinate(1),
        z: coordinate(2),
        tolerance: now.tolerance_mm.map_or(String::new(), |t| t.to_string()),
        default_factor: CHECK_TOLERANCE_X_RP,
        station,
    };
    Ok(Html(page.render()?))
}

#[derive(Deserialize)]
pub struct SettingsForm {
    csrf: String,
    #[serde(default)]
    marker: String,
    #[serde(default)]
    x: String,
    #[serde(default)]
    y: String,
    #[serde(default)]
    z: String,
    #[serde(default)]
    tolerance: String,
}

impl HasCsrf for SettingsForm {
    fn csrf(&self) -> &str {
        &self.csrf
    }
}

pub async fn save(
    State(state): State<AppState>,
    Path(station): Path<String>,
    CsrfForm { user, form, .. }: CsrfForm<SettingsForm, Supervisor>,
) -> WebResult<Redirect> {
    let settings = StationCheckSettings {
        marker: match form.marker.trim() {
            "" => None,
            name => Some(CheckMarker {
                name: name.to_owned(),
                user_mm: [
                    number("user X", &form.x)?.unwrap_or(0.0),
                    number("user Y", &form.y)?.unwrap_or(0.0),
                    number("user Z", &form.z)?.unwrap_or(0.0),
                ],
            }),
        },
        tolerance_mm: number("the tolerance", &form.tolerance)?,
    };
    state
        .sessions()
        .set_station_checks(user.id, &station, settings)
        .await?;
    Ok(Redirect::to(&format!("/stations/{station}/checks")))
}

/// An optional number of mm typed into a field; empty is `None`.
fn number(what: &str, text: &str) -> WebResult<Option<f64>> {
    typed_number(text).map_err(|_| {
        WebError::from(SessionError::BadCheckSettings(format!(
            "{what} must be a number of mm, not {:?}",
            text.trim()
        )))
    })
}
