//! `ApiQuery<T>`: the query string read as the supervisor pages read theirs
//! (`serde_urlencoded`, so the same filter types parse the same way), with a bad value a 400
//! problem document naming it rather than axum's plain-text rejection.

use axum::extract::FromRequestParts;
use axum::http::request::Parts;
use serde::de::DeserializeOwned;

use super::error::ApiError;

pub struct ApiQuery<T>(pub T);

impl<S, T> FromRequestParts<S> for ApiQuery<T>
where
    T: DeserializeOwned,
    S: Send + Sync,
{
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Self, ApiError> {
        serde_urlencoded::from_str(parts.uri.query().unwrap_or(""))
            .map(ApiQuery)
            .map_err(|e| {
                ApiError::bad_request("invalid_query", format!("the query is not valid: {e}"))
            })
    }
}
