use askama::Template;
use axum::extract::State;
use axum::response::Html;

use super::pages::Chrome;
use super::robots::{RobotStatus, statuses};
use crate::gateway::CurrentUser;
use crate::gateway::{AppState, WebResult};
use crate::store::CalibSession;

#[derive(Template)]
#[template(path = "home.html")]
struct HomePage {
    chrome: Chrome,
    open: Vec<CalibSession>,
    robot_status: Vec<RobotStatus>,
}

/// The operator's start: a new calibration, or resume one that is still open.
pub async fn page(State(state): State<AppState>, user: CurrentUser) -> WebResult<Html<String>> {
    let open = state.store.open_calib_sessions(20).await?;
    Ok(Html(
        HomePage {
            chrome: Chrome::from(&user),
            open,
            robot_status: statuses(&state.fleet),
        }
        .render()?,
    ))
}
