//! `ApiJson<T>`: axum's `Json` with problem+json rejections, so axum's plain-text rejections
//! never reach an API client: malformed JSON or a wrong shape is a 400 naming the problem, a
//! body over the limit a 413.

use axum::extract::rejection::JsonRejection;
use axum::extract::{FromRequest, OptionalFromRequest, Request};
use axum::http::StatusCode;
use serde::de::{DeserializeOwned, Error as _};
use serde::{Deserialize, Deserializer};

use super::error::ApiError;

pub struct ApiJson<T>(pub T);

impl<S, T> FromRequest<S> for ApiJson<T>
where
    T: DeserializeOwned,
    S: Send + Sync,
{
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, ApiError> {
        match <axum::Json<T> as FromRequest<S>>::from_request(req, state).await {
            Ok(axum::Json(value)) => Ok(ApiJson(value)),
            Err(rejection) => Err(rejection_to_problem(&rejection)),
        }
    }
}

/// `Option<ApiJson<T>>`: no body (no `Content-Type`) is `None`, a body is parsed as above.
impl<S, T> OptionalFromRequest<S> for ApiJson<T>
where
    T: DeserializeOwned,
    S: Send + Sync,
{
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Option<Self>, ApiError> {
        if !req.headers().contains_key(axum::http::header::CONTENT_TYPE) {
            return Ok(None);
        }
        <Self as FromRequest<S>>::from_request(req, state)
            .await
            .map(Some)
    }
}

fn rejection_to_problem(rejection: &JsonRejection) -> ApiError {
    match rejection {
        JsonRejection::MissingJsonContentType(_) => ApiError::new(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "unsupported_media_type",
            "send the body as JSON with `Content-Type: application/json`",
        ),
        JsonRejection::BytesRejection(_) if rejection.status() == StatusCode::PAYLOAD_TOO_LARGE => {
            ApiError::too_large(super::BODY_LIMIT_BYTES)
        }
        JsonRejection::JsonDataError(e) => ApiError::bad_request(
            "invalid_json",
            format!(
                "the JSON document does not have the expected shape: {}",
                source_text(e)
            ),
        ),
        JsonRejection::JsonSyntaxError(e) => ApiError::bad_request(
            "invalid_json",
            format!("the body is not valid JSON: {}", source_text(e)),
        ),
        other => ApiError::bad_request("invalid_json", other.body_text()),
    }
}

/// serde's own message (with line and column), without axum's prefix.
fn source_text(e: &dyn std::error::Error) -> String {
    let mut message = e.to_string();
    let mut source = e.source();
    while let Some(inner) = source {
        message = inner.to_string();
        source = inner.source();
    }
    message
}

/// An integer field read as JSON Schema reads `"type": "integer"`: `30` and `30.0` are the
/// same number, `30.5` is not a whole number.
pub fn whole_number<'de, D: Deserializer<'de>>(d: D) -> Result<i64, D::Error> {
    let number = serde_json::Number::deserialize(d)?;
    if let Some(whole) = number.as_i64() {
        return Ok(whole);
    }
    // 2^63: below it in magnitude, a whole f64 casts to i64 exactly.
    const I64_BOUND: f64 = 9_223_372_036_854_775_808.0;
    match number.as_f64() {
        Some(f) if f.fract() == 0.0 && f.abs() < I64_BOUND => Ok(f as i64),
        _ => Err(D::Error::custom(format!(
            "{number} is not a whole number within 64 bits"
        ))),
    }
}
