use sqlx::FromRow;

use super::{Store, StoreError, StoreResult};
use crate::kinds::{Role, Timestamp, TokenScope};

/// A machine token of the REST API, as an admin sees it (the token itself is never stored).
#[derive(Clone, Debug, FromRow)]
pub struct ApiToken {
    pub id: i64,
    pub name: String,
    pub scope: TokenScope,
    pub created_by: i64,
    pub created_by_name: String,
    pub created_at: Timestamp,
    pub revoked_at: Option<Timestamp>,
}

/// The caller behind a live (unrevoked) token: the token, and the admin who created it, on
/// whose behalf its captures and accepts are recorded.
#[derive(Clone, Debug, FromRow)]
pub struct TokenOwner {
    pub token_id: i64,
    pub token_name: String,
    pub scope: TokenScope,
    pub user_id: i64,
    pub user_name: String,
    pub role: Role,
}

impl Store {
    /// Stores a new token under the hash of its value.
    pub async fn create_api_token(
        &self,
        name: &str,
        scope: TokenScope,
        token_hash: &str,
        created_by: i64,
    ) -> StoreResult<i64> {
        let id = sqlx::query(
            "INSERT INTO api_tokens (name, scope, token_hash, created_by, created_at)
             VALUES (?, ?, ?, ?, ?)",
        )
        .bind(name)
        .bind(scope)
        .bind(token_hash)
        .bind(created_by)
        .bind(Timestamp::now())
        .execute(&self.pool)
        .await?
        .last_insert_rowid();
        Ok(id)
    }

    /// Every token, newest first, revoked ones included (they stay for the record).
    pub async fn api_tokens(&self) -> StoreResult<Vec<ApiToken>> {
        Ok(sqlx::query_as(
            "SELECT t.id, t.name, t.scope, t.created_by, u.name AS created_by_name,
                    t.created_at, t.revoked_at
             FROM api_tokens t JOIN users u ON u.id = t.created_by
             ORDER BY t.id DESC",
        )
        .fetch_all(&self.pool)
        .await?)
    }

    /// The live token with this hash and its owner.
    pub async fn api_token_owner(&self, token_hash: &str) -> StoreResult<Option<TokenOwner>> {
        Ok(sqlx::query_as(
            "SELECT t.id AS token_id, t.name AS token_name, t.scope, u.id AS user_id,
                    u.name AS user_name, u.role
             FROM api_tokens t JOIN users u ON u.id = t.created_by
             WHERE t.token_hash = ? AND t.revoked_at IS NULL",
        )
        .bind(token_hash)
        .fetch_optional(&self.pool)
        .await?)
    }

    /// Revokes a token for good; revoking it twice is a conflict.
    pub async fn revoke_api_token(&self, id: i64) -> StoreResult<()> {
        let changed =
            sqlx::query("UPDATE api_tokens SET revoked_at = ? WHERE id = ? AND revoked_at IS NULL")
                .bind(Timestamp::now())
                .bind(id)
                .execute(&self.pool)
                .await?
                .rows_affected();
        if changed == 0 {
            return Err(StoreError::Conflict(format!(
                "token {id} does not exist or is revoked already"
            )));
        }
        Ok(())
    }
}
