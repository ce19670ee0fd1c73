use super::{Store, StoreResult};
use crate::kinds::Timestamp;

/// What an `Idempotency-Key` found when it was claimed.
#[derive(Clone, Debug, PartialEq)]
pub enum IdempotencyClaim {
    /// First use of the key: run the request, then [`Store::finish_idempotent`].
    New(i64),
    /// The first request with this key is still running (claimed less than a lease ago).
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
    /// Claims `key` for (principal, route), or tells what it already holds. A claim without
    /// an answer older than `lease` belongs to a request that is gone (the process was killed
    /// while it ran): it is dropped, so this retry takes the key over.
    pub async fn claim_idempotency_key(
        &self,
        principal: &str,
        key: &str,
        route: &str,
        request_hash: &str,
        lease: chrono::Duration,
    ) -> StoreResult<IdempotencyClaim> {
        let now = Timestamp::now();
        sqlx::query(
            "DELETE FROM idempotency_keys
             WHERE created_at < ? OR (status IS NULL AND created_at < ?)",
        )
        .bind(now - chrono::Duration::hours(KEEP_HOURS))
        .bind(now - lease)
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
        .bind(now)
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

    /// Frees a claimed key whose request failed on the server's side or ended without an
    /// answer, so a retry runs again. A key that already holds its answer is kept.
    pub async fn release_idempotency_key(&self, id: i64) -> StoreResult<()> {
        sqlx::query("DELETE FROM idempotency_keys WHERE id = ? AND status IS NULL")
            .bind(id)
            .execute(&self.pool)
            .await?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LEASE: chrono::Duration = chrono::Duration::minutes(2);

    async fn store() -> (tempfile::TempDir, Store) {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(&dir.path().join("keys.db")).await.unwrap();
        (dir, store)
    }

    async fn claim(store: &Store, lease: chrono::Duration) -> IdempotencyClaim {
        store
            .claim_idempotency_key("token", "k-1", "POST /x", "body", lease)
            .await
            .unwrap()
    }

    #[tokio::test]
    async fn a_claim_within_its_lease_is_in_flight() {
        let (_dir, store) = store().await;
        assert!(matches!(
            claim(&store, LEASE).await,
            IdempotencyClaim::New(_)
        ));
        assert_eq!(claim(&store, LEASE).await, IdempotencyClaim::InFlight);
    }

    #[tokio::test]
    async fn a_stale_claim_past_its_lease_is_taken_over_by_a_retry() {
        let (_dir, store) = store().await;
        let IdempotencyClaim::New(first) = claim(&store, LEASE).await else {
            panic!("the first claim is new");
        };
        // As left by a process killed while its request ran: claimed three minutes ago.
        sqlx::query("UPDATE idempotency_keys SET created_at = ? WHERE id = ?")
            .bind(Timestamp::now() - chrono::Duration::minutes(3))
            .bind(first)
            .execute(&store.pool)
            .await
            .unwrap();
        assert!(
            matches!(claim(&store, LEASE).await, IdempotencyClaim::New(_)),
            "the retry takes the key over"
        );
    }

    #[tokio::test]
    async fn a_kept_answer_outlives_the_lease_and_is_never_released() {
        let (_dir, store) = store().await;
        let IdempotencyClaim::New(id) = claim(&store, LEASE).await else {
            panic!("the first claim is new");
        };
        let answer = StoredResponse {
            status: 201,
            content_type: None,
            body: b"{}".to_vec(),
        };
        store.finish_idempotent(id, &answer).await.unwrap();
        store.release_idempotency_key(id).await.unwrap();
        assert_eq!(
            claim(&store, chrono::Duration::zero()).await,
            IdempotencyClaim::Done(answer)
        );
    }
}
