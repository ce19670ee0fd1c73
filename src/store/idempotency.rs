use super::{Store, StoreResult};
use crate::kinds::Timestamp;

/// What an `Idempotency-Key` found when it was claimed.
#[derive(Clone, Debug, PartialEq)]
pub enum IdempotencyClaim {
    /// First use of the key: run the request, then [`Store::finish_idempotent`].
    New(i64),
    /// The first request with this key is still running.
    InFlight,
    /// The key was used for a different request body.
    Mismatch,
    /// The key's stored answer, to replay.
    Done(StoredResponse),
}

#[derive(Clone, Debug, PartialEq)]
pub struct StoredResponse {
    pub status: u16,
    pub content_type: Option<String>,
    pub body: Vec<u8>,
}

/// Keys are kept this long; a retry comes within minutes, not days.
const KEEP_HOURS: i64 = 24;

impl Store {
    /// Claims `key` for (principal, route), or tells what it already holds.
    pub async fn claim_idempotency_key(
        &self,
        principal: &str,
        key: &str,
        route: &str,
        request_hash: &str,
    ) -> StoreResult<IdempotencyClaim> {
        let expired = Timestamp::now() - chrono::Duration::hours(KEEP_HOURS);
        sqlx::query("DELETE FROM idempotency_keys WHERE created_at < ?")
            .bind(expired)
            .execute(&self.pool)
            .await?;
        let inserted = sqlx::query(
            "INSERT INTO idempotency_keys (principal, key, route, request_hash, created_at)
             VALUES (?, ?, ?, ?, ?) ON CONFLICT DO NOTHING",
        )
        .bind(principal)
        .bind(key)
        .bind(route)
        .bind(request_hash)
        .bind(Timestamp::now())
        .execute(&self.pool)
        .await?;
        if inserted.rows_affected() == 1 {
            return Ok(IdempotencyClaim::New(inserted.last_insert_rowid()));
        }
        let (hash, status, content_type, body): (
            String,
            Option<i64>,
            Option<String>,
            Option<Vec<u8>>,
        ) = sqlx::query_as(
            "SELECT request_hash, status, content_type, body FROM idempotency_keys
             WHERE principal = ? AND key = ? AND route = ?",
        )
        .bind(principal)
        .bind(key)
        .bind(route)
        .fetch_one(&self.pool)
        .await?;
        Ok(match status {
            _ if hash != request_hash => IdempotencyClaim::Mismatch,
            None => IdempotencyClaim::InFlight,
            Some(status) => IdempotencyClaim::Done(StoredResponse {
                status: u16::try_from(status).unwrap_or(500),
                content_type,
                body: body.unwrap_or_default(),
            }),
        })
    }

    /// Keeps the answer of a claimed key.
    pub async fn finish_idempotent(&self, id: i64, response: &StoredResponse) -> StoreResult<()> {
        sqlx::query(
            "UPDATE idempotency_keys SET status = ?, content_type = ?, body = ? WHERE id = ?",
        )
        .bind(i64::from(response.status))
        .bind(&response.content_type)
        .bind(&response.body)
        .bind(id)
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    /// Frees a claimed key whose request failed on the server's side, so a retry runs again.
    pub async fn release_idempotency_key(&self, id: i64) -> StoreResult<()> {
        sqlx::query("DELETE FROM idempotency_keys WHERE id = ?")
            .bind(id)
            .execute(&self.pool)
            .await?;
        Ok(())
    }
}
