//! The one error type of the API layer: every failure is an RFC 9457 problem document
//! (`application/problem+json`) with a stable `type` URI per error code,
//! `https://uframe.dev/problems/<code>` (e.g. `.../collinear_points`), the status, a short
//! `title` and the operator-readable `detail`. Bad input is always a 4xx, never a 500.

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

use crate::failure::Failure;
use crate::gateway::{log_refusal, status_of};

/// Where the problem types live; `<base><code>` is each error's `type`.
pub const PROBLEM_BASE: &str = "https://uframe.dev/problems/";
pub const PROBLEM_JSON: &str = "application/problem+json";

/// An RFC 9457 problem document.
#[derive(Clone, Debug, Serialize, ToSchema)]
pub struct Problem {
    /// `https://uframe.dev/problems/<code>`, stable per error code.
    #[serde(rename = "type")]
    pub type_uri: String,
    pub title: String,
    pub status: u16,
    /// What went wrong, in words an operator can act on.
    pub detail: String,
    /// The error code (the last segment of `type`), as the CLI's `{"error": {"code"}}` has it.
    pub code: String,
}

#[derive(Clone, Debug)]
pub struct ApiError {
    pub status: StatusCode,
    pub code: &'static str,
    pub detail: String,
}

pub type ApiResult<T> = Result<T, ApiError>;

impl ApiError {
    pub fn new(status: StatusCode, code: &'static str, detail: impl Into<String>) -> Self {
        Self {
            status,
            code,
            detail: detail.into(),
        }
    }

    pub fn bad_request(code: &'static str, detail: impl Into<String>) -> Self {
        Self::new(StatusCode::BAD_REQUEST, code, detail)
    }

    pub fn not_found(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, "not_found", detail)
    }

    pub fn too_large(limit_bytes: usize) -> Self {
        Self::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            "payload_too_large",
            format!("the request body is larger than {limit_bytes} bytes"),
        )
    }

    /// A fault of the server: the detail goes to the log, the caller reads only that it failed.
    pub fn internal(detail: impl std::fmt::Display) -> Self {
        Self::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "internal",
            detail.to_string(),
        )
    }

    pub fn problem(&self) -> Problem {
        let detail = if self.status == StatusCode::INTERNAL_SERVER_ERROR {
            "something went wrong on the server; the log has the details".to_owned()
        } else {
            self.detail.clone()
        };
        Problem {
            type_uri: format!("{PROBLEM_BASE}{}", self.code),
            title: self.status.canonical_reason().unwrap_or("Error").to_owned(),
            status: self.status.as_u16(),
            detail,
            code: self.code.to_owned(),
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        log_refusal(self.status, self.code, &self.detail);
        let body = serde_json::to_vec(&self.problem()).unwrap_or_default();
        let mut response = (self.status, body).into_response();
        let headers = response.headers_mut();
        headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        if self.status == StatusCode::UNAUTHORIZED {
            headers.insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
        }
        response
    }
}

/// Every domain error, with the kind and code it says it has: the status a page gives it too.
impl<E: Failure> From<E> for ApiError {
    fn from(e: E) -> Self {
        let (kind, code) = e.failure();
        Self::new(status_of(kind), code, e.to_string())
    }
}
