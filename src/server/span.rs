//! Request spans named after the matched route template (`/wizard/{id}/capture`), not the raw
//! path, so every log line of a request says which handler it came from without leaking ids
//! into span names; the metrics count under the same template.

use axum::extract::MatchedPath;
use axum::http::Request;
use tracing::Span;

/// The route template a request matched, or `unmatched` (a 404 from a fallback).
pub fn route_of<B>(request: &Request<B>) -> &str {
    request
        .extensions()
        .get::<MatchedPath>()
        .map_or("unmatched", MatchedPath::as_str)
}

/// The span every request runs in: its method and route template. tower-http adds the status
/// and latency when it answers.
pub fn request_span<B>(request: &Request<B>) -> Span {
    tracing::info_span!(
        "request",
        method = %request.method(),
        route = route_of(request),
    )
}
