//! What kind of failure an error is, said once next to each domain error, so the pages and the
//! API answer the same status and code for it. A leaf module without HTTP types: the domain
//! stays free of axum, and `gateway` maps each kind to its status.

/// The kinds of failure, each one HTTP status (see `gateway::status_of`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FailureKind {
    /// The request itself is malformed (a field that does not parse).
    BadRequest,
    /// No credential, or one that is unknown or expired.
    Unauthorized,
    /// A valid credential that may not do this.
    Forbidden,
    NotFound,
    /// The request does not fit the current state (wrong step, closed session, robot moving).
    Conflict,
    /// Well formed, but not valid: geometry, unknown names, what a robot cannot do.
    Unprocessable,
    TooManyRequests,
    /// The robot is not reachable or did not answer: expected, and worth a retry.
    Unavailable,
    /// A fault of the server.
    Internal,
}

impl FailureKind {
    /// The code of a failure that has no more specific one.
    pub fn code(self) -> &'static str {
        match self {
            FailureKind::BadRequest => "bad_request",
            FailureKind::Unauthorized => "unauthorized",
            FailureKind::Forbidden => "forbidden",
            FailureKind::NotFound => "not_found",
            FailureKind::Conflict => "conflict",
            FailureKind::Unprocessable => "unprocessable",
            FailureKind::TooManyRequests => "too_many_requests",
            FailureKind::Unavailable => "unavailable",
            FailureKind::Internal => "internal",
        }
    }
}

/// A domain error that knows its kind and its stable code (the last segment of the API's
/// problem `type`). Each error type answers both in one table.
pub trait Failure: std::error::Error {
    /// The kind of failure and the stable code, e.g. `(Unprocessable, "unknown_robot")`.
    fn failure(&self) -> (FailureKind, &'static str);
}
