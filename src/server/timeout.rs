//! The one request timeout of pages and API. It bounds the time until a handler answers, not
//! the body that follows: a live stream (server-sent events) answers at once and then streams
//! for as long as its page is open.

use std::time::Duration;

use axum::extract::{OriginalUri, Request, State};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use crate::api::{self, ApiError};
use crate::failure::{Failure, FailureKind};
use crate::gateway::WebError;

/// A request that took longer than the timeout: the same status and code on pages and API.
#[derive(Debug, thiserror::Error)]
#[error("the server took longer than {seconds} s to answer; nothing was lost: try again")]
struct TimedOut {
    seconds: u64,
}

impl Failure for TimedOut {
    fn failure(&self) -> (FailureKind, &'static str) {
        (FailureKind::Unavailable, "request_timeout")
    }
}

/// Answers 503 `request_timeout` when the handler takes longer than `limit`: problem+json on
/// the API, the error page elsewhere.
pub async fn bound(State(limit): State<Duration>, request: Request, next: Next) -> Response {
    let on_api = is_api(&request);
    match tokio::time::timeout(limit, next.run(request)).await {
        Ok(response) => response,
        Err(_) => {
            let timed_out = TimedOut {
                seconds: limit.as_secs(),
            };
            if on_api {
                ApiError::from(timed_out).into_response()
            } else {
                WebError::from(timed_out).into_response()
            }
        }
    }
}

/// Whether the request is for the REST API (its path as sent, before any nesting).
fn is_api(request: &Request) -> bool {
    let path = request
        .extensions()
        .get::<OriginalUri>()
        .map_or_else(|| request.uri().path(), |uri| uri.path());
    path.strip_prefix(api::PREFIX)
        .is_some_and(|rest| rest.is_empty() || rest.starts_with('/'))
}

#[cfg(test)]
mod tests {
    use axum::http::StatusCode;
    use std::convert::Infallible;

    use axum::Router;
    use axum::body::Body;
    use axum::response::sse::{Event, Sse};
    use axum::routing::get;
    use futures::StreamExt;
    use tower::ServiceExt;

    use super::*;

    const LIMIT: Duration = Duration::from_millis(50);

    async fn slow() -> &'static str {
        tokio::time::sleep(LIMIT * 4).await;
        "late"
    }

    /// Answers at once, then sends its one event after the timeout has passed.
    async fn stream() -> Sse<impl futures::Stream<Item = Result<Event, Infallible>>> {
        let later = futures::stream::once(async {
            tokio::time::sleep(LIMIT * 4).await;
            Ok(Event::default().event("tick").data("still here"))
        });
        Sse::new(later)
    }

    fn app() -> Router {
        Router::new()
            .route("/slow", get(slow))
            .route("/api/v1/slow", get(slow))
            .route("/live", get(stream))
            .layer(axum::middleware::from_fn_with_state(LIMIT, bound))
    }

    async fn get_path(path: &str) -> Response {
        let request = Request::get(path).body(Body::empty()).unwrap();
        app().oneshot(request).await.unwrap()
    }

    async fn text(response: Response) -> String {
        let bytes = axum::body::to_bytes(response.into_body(), usize::MAX)
            .await
            .unwrap();
        String::from_utf8(bytes.to_vec()).unwrap()
    }

    #[tokio::test]
    async fn a_slow_api_request_is_a_problem() {
        let response = get_path("/api/v1/slow").await;
        assert_eq!(response.status(), StatusCode::SERVICE_UNAVAILABLE);
        assert_eq!(
            response.headers()["content-type"],
            "application/problem+json"
        );
        let problem: serde_json::Value = serde_json::from_str(&text(response).await).unwrap();
        assert_eq!(problem["code"], "request_timeout");
    }

    #[tokio::test]
    async fn a_slow_page_is_the_error_page() {
        let response = get_path("/slow").await;
        assert_eq!(response.status(), StatusCode::SERVICE_UNAVAILABLE);
        assert!(
            response.headers()["content-type"]
                .to_str()
                .unwrap()
                .starts_with("text/html")
        );
        assert!(text(response).await.contains("took longer than"));
    }

    #[tokio::test]
    async fn a_live_stream_outlives_the_timeout() {
        let response = get_path("/live").await;
        assert_eq!(response.status(), StatusCode::OK);
        let mut body = response.into_body().into_data_stream();
        let first = body.next().await.unwrap().unwrap();
        assert!(String::from_utf8_lossy(&first).contains("still here"));
    }
}
