use chrono::Duration;
use sqlx::FromRow;

use super::{Store, StoreResult};
use crate::kinds::{Role, Timestamp};

/// A signed-in browser: the user behind a session cookie and the session's CSRF token.
#[derive(Clone, Debug, FromRow)]
pub struct Login {
    pub user_id: i64,
    pub user_name: String,
    pub role: Role,
    pub csrf_token: String,
}

impl Store {
    /// Stores a new session under the hash of its cookie token (the token itself is never
    /// stored, so a copy of the database cannot sign anybody in).
    pub async fn create_login(
        &self,
        token_hash: &str,
        user_id: i64,
        csrf_token: &str,
        lifetime: Duration,
    ) -> StoreResult<()> {
        sqlx::query(
            "INSERT INTO auth_sessions (token_hash, user_id, csrf_token, created_at, expires_at)
             VALUES (?, ?, ?, ?, ?)",
        )
        .bind(token_hash)
        .bind(user_id)
        .bind(csrf_token)
        .bind(Timestamp::now())
        .bind(Timestamp::now() + lifetime)
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    /// The live (unexpired) session for a token hash.
    pub async fn login(&self, token_hash: &str) -> StoreResult<Option<Login>> {
        Ok(sqlx::query_as(
            "SELECT s.user_id, u.name AS user_name, u.role, s.csrf_token
             FROM auth_sessions s JOIN users u ON u.id = s.user_id
             WHERE s.token_hash = ? AND s.expires_at > ?",
        )
        .bind(token_hash)
        .bind(Timestamp::now())
        .fetch_optional(&self.pool)
        .await?)
    }

    /// Signs out: the session and every expired one go.
    pub async fn delete_login(&self, token_hash: &str) -> StoreResult<()> {
        sqlx::query("DELETE FROM auth_sessions WHERE token_hash = ? OR expires_at <= ?")
            .bind(token_hash)
            .bind(Timestamp::now())
            .execute(&self.pool)
            .await?;
        Ok(())
    }
}
