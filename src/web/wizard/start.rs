//! The Start screen: robot, station, frame name and layout. A frame name the server refuses
//! brings the screen back with the rule and everything as it was typed.

use askama::Template;
use axum::extract::State;
use axum::response::{Html, IntoResponse, Redirect, Response};

use serde::Deserialize;

use super::super::pages::{Chrome, StepMark, mm, step_marks};
use super::super::robots::{RobotStatus, statuses};
use super::heat_map;
use crate::failure::Failure;
use crate::gateway::{AppState, WebResult, status_of};
use crate::gateway::{CsrfForm, CurrentUser, HasCsrf};
use crate::kinds::Timestamp;
use crate::layouts::{Layout, LayoutKind, RECOMMENDED};
use crate::session::{SessionError, StartRequest, Step, frame_name_rule};

/// What the form shows as chosen: the defaults, or what was sent.
struct Chosen {
    robot: String,
    station: String,
    frame_name: String,
    layout: String,
}

/// A layout's forecast as the Start screen shows it.
struct Expected {
    /// RP_all, mm, and its ratio to the robot's repeatability, as text.
    rp_all: String,
    ratio: String,
    /// The heat map, on the scale all layouts share.
    map_svg: String,
}

#[derive(Template)]
#[template(path = "start.html")]
struct StartPage {
    chrome: Chrome,
    steps: Vec<StepMark>,
    robot_status: Vec<RobotStatus>,
    stations: Vec<String>,
    layouts: Vec<Layout>,
    /// Per layout, in the same order: what a re-taught frame on the chosen robot is expected
    /// to give (none for a layout the forecast cannot judge).
    expected: Vec<Option<Expected>>,
    recommended: &'static str,
    opened_at: Timestamp,
    chosen: Chosen,
    frame_name_rule: String,
    /// Why the server refused what was sent.
    refusal: Option<String>,
}

async fn render(
    state: &AppState,
    user: &CurrentUser,
    chosen: Chosen,
    refusal: Option<String>,
) -> WebResult<String> {
    let sessions = state.sessions();
    let layouts = sessions.layouts().await?;
    let mut forecasts = Vec::with_capacity(layouts.len());
    for layout in &layouts {
        // A layout the forecast cannot judge (no spread) simply has no figure here.
        forecasts.push(sessions.forecast(&chosen.robot, &layout.name).await.ok());
    }
    let scale = heat_map::shared_scale(forecasts.iter().flatten());
    let mut expected = Vec::with_capacity(layouts.len());
    for (layout, forecast) in layouts.iter().zip(&forecasts) {
        expected.push(match forecast {
            Some(f) => Some(Expected {
                rp_all: mm(f.rp_all_mm),
                ratio: format!("{:.1}", f.ratio_to_reference),
                map_svg: heat_map::svg(f, &layout.markers, scale.clone())?,
            }),
            None => None,
        });
    }
    let page = StartPage {
        chrome: Chrome::from(user),
        expected,
        steps: step_marks(Step::Start),
        robot_status: statuses(&state.fleet),
        stations: state
            .settings
            .stations
            .iter()
            .map(|s| s.name.clone())
            .collect(),
        layouts,
        recommended: RECOMMENDED,
        opened_at: Timestamp::now(),
        chosen,
        frame_name_rule: frame_name_rule(),
        refusal,
    };
    Ok(page.render()?)
}

pub async fn page(State(state): State<AppState>, user: CurrentUser) -> WebResult<Html<String>> {
    let robot_status = statuses(&state.fleet);
    // The robot picked at first: the first one that is connected.
    let robot = robot_status
        .iter()
        .find(|r| r.connected)
        .or(robot_status.first())
        .map(|r| r.name.clone())
        .unwrap_or_default();
    let chosen = Chosen {
        robot,
        station: String::new(),
        frame_name: "table-A".into(),
        layout: RECOMMENDED.into(),
    };
    Ok(Html(render(&state, &user, chosen, None).await?))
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
    /// The markers are on the table where the layout puts them already: a re-teach offered by
    /// a failed check, which has just touched one of them. Placement is then confirmed with
    /// the start, and the screen goes straight to capturing.
    #[serde(default)]
    placed: bool,
}

impl HasCsrf for StartForm {
    fn csrf(&self) -> &str {
        &self.csrf
    }
}

pub async fn submit(
    State(state): State<AppState>,
    CsrfForm { user, form, .. }: CsrfForm<StartForm>,
) -> WebResult<Response> {
    let started = state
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
        .await;
    match started {
        Ok(id) if form.placed => super::placement::placed(&state, &user, id, None).await,
        Ok(id) => Ok(Redirect::to(&format!("/wizard/{id}/placement")).into_response()),
        Err(refused @ SessionError::BadFrameName(_)) => {
            let chosen = Chosen {
                robot: form.robot,
                station: form.station,
                frame_name: form.frame_name,
                layout: form.layout,
            };
            let status = status_of(refused.failure().0);
            let html = render(&state, &user, chosen, Some(refused.to_string())).await?;
            Ok((status, Html(html)).into_response())
        }
        Err(other) => Err(other.into()),
    }
}
