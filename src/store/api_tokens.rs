use sqlx::FromRow;

use super::{Store, StoreError, StoreResult, now, parse_enum};
use crate::kinds::{Role, TokenScope};

/// A machine token of the REST API, as an admin sees it (the token itself is never stored).
#[derive(Clone, Debug)]
pub struct ApiToken {
    pub id: i64,
    pub name: String,
    pub scope: TokenScope,
    pub created_by: i64,
    pub created_by_name: String,
    pub created_at: String,
    pub revoked_at: Option<String>,
}

/// The caller behind a live (unrevoked) token: the token, and the admin who created it, on
/// whose behalf its captures and accepts are recorded.
#[derive(Clone, Debug)]
pub struct TokenOwner {
    pub token_id: i64,
    pub token_name: String,
    pub scope: TokenScope,
    pub user_id: i64,
    pub user_name: String,
    pub role: Role,
}

#[derive(FromRow)]
struct ApiTokenRow {
    id: i64,
    name: String,
    scope: String,
    created_by: i64,
    created_by_name: String,
    created_at: String,
    revoked_at: Option<String>,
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
        .bind(scope.as_str())
        .bind(token_hash)
        .bind(created_by)
        .bind(now())
        .execute(&self.pool)
        .await?
        .last_insert_rowid();
        Ok(id)
    }

    /// Every token, newest first, revoked ones included (they stay for the record).
    pub async fn api_tokens(&self) -> StoreResult<Vec<ApiToken>> {
        let rows: Vec<ApiTokenRow> = sqlx::query_as(
            "SELECT t.id, t.name, t.scope, t.created_by, u.name AS created_by_name,
                    t.created_at, t.revoked_at
             FROM api_tokens t JOIN users u ON u.id = t.created_by
             ORDER BY t.id DESC",
        )
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter()
            .map(|r| {
                Ok(ApiToken {
                    scope: parse_enum("api_tokens.scope", &r.scope)?,
                    id: r.id,
                    name: r.name,
                    created_by: r.created_by,
                    created_by_name: r.created_by_name,
                    created_at: r.created_at,
                    revoked_at: r.revoked_at,
                })
            })
            .collect()
    }

    /// The live token with this hash and its owner.
    pub async fn api_token_owner(&self, token_hash: &str) -> StoreResult<Option<TokenOwner>> {
        let row: Option<(i64, String, String, i64, String, String)> = sqlx::query_as(
            "SELECT t.id, t.name, t.scope, u.id, u.name, u.role
             FROM api_tokens t JOIN users u ON u.id = t.created_by
             WHERE t.token_hash = ? AND t.revoked_at IS NULL",
        )
        .bind(token_hash)
        .fetch_optional(&self.pool)
        .await?;
        row.map(|(token_id, token_name, scope, user_id, user_name, role)| {
            Ok(TokenOwner {
                token_id,
                token_name,
                scope: parse_enum("api_tokens.scope", &scope)?,
                user_id,
                user_name,
                role: parse_enum("users.role", &role)?,
            })
        })
        .transpose()
    }

    /// Revokes a token for good; revoking it twice is a conflict.
    pub async fn revoke_api_token(&self, id: i64) -> StoreResult<()> {
        let changed =
            sqlx::query("UPDATE api_tokens SET revoked_at = ? WHERE id = ? AND revoked_at IS NULL")
                .bind(now())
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
