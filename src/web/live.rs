//! Live TCP position and still/moving state as server-sent events, for the capture screen.

use std::convert::Infallible;
use std::time::Duration;

use axum::extract::{Path, State};
use axum::response::sse::{Event, KeepAlive, Sse};
use futures::Stream;
use serde::Serialize;
use tokio_stream::StreamExt;
use tokio_stream::wrappers::WatchStream;

use crate::gateway::CurrentUser;
use crate::gateway::{AppState, WebError};
use crate::robot::RobotState;

/// Tablets need no more than ten updates a second.
const MIN_INTERVAL: Duration = Duration::from_millis(100);

#[derive(Serialize)]
struct LiveTcp {
    /// mm, robot frame; absent before the first reading.
    x: Option<f64>,
    y: Option<f64>,
    z: Option<f64>,
    moving: bool,
    connected: bool,
    /// Why the robot is not connected.
    reason: Option<String>,
}

impl From<&RobotState> for LiveTcp {
    fn from(state: &RobotState) -> Self {
        let p = state.tcp.as_ref().map(|t| t.position_mm);
        Self {
            x: p.map(|p| p.x),
            y: p.map(|p| p.y),
            z: p.map(|p| p.z),
            moving: state.moving,
            connected: state.connection.reason().is_none(),
            reason: state.connection.reason().map(str::to_string),
        }
    }
}

/// The robot's state as it changes, until the page closes or the server stops.
pub async fn tcp_events(
    State(state): State<AppState>,
    _user: CurrentUser,
    Path(name): Path<String>,
) -> Result<Sse<impl Stream<Item = Result<Event, Infallible>>>, WebError> {
    let robot = state.sessions().robot(&name)?;
    let stream = WatchStream::new(robot.backend.watch())
        .throttle(MIN_INTERVAL)
        .map(|robot_state| {
            let event = Event::default()
                .event("tcp")
                .json_data(LiveTcp::from(&robot_state))
                .unwrap_or_else(|_| Event::default().comment("unserialisable state"));
            Ok(event)
        });
    Ok(Sse::new(state.shutdown.ends(stream)).keep_alive(KeepAlive::default()))
}
