//! The application: the pages and the API under one middleware stack.

use std::time::Instant;

use axum::Router;
use axum::extract::{MatchedPath, Request, State};
use axum::middleware::Next;
use axum::response::Response;
use tower_http::trace::TraceLayer;

use crate::gateway::AppState;
use crate::{api, web};

/// The whole HTTP application on `state`: pages and API, metrics and request spans.
pub fn make_app(state: AppState) -> Router {
    web::routes()
        .merge(api::router(&state))
        .route_layer(axum::middleware::from_fn_with_state(state.clone(), track))
        .layer(TraceLayer::new_for_http())
        .with_state(state)
}

/// Counts every routed request under its route template.
async fn track(State(state): State<AppState>, request: Request, next: Next) -> Response {
    let route = request
        .extensions()
        .get::<MatchedPath>()
        .map_or_else(|| "unmatched".to_owned(), |p| p.as_str().to_owned());
    let method = request.method().to_string();
    let started = Instant::now();
    let response = next.run(request).await;
    state.metrics.request(
        &method,
        &route,
        response.status().as_str(),
        started.elapsed().as_secs_f64(),
    );
    response
}
