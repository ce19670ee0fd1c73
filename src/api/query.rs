//! `ApiQuery<T>`: the query string read as the supervisor pages read theirs
//! (`serde_urlencoded`, so the same filter types parse the same way), with a bad value a 400
//! problem document naming it rather than axum's plain-text rejection. Unlike the pages'
//! filter form, which sends its empty fields, the API refuses a parameter given blank: left
//! out means "any", so `?outcome=` is not a second way to say it.

use axum::extract::FromRequestParts;
use axum::http::request::Parts;
use serde::de::DeserializeOwned;

use super::error::ApiError;

/// A value with something besides white space in it (Unicode White_Space, what `str::trim`
/// removes): the pattern the OpenAPI document gives every free-text query parameter.
pub const NOT_BLANK: &str =
    "[^\\t-\\r \\u0085\\u00a0\\u1680\\u2000-\\u200a\\u2028\\u2029\\u202f\\u205f\\u3000]";

pub struct ApiQuery<T>(pub T);

impl<S, T> FromRequestParts<S> for ApiQuery<T>
where
    T: DeserializeOwned,
    S: Send + Sync,
{
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Self, ApiError> {
        let query = parts.uri.query().unwrap_or("");
        let invalid = |why: String| ApiError::bad_request("invalid_query", why);
        let pairs: Vec<(String, String)> = serde_urlencoded::from_str(query)
            .map_err(|e| invalid(format!("the query is not valid: {e}")))?;
        if let Some((name, _)) = pairs.iter().find(|(_, value)| value.trim().is_empty()) {
            return Err(invalid(format!(
                "`{name}` is blank: leave it out to mean any, or give a value"
            )));
        }
        serde_urlencoded::from_str(query)
            .map(ApiQuery)
            .map_err(|e| invalid(format!("the query is not valid: {e}")))
    }
}
