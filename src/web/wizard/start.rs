use askama::Template;
use axum::extract::State;
use axum::response::{Html, Redirect};
use serde::Deserialize;

use super::super::pages::{Chrome, StepMark, step_marks};
use super::super::robots::{RobotStatus, statuses};
use crate::gateway::{AppState, WebResult};
use crate::gateway::{CsrfForm, CurrentUser, HasCsrf};
use crate::kinds::Timestamp;
use crate::layouts::{Layout, RECOMMENDED};
use crate::session::{StartRequest, Step};

#[derive(Template)]
#[template(path = "start.html")]
struct StartPage {
    chrome: Chrome,
    steps: Vec<StepMark>,
    robot_status: Vec<RobotStatus>,
    /// The robot picked at first: the first one that is connected.
    preselected: String,
    stations: Vec<String>,
    layouts: Vec<Layout>,
    recommended: &'static str,
    opened_at: Timestamp,
}

pub async fn page(State(state): State<AppState>, user: CurrentUser) -> WebResult<Html<String>> {
    let robot_status = statuses(&state.fleet);
    let preselected = robot_status
        .iter()
        .find(|r| r.connected)
        .or(robot_status.first())
        .map(|r| r.name.clone())
        .unwrap_or_default();
    let page = StartPage {
        chrome: Chrome::from(&user),
        steps: step_marks(Step::Start),
        robot_status,
        preselected,
        stations: state
            .settings
            .stations
            .iter()
            .map(|s| s.name.clone())
            .collect(),
        layouts: state.sessions().layouts().await?,
        recommended: RECOMMENDED,
        opened_at: Timestamp::now(),
    };
    Ok(Html(page.render()?))
}

#[derive(Deserialize)]
pub struct StartForm {
    csrf: String,
    robot: String,
    station: String,
    frame_name: String,
    layout: String,
    /// When the Start screen was rendered, for the Start step's time.
    #[serde(default)]
    opened_at: String,
}

impl HasCsrf for StartForm {
    fn csrf(&self) -> &str {
        &self.csrf
    }
}

pub async fn submit(
    State(state): State<AppState>,
    CsrfForm { user, form, .. }: CsrfForm<StartForm>,
) -> WebResult<Redirect> {
    let id = state
        .sessions()
        .start(
            user.id,
            StartRequest {
                robot: &form.robot,
                station: &form.station,
                frame_name: &form.frame_name,
                layout: &form.layout,
                start_opened_at: form.opened_at.parse().ok(),
            },
        )
        .await?;
    Ok(Redirect::to(&format!("/wizard/{id}/placement")))
}
