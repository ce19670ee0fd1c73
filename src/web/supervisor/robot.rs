//! `/robots/{name}`: a robot's status (for everyone signed in), and for a simulated robot the bumps of its table, with
//! the form that bumps it (practice for checks, drift and re-teaching without a robot).

use askama::Template;
use axum::extract::{Path, State};
use axum::response::{Html, Redirect};
use serde::Deserialize;

use super::super::pages::{Chrome, typed_number};
use super::super::robots::{RobotStatus, statuses};
use crate::gateway::{AppState, CsrfForm, CurrentUser, HasCsrf, Supervisor, WebError, WebResult};
use crate::kinds::Role;
use crate::robot::SimBump;
use crate::robot::sim::{MAX_BUMP_DEG, MAX_BUMP_MM};
use crate::session::SessionError;

/// One stored bump, as the page lists it.
struct BumpLine {
    at: String,
    by: String,
    shift: String,
    turn: String,
}

#[derive(Template)]
#[template(path = "robot.html")]
struct RobotPage {
    chrome: Chrome,
    name: String,
    robot_status: Vec<RobotStatus>,
    simulated: bool,
    /// Supervisors bump; everyone signed in sees the bumps.
    can_bump: bool,
    bumps: Vec<BumpLine>,
    max_mm: f64,
    max_deg: f64,
}

pub async fn page(
    State(state): State<AppState>,
    user: CurrentUser,
    Path(name): Path<String>,
) -> WebResult<Html<String>> {
    let ctx = state.sessions();
    let simulated = ctx.robot(&name)?.backend.sim().is_some();
    let bumps = if simulated {
        ctx.sim_bumps(&name).await?
    } else {
        Vec::new()
    };
    let page = RobotPage {
        chrome: Chrome::from(&user),
        robot_status: statuses(&state.fleet)
            .into_iter()
            .filter(|r| r.name == name)
            .collect(),
        simulated,
        can_bump: user.role >= Role::Supervisor,
        bumps: bumps
            .iter()
            .rev()
            .map(|b| BumpLine {
                at: b.bumped_at.date_time().to_string(),
                by: b.bumped_by_name.clone(),
                shift: format!(
                    "{:+.2}, {:+.2}, {:+.2}",
                    b.bump.dx_mm, b.bump.dy_mm, b.bump.dz_mm
                ),
                turn: format!(
                    "{:+.3}, {:+.3}, {:+.3}",
                    b.bump.rz_deg, b.bump.rx_deg, b.bump.ry_deg
                ),
            })
            .collect(),
        max_mm: MAX_BUMP_MM,
        max_deg: MAX_BUMP_DEG,
        name,
    };
    Ok(Html(page.render()?))
}

#[derive(Deserialize)]
pub struct BumpForm {
    csrf: String,
    #[serde(default)]
    dx: String,
    #[serde(default)]
    dy: String,
    #[serde(default)]
    dz: String,
    #[serde(default)]
    rz: String,
    #[serde(default)]
    rx: String,
    #[serde(default)]
    ry: String,
}

impl HasCsrf for BumpForm {
    fn csrf(&self) -> &str {
        &self.csrf
    }
}

pub async fn bump(
    State(state): State<AppState>,
    Path(name): Path<String>,
    CsrfForm { user, form, .. }: CsrfForm<BumpForm, Supervisor>,
) -> WebResult<Redirect> {
    let bump = SimBump {
        dx_mm: number("dx (mm)", &form.dx)?,
        dy_mm: number("dy (mm)", &form.dy)?,
        dz_mm: number("dz (mm)", &form.dz)?,
        rz_deg: number("the turn about Z (°)", &form.rz)?,
        rx_deg: number("the turn about X (°)", &form.rx)?,
        ry_deg: number("the turn about Y (°)", &form.ry)?,
    };
    state
        .sessions()
        .bump_simulator(user.id, &name, bump)
        .await?;
    Ok(Redirect::to(&format!("/robots/{name}")))
}

/// A typed number; empty is 0.
fn number(what: &str, text: &str) -> WebResult<f64> {
    typed_number(text).map(|v| v.unwrap_or(0.0)).map_err(|_| {
        WebError::from(SessionError::BadBump(format!(
            "{what} must be a number, not {:?}",
            text.trim()
        )))
    })
}
