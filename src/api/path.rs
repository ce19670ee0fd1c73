//! `ApiPath<T>`: axum's `Path` with a problem+json rejection, so an id that is not a number
//! (or beyond 64 bits) is a 400 `invalid_path` naming it, never axum's plain-text answer.

use axum::extract::rejection::PathRejection;
use axum::extract::{FromRequestParts, Path};
use axum::http::request::Parts;
use serde::de::DeserializeOwned;

use super::error::ApiError;

pub struct ApiPath<T>(pub T);

impl<S, T> FromRequestParts<S> for ApiPath<T>
where
    T: DeserializeOwned + Send,
    S: Send + Sync,
{
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, ApiError> {
        match Path::<T>::from_request_parts(parts, state).await {
            Ok(Path(value)) => Ok(ApiPath(value)),
            Err(rejection) => Err(rejection_to_problem(&rejection)),
        }
    }
}

/// axum's reason (e.g. "Cannot parse `x` to a `i64`"), without its "Invalid URL" prefix.
fn rejection_to_problem(rejection: &PathRejection) -> ApiError {
    let reason = rejection.body_text();
    ApiError::bad_request(
        "invalid_path",
        format!(
            "the path is not valid: {}",
            reason.trim_start_matches("Invalid URL: ")
        ),
    )
}
