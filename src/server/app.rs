//! The application: the pages and the API under one middleware stack.

use std::time::Instant;

use axum::Router;
use axum::extract::{Request, State};
use axum::http::{HeaderName, HeaderValue, header};
use axum::middleware::Next;
use axum::response::Response;
use tower::ServiceBuilder;
use tower_http::compression::CompressionLayer;
use tower_http::set_header::SetResponseHeaderLayer;
use tower_http::trace::{DefaultOnFailure, TraceLayer};

use super::span::{request_span, route_of};
use super::timeout;
use crate::gateway::{AppState, REQUEST_TIMEOUT};
use crate::{api, web};

/// Only the server's own files: no inline script or style, no framing, no plugins. Charts and
/// drawings are inline SVG with presentation attributes, which this allows.
const CONTENT_SECURITY_POLICY: &str = "default-src 'self'; script-src 'self'; style-src 'self'; \
    img-src 'self' data:; connect-src 'self'; frame-ancestors 'none'; base-uri 'self'; \
    form-action 'self'; object-src 'none'";

/// The whole HTTP application on `state`: pages and API, metrics and request spans.
pub fn make_app(state: AppState) -> Router {
    with_stack(
        web::routes()
            .merge(api::router(&state))
            .route_layer(axum::middleware::from_fn_with_state(state.clone(), track)),
    )
    .with_state(state)
}

/// The separate metrics listener's application: `/metrics` alone, without credentials.
pub fn make_metrics_app(state: AppState) -> Router {
    with_stack(api::open_metrics_router()).with_state(state)
}

/// What every response passes through, whatever answered it (a handler, a fallback, an
/// extractor's rejection): its span, the security headers, compression and the timeout.
fn with_stack(routes: Router<AppState>) -> Router<AppState> {
    routes.layer(
        ServiceBuilder::new()
            // Refusals are logged once, by severity, where the error map renders them (a 503
            // `robot_not_connected` is a warning, not an error); the trace layer only at DEBUG.
            .layer(
                TraceLayer::new_for_http()
                    .make_span_with(request_span)
                    .on_failure(DefaultOnFailure::new().level(tracing::Level::DEBUG)),
            )
            .layer(always(
                header::CONTENT_SECURITY_POLICY,
                CONTENT_SECURITY_POLICY,
            ))
            .layer(always(header::X_CONTENT_TYPE_OPTIONS, "nosniff"))
            .layer(always(header::X_FRAME_OPTIONS, "DENY"))
            .layer(always(header::REFERRER_POLICY, "same-origin"))
            // The default predicate leaves out images, tiny bodies and event streams (which
            // must not be buffered).
            .layer(CompressionLayer::new().gzip(true).br(true))
            .layer(axum::middleware::from_fn_with_state(
                REQUEST_TIMEOUT,
                timeout::bound,
            )),
    )
}

fn always(name: HeaderName, value: &'static str) -> SetResponseHeaderLayer<HeaderValue> {
    SetResponseHeaderLayer::overriding(name, HeaderValue::from_static(value))
}

/// Counts every routed request under its route template.
async fn track(State(state): State<AppState>, request: Request, next: Next) -> Response {
    let route = route_of(&request).to_owned();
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
