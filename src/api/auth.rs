//! Who calls the API. A machine sends `Authorization: Bearer <token>` (created by an admin,
//! stored hashed); the UI's own calls send the browser's session cookie, and for anything but
//! GET also the session's CSRF token in `X-CSRF-Token`, so another site cannot post with the
//! cookie. Handlers take [`Reader`], [`Writer`], [`Supervisor`] or [`Admin`], so no route forgets the
//! check; the login lookup, the CSRF comparison and the role check are the gateway's, shared
//! with the pages.

use axum::extract::FromRequestParts;
use axum::http::request::Parts;
use axum::http::{Method, header};
use axum_extra::extract::cookie::CookieJar;

use super::error::ApiError;
use crate::auth::token_hash;
use crate::gateway::{
    AccessError, AppState, CSRF_HEADER, CurrentUser, LOGIN_COOKIE, check_csrf, require_role,
};
use crate::kinds::{Role, TokenScope};

/// The caller: the user on whose behalf captures and accepts are recorded (a token acts for
/// the admin who created it) and what the credential allows.
#[derive(Clone, Debug)]
pub struct Caller {
    pub user_id: i64,
    pub name: String,
    pub scope: TokenScope,
    pub role: Role,
}

impl Caller {
    /// A change made by this caller. A machine holds no screen that could be stale, so its
    /// changes are not checked against a session revision; the pages' forms are.
    pub fn edit(&self) -> crate::session::Edit {
        crate::session::Edit {
            by: self.user_id,
            role: self.role,
            seen: None,
        }
    }
}

/// The credential of a request, hashed: what an `Idempotency-Key` is bound to.
pub fn credential_hash(parts: &axum::http::HeaderMap) -> Option<String> {
    bearer(parts)
        .map(|t| format!("token:{}", token_hash(t)))
        .or_else(|| {
            CookieJar::from_headers(parts)
                .get(LOGIN_COOKIE)
                .map(|c| format!("cookie:{}", token_hash(c.value())))
        })
}

fn bearer(headers: &axum::http::HeaderMap) -> Option<&str> {
    let value = headers.get(header::AUTHORIZATION)?.to_str().ok()?;
    let (scheme, token) = value.split_once(' ')?;
    scheme.eq_ignore_ascii_case("bearer").then(|| token.trim())
}

impl FromRequestParts<AppState> for Caller {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &AppState) -> Result<Self, ApiError> {
        // Checked already in this request, by the Idempotency-Key layer.
        if let Some(caller) = parts.extensions.get::<Caller>() {
            return Ok(caller.clone());
        }
        if parts.headers.contains_key(header::AUTHORIZATION) {
            let token = bearer(&parts.headers).ok_or(AccessError::SignInNeeded)?;
            let owner = state
                .tokens
                .owner(&state.store, &token_hash(token))
                .await?
                .ok_or(AccessError::SignInNeeded)?;
            return Ok(Caller {
                user_id: owner.user_id,
                name: format!("token {}", owner.token_name),
                scope: owner.scope,
                role: owner.role,
            });
        }
        let user = CurrentUser::of_login(&parts.headers, state).await?;
        if !matches!(parts.method, Method::GET | Method::HEAD) {
            let given = parts
                .headers
                .get(CSRF_HEADER)
                .and_then(|v| v.to_str().ok())
                .unwrap_or_default();
            check_csrf(given, &user.csrf_token)?;
        }
        Ok(Caller {
            user_id: user.id,
            name: user.name,
            scope: TokenScope::Write,
            role: user.role,
        })
    }
}

/// Any valid credential.
pub struct Reader(pub Caller);

/// A write token, or a signed-in user (operators run calibrations).
pub struct Writer(pub Caller);

/// An admin signed in, or a write token (tokens are created by admins only).
pub struct Admin;

/// A supervisor or admin signed in, or a token: the supervisor's figures.
pub struct Supervisor;

impl FromRequestParts<AppState> for Reader {
    type Rejection = ApiError;
    async fn from_request_parts(parts: &mut Parts, state: &AppState) -> Result<Self, ApiError> {
        Ok(Reader(Caller::from_request_parts(parts, state).await?))
    }
}

impl FromRequestParts<AppState> for Writer {
    type Rejection = ApiError;
    async fn from_request_parts(parts: &mut Parts, state: &AppState) -> Result<Self, ApiError> {
        let caller = Caller::from_request_parts(parts, state).await?;
        if caller.scope < TokenScope::Write {
            return Err(AccessError::ReadScope.into());
        }
        Ok(Writer(caller))
    }
}

impl FromRequestParts<AppState> for Admin {
    type Rejection = ApiError;
    async fn from_request_parts(parts: &mut Parts, state: &AppState) -> Result<Self, ApiError> {
        let Writer(caller) = Writer::from_request_parts(parts, state).await?;
        require_role(&caller.name, caller.role, Role::Admin)?;
        Ok(Admin)
    }
}

impl FromRequestParts<AppState> for Supervisor {
    type Rejection = ApiError;
    async fn from_request_parts(parts: &mut Parts, state: &AppState) -> Result<Self, ApiError> {
        let Reader(caller) = Reader::from_request_parts(parts, state).await?;
        require_role(&caller.name, caller.role, Role::Supervisor)?;
        Ok(Supervisor)
    }
}

/// An API token of any scope, never a signed-in browser: what machines read (`/metrics`).
pub struct Machine;

impl FromRequestParts<AppState> for Machine {
    type Rejection = ApiError;
    async fn from_request_parts(parts: &mut Parts, state: &AppState) -> Result<Self, ApiError> {
        if bearer(&parts.headers).is_none() {
            return Err(AccessError::TokenNeeded.into());
        }
        Reader::from_request_parts(parts, state).await?;
        Ok(Machine)
    }
}
