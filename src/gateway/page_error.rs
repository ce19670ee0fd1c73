//! The one error type of the pages. Every failure is a page with the status and the stable
//! code the API gives the same error (see [`super::status_of`]) and an operator-readable
//! reason: bad input is always a 4xx with the reason on the page, never a 500 or a panic.

use askama::Template;
use axum::http::StatusCode;
use axum::response::{Html, IntoResponse, Redirect, Response};

use super::error::{log_refusal, status_of};
use crate::failure::{Failure, FailureKind};

#[derive(Debug, thiserror::Error)]
#[error("{detail}")]
pub struct WebError {
    kind: FailureKind,
    code: &'static str,
    /// What the operator reads; for an internal error, what the log gets instead.
    detail: String,
}

impl WebError {
    fn of_kind(kind: FailureKind, detail: impl Into<String>) -> Self {
        Self {
            kind,
            code: kind.code(),
            detail: detail.into(),
        }
    }

    /// A form or query field that does not parse.
    pub fn bad_request(detail: impl Into<String>) -> Self {
        Self::of_kind(FailureKind::BadRequest, detail)
    }

    pub fn not_found(detail: impl Into<String>) -> Self {
        Self::of_kind(FailureKind::NotFound, detail)
    }

    /// A fault of the server; the detail goes to the log, the page says only that it failed.
    pub fn internal(detail: impl std::fmt::Display) -> Self {
        Self::of_kind(FailureKind::Internal, detail.to_string())
    }

    pub fn status(&self) -> StatusCode {
        status_of(self.kind)
    }

    /// What the operator reads.
    pub fn reason(&self) -> String {
        match self.kind {
            FailureKind::Internal => "Something went wrong on the server; the log has the \
                                      details. Your captures are saved: reload the page to go on."
                .into(),
            _ => self.detail.clone(),
        }
    }
}

/// Every domain error, with the kind and code it says it has.
impl<E: Failure> From<E> for WebError {
    fn from(e: E) -> Self {
        let (kind, code) = e.failure();
        Self {
            kind,
            code,
            detail: e.to_string(),
        }
    }
}

impl From<askama::Error> for WebError {
    fn from(e: askama::Error) -> Self {
        WebError::internal(format!("template: {e}"))
    }
}

#[derive(Template)]
#[template(path = "error.html")]
struct ErrorPage {
    title: &'static str,
    reason: String,
    code: &'static str,
}

impl IntoResponse for WebError {
    fn into_response(self) -> Response {
        // No valid login cookie: the browser goes to the login page.
        if self.kind == FailureKind::Unauthorized {
            return Redirect::to("/login").into_response();
        }
        let status = self.status();
        log_refusal(status, self.code, &self.detail);
        let page = ErrorPage {
            title: status.canonical_reason().unwrap_or("Error"),
            reason: self.reason(),
            code: self.code,
        };
        match page.render() {
            Ok(html) => (status, Html(html)).into_response(),
            Err(_) => (status, page.reason).into_response(),
        }
    }
}

pub type WebResult<T> = Result<T, WebError>;
