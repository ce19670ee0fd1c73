//! The signed-in user, from the session cookie, and forms that carry the session's CSRF token.

use axum::Form;
use axum::extract::{FromRequest, FromRequestParts, Request};
use axum::http::request::Parts;
use axum_extra::extract::cookie::CookieJar;
use serde::de::DeserializeOwned;

use super::{AppState, WebError};
use crate::auth::token_hash;
use crate::kinds::Role;

/// The cookie that holds the session token (HttpOnly, SameSite=Strict).
pub const LOGIN_COOKIE: &str = "uframe_session";

/// The header through which JavaScript `fetch` calls send the CSRF token.
const CSRF_HEADER: &str = "x-csrf-token";

/// The user behind the request; extracting it fails with "please sign in" otherwise.
#[derive(Clone, Debug)]
pub struct CurrentUser {
    pub id: i64,
    pub name: String,
    pub role: Role,
    /// Put in every form as the hidden field `csrf`, checked on every state-changing post.
    pub csrf_token: String,
}

impl CurrentUser {
    /// Refuses unless the user has at least `role`.
    pub fn require(&self, role: Role) -> Result<(), WebError> {
        if self.role >= role {
            Ok(())
        } else {
            Err(WebError::Forbidden(format!(
                "this needs the {role} role; {} is signed in as {}",
                self.name, self.role
            )))
        }
    }
}

impl FromRequestParts<AppState> for CurrentUser {
    type Rejection = WebError;

    async fn from_request_parts(parts: &mut Parts, state: &AppState) -> Result<Self, WebError> {
        let jar = CookieJar::from_headers(&parts.headers);
        let token = jar.get(LOGIN_COOKIE).ok_or(WebError::SignInNeeded)?;
        let session = state
            .store
            .login(&token_hash(token.value()))
            .await?
            .ok_or(WebError::SignInNeeded)?;
        Ok(CurrentUser {
            id: session.user_id,
            name: session.user_name,
            role: session.role,
            csrf_token: session.csrf_token,
        })
    }
}

/// A form that carries the CSRF token in its `csrf` field.
pub trait HasCsrf {
    fn csrf(&self) -> &str;
}

/// A state-changing form post by a signed-in user, whose CSRF token (form field, or the
/// `x-csrf-token` header for fetch calls) matched the session's. Handlers that change state
/// take this instead of a bare `Form`, so the check cannot be forgotten.
pub struct CsrfForm<T> {
    pub user: CurrentUser,
    pub form: T,
}

impl<T> FromRequest<AppState> for CsrfForm<T>
where
    T: DeserializeOwned + HasCsrf + Send,
{
    type Rejection = WebError;

    async fn from_request(req: Request, state: &AppState) -> Result<Self, WebError> {
        let (mut parts, body) = req.into_parts();
        let user = CurrentUser::from_request_parts(&mut parts, state).await?;
        let header = parts
            .headers
            .get(CSRF_HEADER)
            .and_then(|v| v.to_str().ok())
            .map(str::to_owned);
        let Form(form) = Form::<T>::from_request(Request::from_parts(parts, body), state)
            .await
            .map_err(|e| {
                WebError::BadRequest(format!("the form is not valid: {}", e.body_text()))
            })?;
        let given = header.as_deref().unwrap_or(form.csrf());
        // Comparing digests keeps the comparison time independent of the secret.
        if token_hash(given) != token_hash(&user.csrf_token) {
            return Err(WebError::Forbidden(
                "this form has expired (its security token does not match your session): \
                 reload the page and try again"
                    .into(),
            ));
        }
        Ok(CsrfForm { user, form })
    }
}
