//! The signed-in user, from the login cookie; the role a page needs; forms that carry the
//! login's CSRF token.

use std::marker::PhantomData;

use axum::Form;
use axum::extract::{FromRequest, FromRequestParts, Request};
use axum::http::HeaderMap;
use axum::http::request::Parts;
use axum_extra::extract::cookie::CookieJar;
use serde::de::DeserializeOwned;

use super::access::{AccessError, NeedsRole, Operator, check_csrf, require_role};
use super::{AppState, WebError};
use crate::auth::token_hash;
use crate::kinds::Role;

/// The cookie that holds the login token (HttpOnly, SameSite=Strict).
pub const LOGIN_COOKIE: &str = "uframe_session";

/// The header through which JavaScript `fetch` calls send the CSRF token.
pub const CSRF_HEADER: &str = "x-csrf-token";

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
    /// The user of the login cookie in `headers`: the one lookup the pages and the API share.
    pub async fn of_login(headers: &HeaderMap, state: &AppState) -> Result<Self, AccessError> {
        let jar = CookieJar::from_headers(headers);
        let token = jar.get(LOGIN_COOKIE).ok_or(AccessError::SignInNeeded)?;
        let login = state
            .store
            .login(&token_hash(token.value()))
            .await?
            .ok_or(AccessError::SignInNeeded)?;
        Ok(CurrentUser {
            id: login.user_id,
            name: login.user_name,
            role: login.role,
            csrf_token: login.csrf_token,
        })
    }

    /// Refuses unless the user has at least `R`'s role.
    fn require<R: NeedsRole>(&self) -> Result<(), AccessError> {
        require_role(&self.name, self.role, R::ROLE)
    }
}

impl FromRequestParts<AppState> for CurrentUser {
    type Rejection = WebError;

    async fn from_request_parts(parts: &mut Parts, state: &AppState) -> Result<Self, WebError> {
        Ok(CurrentUser::of_login(&parts.headers, state).await?)
    }
}

/// A signed-in user with at least `R`'s role; anyone else is told which role the page needs.
pub struct SignedIn<R: NeedsRole> {
    pub user: CurrentUser,
    role: PhantomData<R>,
}

impl<R: NeedsRole> FromRequestParts<AppState> for SignedIn<R> {
    type Rejection = WebError;

    async fn from_request_parts(parts: &mut Parts, state: &AppState) -> Result<Self, WebError> {
        let user = CurrentUser::of_login(&parts.headers, state).await?;
        user.require::<R>()?;
        Ok(SignedIn {
            user,
            role: PhantomData,
        })
    }
}

/// A form that carries the CSRF token in its `csrf` field.
pub trait HasCsrf {
    fn csrf(&self) -> &str;
}

/// A state-changing form post by a signed-in user with at least `R`'s role, whose CSRF token
/// (form field, or the `x-csrf-token` header for fetch calls) matched the login's. Handlers
/// that change state take this instead of a bare `Form`, so the checks cannot be forgotten.
pub struct CsrfForm<T, R: NeedsRole = Operator> {
    pub user: CurrentUser,
    pub form: T,
    role: PhantomData<R>,
}

impl<T, R> FromRequest<AppState> for CsrfForm<T, R>
where
    T: DeserializeOwned + HasCsrf + Send,
    R: NeedsRole,
{
    type Rejection = WebError;

    async fn from_request(req: Request, state: &AppState) -> Result<Self, WebError> {
        let (parts, body) = req.into_parts();
        let user = CurrentUser::of_login(&parts.headers, state).await?;
        let header = parts
            .headers
            .get(CSRF_HEADER)
            .and_then(|v| v.to_str().ok())
            .map(str::to_owned);
        let Form(form) = Form::<T>::from_request(Request::from_parts(parts, body), state)
            .await
            .map_err(|e| {
                WebError::bad_request(format!("the form is not valid: {}", e.body_text()))
            })?;
        check_csrf(header.as_deref().unwrap_or(form.csrf()), &user.csrf_token)?;
        user.require::<R>()?;
        Ok(CsrfForm {
            user,
            form,
            role: PhantomData,
        })
    }
}
