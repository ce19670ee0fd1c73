//! The one error type of the web layer. Every failure maps to a status and an operator-readable
//! reason: bad input is always a 4xx with the reason on the page, never a 500 or a panic.

use askama::Template;
use axum::http::StatusCode;
use axum::response::{Html, IntoResponse, Redirect, Response};

use crate::robot::RobotError;
use crate::session::SessionError;
use crate::store::StoreError;

#[derive(Debug, thiserror::Error)]
pub enum WebError {
    /// No valid session cookie: the browser goes to the login page.
    #[error("please sign in")]
    SignInNeeded,
    #[error("{0}")]
    Forbidden(String),
    #[error("{0}")]
    BadRequest(String),
    #[error("{0}")]
    NotFound(String),
    #[error("{0}")]
    Conflict(String),
    #[error("{0}")]
    Unprocessable(String),
    #[error("{0}")]
    TooManyRequests(String),
    #[error("{0}")]
    Unavailable(String),
    /// A fault of the server; the detail goes to the log, the page says only that it failed.
    #[error("internal error: {0}")]
    Internal(String),
}

impl WebError {
    pub fn status(&self) -> StatusCode {
        match self {
            WebError::SignInNeeded => StatusCode::UNAUTHORIZED,
            WebError::Forbidden(_) => StatusCode::FORBIDDEN,
            WebError::BadRequest(_) => StatusCode::BAD_REQUEST,
            WebError::NotFound(_) => StatusCode::NOT_FOUND,
            WebError::Conflict(_) => StatusCode::CONFLICT,
            WebError::Unprocessable(_) => StatusCode::UNPROCESSABLE_ENTITY,
            WebError::TooManyRequests(_) => StatusCode::TOO_MANY_REQUESTS,
            WebError::Unavailable(_) => StatusCode::SERVICE_UNAVAILABLE,
            WebError::Internal(_) => StatusCode::INTERNAL_SERVER_ERROR,
        }
    }

    /// What the operator reads.
    pub fn reason(&self) -> String {
        match self {
            WebError::Internal(_) => {
                "Something went wrong on the server; the log has the details. Your captures \
                 are saved: reload the page to go on."
                    .into()
            }
            other => other.to_string(),
        }
    }
}

impl From<StoreError> for WebError {
    fn from(e: StoreError) -> Self {
        match e {
            StoreError::Conflict(message) => WebError::Conflict(message),
            other => WebError::Internal(other.to_string()),
        }
    }
}

impl From<askama::Error> for WebError {
    fn from(e: askama::Error) -> Self {
        WebError::Internal(format!("template: {e}"))
    }
}

impl From<RobotError> for WebError {
    fn from(e: RobotError) -> Self {
        let message = e.to_string();
        match e {
            RobotError::NotConnected { .. } | RobotError::Timeout { .. } => {
                WebError::Unavailable(message)
            }
            RobotError::Invalid { .. } => WebError::BadRequest(message),
            RobotError::Moving { .. }
            | RobotError::Unsupported { .. }
            | RobotError::ProbeOutOfRange { .. } => WebError::Conflict(message),
        }
    }
}

impl From<SessionError> for WebError {
    fn from(e: SessionError) -> Self {
        use SessionError as E;
        let message = e.to_string();
        match e {
            E::Store(store) => store.into(),
            E::Robot(robot) => robot.into(),
            E::NotFound(_) => WebError::NotFound(message),
            E::UnknownRobot(_)
            | E::UnknownStation(_)
            | E::UnknownLayout(_)
            | E::UnknownMarker { .. }
            | E::BadFrameName(_) => WebError::BadRequest(message),
            E::Calib(_) => WebError::Unprocessable(message),
            E::WrongStep { .. }
            | E::Closed(_)
            | E::Incomplete { .. }
            | E::NeedsPrediction
            | E::CannotMove(_)
            | E::NotSimulated(_)
            | E::RobotInUse { .. }
            | E::RobotVerifying { .. } => WebError::Conflict(message),
        }
    }
}

#[derive(Template)]
#[template(path = "error.html")]
struct ErrorPage {
    title: &'static str,
    reason: String,
}

impl IntoResponse for WebError {
    fn into_response(self) -> Response {
        if matches!(self, WebError::SignInNeeded) {
            return Redirect::to("/login").into_response();
        }
        let status = self.status();
        if let WebError::Internal(detail) = &self {
            tracing::error!(%detail, "request failed");
        }
        let page = ErrorPage {
            title: status.canonical_reason().unwrap_or("Error"),
            reason: self.reason(),
        };
        match page.render() {
            Ok(html) => (status, Html(html)).into_response(),
            Err(_) => (status, page.reason).into_response(),
        }
    }
}

pub type WebResult<T> = Result<T, WebError>;
