//! Issuing API tokens, for the admin page and `uframe admin create-token` alike: a long random
//! value shown once, stored only as its SHA-256.

use crate::failure::{Failure, FailureKind};
use crate::store::{Store, StoreError};
use crate::text::{TextProblem, check_text};

use super::{TokenCache, TokenScope, random_token, token_hash};

/// Prefixed so a leaked token is recognisable in logs and secret scanners.
const PREFIX: &str = "uft_";

#[derive(Debug, thiserror::Error)]
pub enum TokenError {
    #[error("the token name {0}: use 1 to 60 characters, e.g. mes-line-3")]
    BadName(TextProblem),
    #[error(transparent)]
    Store(#[from] StoreError),
}

impl Failure for TokenError {
    fn failure(&self) -> (FailureKind, &'static str) {
        match self {
            TokenError::BadName(_) => (FailureKind::BadRequest, "bad_token_name"),
            TokenError::Store(store) => store.failure(),
        }
    }
}

/// A new token: its id and the secret value, which nobody can read again.
pub struct IssuedToken {
    pub id: i64,
    pub token: String,
}

pub async fn issue_api_token(
    store: &Store,
    name: &str,
    scope: TokenScope,
    created_by: i64,
) -> Result<IssuedToken, TokenError> {
    let name = check_text(name, 60).map_err(TokenError::BadName)?;
    let token = format!("{PREFIX}{}", random_token());
    let id = store
        .create_api_token(name, scope, &token_hash(&token), created_by)
        .await?;
    tracing::info!(token_id = id, name, %scope, "API token created");
    Ok(IssuedToken { id, token })
}

/// Revokes a token for good and forgets it in `cache` at once, so its next request is refused;
/// revoking it twice is a conflict.
pub async fn revoke_api_token(
    store: &Store,
    cache: &TokenCache,
    id: i64,
) -> Result<(), TokenError> {
    store.revoke_api_token(id).await?;
    cache.forget_token(id);
    tracing::info!(token_id = id, "API token revoked");
    Ok(())
}
