//! The one map from a kind of failure to its HTTP status, and how a refused request is logged:
//! the pages and the API both answer through it, so one error has one status everywhere.

use axum::http::StatusCode;

use crate::failure::FailureKind;

/// The status of every failure of `kind`.
pub fn status_of(kind: FailureKind) -> StatusCode {
    match kind {
        FailureKind::BadRequest => StatusCode::BAD_REQUEST,
        FailureKind::Unauthorized => StatusCode::UNAUTHORIZED,
        FailureKind::Forbidden => StatusCode::FORBIDDEN,
        FailureKind::NotFound => StatusCode::NOT_FOUND,
        FailureKind::Conflict => StatusCode::CONFLICT,
        FailureKind::Unprocessable => StatusCode::UNPROCESSABLE_ENTITY,
        FailureKind::TooManyRequests => StatusCode::TOO_MANY_REQUESTS,
        FailureKind::Unavailable => StatusCode::SERVICE_UNAVAILABLE,
        FailureKind::Internal => StatusCode::INTERNAL_SERVER_ERROR,
    }
}

/// Logs a refused request by how unexpected it is: a fault of the server at ERROR, a robot out
/// of reach (503) at WARN, and the caller's mistakes (4xx) at DEBUG, since they are answered.
pub fn log_refusal(status: StatusCode, code: &str, detail: &str) {
    if status == StatusCode::SERVICE_UNAVAILABLE {
        tracing::warn!(status = status.as_u16(), code, detail, "request refused");
    } else if status.is_server_error() {
        tracing::error!(status = status.as_u16(), code, detail, "request failed");
    } else {
        tracing::debug!(status = status.as_u16(), code, detail, "request refused");
    }
}
