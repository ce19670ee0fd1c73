//! The supervisor pages: history (with CSV and JSON exports), session detail, times, methods
//! compared, drift, the frame page with its vendor downloads and checks, a robot's page (the
//! simulator's bumps) and a station's check settings and target accuracy. Each handler takes a
//! supervisor (`SignedIn<Supervisor>`), parses the query, calls `review` and renders; the
//! figures all come from `review`.

mod figures;
mod frames;
mod history;
mod robot;
mod station_target;
mod stations;
mod verdict;

use axum::Router;
use axum::routing::{get, post};
use serde::de::DeserializeOwned;

use crate::gateway::{AppState, WebError, WebResult};

pub fn routes() -> Router<AppState> {
    Router::new()
        .route("/history", get(history::page))
        .route("/history.csv", get(history::csv))
        .route("/history.json", get(history::json))
        .route("/history/{id}", get(history::detail))
        .route("/times", get(figures::times))
        .route("/methods", get(figures::methods))
        .route("/drift", get(figures::drift))
        .route("/frames/{id}", get(frames::page))
        .route("/frames/{id}/download/{file}", get(frames::download))
        .route("/robots/{name}", get(robot::page))
        .route("/robots/{name}/sim/bump", post(robot::bump))
        .route(
            "/stations/{station}/checks",
            get(stations::page).post(stations::save),
        )
        .route(
            "/stations/{station}/target",
            get(station_target::page).post(station_target::save),
        )
}

/// Reads the query string; a bad value is a 400 that names it.
fn query<T: DeserializeOwned>(raw: Option<&str>) -> WebResult<T> {
    serde_urlencoded::from_str(raw.unwrap_or(""))
        .map_err(|e| WebError::bad_request(format!("the filter is not valid: {e}")))
}

/// The query string of a filter (for links that keep it).
fn encode<T: serde::Serialize>(value: &T) -> WebResult<String> {
    serde_urlencoded::to_string(value).map_err(|e| WebError::internal(e.to_string()))
}

/// Optional millimetres with two decimals and the unit, or a dash.
fn mm_or_dash(value: Option<f64>) -> String {
    value.map_or("—".into(), |v| format!("{} mm", super::pages::mm(v)))
}
