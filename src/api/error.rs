//! The one error type of the API layer: every failure is an RFC 9457 problem document
//! (`application/problem+json`) with a stable `type` URI per error code,
//! `https://uframe.dev/problems/<code>` (e.g. `.../collinear_points`), the status, a short
//! `title` and the operator-readable `detail`. Bad input is always a 4xx, never a 500.

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

use crate::calib::CalibError;
use crate::iso9283::VerifyError;
use crate::reports::ReviewError;
use crate::robot::RobotError;
use crate::session::SessionError;
use crate::store::StoreError;
use crate::verifier::VerificationError;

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

    pub fn unauthorized() -> Self {
        Self::new(
            StatusCode::UNAUTHORIZED,
            "unauthorized",
            "send an API token as `Authorization: Bearer <token>` (an admin creates one), \
             or sign in",
        )
    }

    pub fn forbidden(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::FORBIDDEN, "forbidden", detail)
    }

    pub fn too_large(limit_bytes: usize) -> Self {
        Self::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            "payload_too_large",
            format!("the request body is larger than {limit_bytes} bytes"),
        )
    }

    pub fn internal(detail: impl std::fmt::Display) -> Self {
        tracing::error!(%detail, "API request failed");
        Self::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "internal",
            "something went wrong on the server; the log has the details",
        )
    }

    pub fn problem(&self) -> Problem {
        Problem {
            type_uri: format!("{PROBLEM_BASE}{}", self.code),
            title: self.status.canonical_reason().unwrap_or("Error").to_owned(),
            status: self.status.as_u16(),
            detail: self.detail.clone(),
            code: self.code.to_owned(),
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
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

/// Invalid geometry or numbers: 422 with the core's code (`collinear_points`, `too_close`, ...).
impl From<CalibError> for ApiError {
    fn from(e: CalibError) -> Self {
        Self::new(StatusCode::UNPROCESSABLE_ENTITY, e.code(), e.to_string())
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        match e {
            StoreError::Conflict(message) => Self::new(StatusCode::CONFLICT, "conflict", message),
            other => Self::internal(other),
        }
    }
}

impl From<RobotError> for ApiError {
    fn from(e: RobotError) -> Self {
        let detail = e.to_string();
        let (status, code) = match e {
            RobotError::NotConnected { .. } => {
                (StatusCode::SERVICE_UNAVAILABLE, "robot_not_connected")
            }
            RobotError::Timeout { .. } => (StatusCode::SERVICE_UNAVAILABLE, "robot_timeout"),
            RobotError::Invalid { .. } => (StatusCode::BAD_REQUEST, "robot_invalid"),
            RobotError::Moving { .. } => (StatusCode::CONFLICT, "robot_moving"),
            RobotError::Unsupported { .. } => (StatusCode::CONFLICT, "robot_unsupported"),
            RobotError::ProbeOutOfRange { .. } => (StatusCode::CONFLICT, "probe_out_of_range"),
        };
        Self::new(status, code, detail)
    }
}

impl From<SessionError> for ApiError {
    fn from(e: SessionError) -> Self {
        use SessionError as E;
        let detail = e.to_string();
        let (status, code) = match e {
            E::Store(store) => return store.into(),
            E::Robot(robot) => return robot.into(),
            E::Calib(calib) => return calib.into(),
            E::NotFound(_) => (StatusCode::NOT_FOUND, "session_not_found"),
            // The simulator's extra routes do not exist for a real robot.
            E::NotSimulated(_) => (StatusCode::NOT_FOUND, "not_simulated"),
            E::UnknownRobot(_) => (StatusCode::UNPROCESSABLE_ENTITY, "unknown_robot"),
            E::UnknownStation(_) => (StatusCode::UNPROCESSABLE_ENTITY, "unknown_station"),
            E::UnknownLayout(_) => (StatusCode::UNPROCESSABLE_ENTITY, "unknown_layout"),
            E::UnknownMarker { .. } => (StatusCode::UNPROCESSABLE_ENTITY, "unknown_marker"),
            E::BadFrameName(_) => (StatusCode::UNPROCESSABLE_ENTITY, "bad_frame_name"),
            E::WrongStep { .. } => (StatusCode::CONFLICT, "wrong_step"),
            E::Closed(_) => (StatusCode::CONFLICT, "session_closed"),
            E::Incomplete { .. } => (StatusCode::CONFLICT, "incomplete"),
            E::NeedsPrediction => (StatusCode::CONFLICT, "needs_prediction"),
            E::CannotMove(_) => (StatusCode::CONFLICT, "cannot_move"),
            E::RobotInUse { .. } => (StatusCode::CONFLICT, "robot_in_use"),
            E::RobotVerifying { .. } => (StatusCode::CONFLICT, "robot_busy"),
        };
        Self::new(status, code, detail)
    }
}

impl From<ReviewError> for ApiError {
    fn from(e: ReviewError) -> Self {
        let detail = e.to_string();
        match e {
            ReviewError::Store(store) => store.into(),
            ReviewError::SessionNotFound(_) => {
                Self::new(StatusCode::NOT_FOUND, "session_not_found", detail)
            }
            ReviewError::FrameNotFound(_) => {
                Self::new(StatusCode::NOT_FOUND, "frame_not_found", detail)
            }
        }
    }
}

/// What a robot cannot do, and a run that does not fit (cycles out of range, no markers
/// known), are 422s the operator can act on; faults in stored runs are the server's.
impl From<VerificationError> for ApiError {
    fn from(e: VerificationError) -> Self {
        use VerificationError as E;
        let detail = e.to_string();
        let (status, code) = match e {
            E::Store(store) => return store.into(),
            E::Session(session) => return session.into(),
            E::Robot(robot) | E::Verify(VerifyError::Robot(robot)) => return robot.into(),
            E::Verify(VerifyError::Teach { .. } | VerifyError::Calib(_) | VerifyError::Sink(_)) => {
                return Self::internal(detail);
            }
            E::NotFound(_) => (StatusCode::NOT_FOUND, "verification_not_found"),
            E::NoSuchFrame(_) => (StatusCode::NOT_FOUND, "frame_not_found"),
            E::NotSimulated(_) => (StatusCode::NOT_FOUND, "not_simulated"),
            E::UnknownRobot(_) => (StatusCode::UNPROCESSABLE_ENTITY, "unknown_robot"),
            E::NoFrame(_) => (StatusCode::UNPROCESSABLE_ENTITY, "no_frame"),
            E::NoLayout(_) => (StatusCode::UNPROCESSABLE_ENTITY, "no_layout"),
            E::BadInput(_) | E::Verify(VerifyError::InvalidSpec { .. }) => {
                (StatusCode::UNPROCESSABLE_ENTITY, "invalid_input")
            }
            E::Verify(VerifyError::Unable { .. }) => {
                (StatusCode::UNPROCESSABLE_ENTITY, "robot_unable")
            }
            E::WrongState { .. } => (StatusCode::CONFLICT, "wrong_state"),
            E::RobotBusy { .. } => (StatusCode::CONFLICT, "robot_busy"),
            E::Verify(VerifyError::Resume { .. }) => (StatusCode::CONFLICT, "resume_mismatch"),
        };
        Self::new(status, code, detail)
    }
}
