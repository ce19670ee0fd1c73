//! The webhook outbox: events (frame accepted, frame due), one delivery per event and URL,
//! and every attempt. The dispatcher in `api::webhooks` drives it; everything it needs to go
//! on after a restart is here.

use sqlx::FromRow;

use super::{Store, StoreResult};
use crate::kinds::Timestamp;

/// What a webhook announces, stored and sent (`X-Uframe-Event`) by its dotted name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, sqlx::Type)]
pub enum EventKind {
    #[serde(rename = "frame.accepted")]
    #[sqlx(rename = "frame.accepted")]
    FrameAccepted,
    #[serde(rename = "frame.due")]
    #[sqlx(rename = "frame.due")]
    FrameDue,
    /// A check of the version failed (announced once per version, with its first failure).
    #[serde(rename = "frame.check_failed")]
    #[sqlx(rename = "frame.check_failed")]
    FrameCheckFailed,
}

impl EventKind {
    pub fn as_str(&self) -> &'static str {
        match self {
            EventKind::FrameAccepted => "frame.accepted",
            EventKind::FrameDue => "frame.due",
            EventKind::FrameCheckFailed => "frame.check_failed",
        }
    }
}

/// Where a delivery stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, sqlx::Type)]
#[serde(rename_all = "snake_case")]
#[sqlx(rename_all = "snake_case")]
pub enum DeliveryStatus {
    /// Waiting for its next attempt.
    Pending,
    /// Answered with a 2xx.
    Delivered,
    /// Given up after the last retry.
    Failed,
}

/// A delivery whose next attempt is due, with what to send.
#[derive(Clone, Debug, FromRow)]
pub struct DueDelivery {
    pub id: i64,
    pub event_id: i64,
    pub kind: EventKind,
    pub url: String,
    pub attempts: i64,
    pub payload_json: String,
}

/// A delivery with its attempts, for the admin's view.
#[derive(Clone, Debug, FromRow)]
pub struct DeliveryRow {
    pub id: i64,
    pub event_id: i64,
    pub kind: EventKind,
    pub frame_version_id: i64,
    pub url: String,
    pub status: DeliveryStatus,
    pub attempts: i64,
    pub next_attempt_at: Timestamp,
    pub last_error: Option<String>,
    pub created_at: Timestamp,
    pub delivered_at: Option<Timestamp>,
}

#[derive(Clone, Debug, FromRow)]
pub struct AttemptRow {
    pub delivery_id: i64,
    pub attempted_at: Timestamp,
    pub http_status: Option<i64>,
    pub error: Option<String>,
    pub duration_ms: i64,
}

/// What one attempt gave.
pub struct AttemptOutcome<'a> {
    pub http_status: Option<u16>,
    pub error: Option<&'a str>,
    pub duration_ms: i64,
    /// Delivered (a 2xx answer).
    pub delivered: bool,
    /// When to try again if not delivered; `None` gives up.
    pub retry_at: Option<Timestamp>,
}

impl Store {
    /// Frame versions that have no `frame.accepted` event yet, oldest first.
    pub async fn versions_without_accepted_event(&self, limit: i64) -> StoreResult<Vec<i64>> {
        let ids: Vec<(i64,)> = sqlx::query_as(
            "SELECT f.id FROM frame_versions f
             WHERE NOT EXISTS (SELECT 1 FROM webhook_events e
                               WHERE e.kind = 'frame.accepted' AND e.frame_version_id = f.id)
             ORDER BY f.id LIMIT ?",
        )
        .bind(limit)
        .fetch_all(&self.pool)
        .await?;
        Ok(ids.into_iter().map(|(id,)| id).collect())
    }

    /// Active frame versions accepted before `accepted_before` that have no `frame.due` event.
    pub async fn due_versions_without_event(
        &self,
        accepted_before: Timestamp,
        limit: i64,
    ) -> StoreResult<Vec<i64>> {
        let ids: Vec<(i64,)> = sqlx::query_as(
            "SELECT f.id FROM frame_versions f
             WHERE f.accepted_at < ?
               AND f.version = (SELECT MAX(g.version) FROM frame_versions g
                                WHERE g.robot = f.robot AND g.station = f.station
                                  AND g.frame_name = f.frame_name)
               AND NOT EXISTS (SELECT 1 FROM webhook_events e
                               WHERE e.kind = 'frame.due' AND e.frame_version_id = f.id)
             ORDER BY f.id LIMIT ?",
        )
        .bind(accepted_before)
        .bind(limit)
        .fetch_all(&self.pool)
        .await?;
        Ok(ids.into_iter().map(|(id,)| id).collect())
    }

    /// Records an event and queues one delivery per URL, in one transaction; an event that
    /// exists already is left as it is.
    pub async fn enqueue_event(
        &self,
        kind: EventKind,
        frame_version_id: i64,
        payload_json: &str,
        urls: &[String],
    ) -> StoreResult<()> {
        let at = Timestamp::now();
        let mut tx = self.pool.begin().await?;
        let inserted = sqlx::query(
            "INSERT INTO webhook_events (kind, frame_version_id, payload_json, created_at)
             VALUES (?, ?, ?, ?) ON CONFLICT DO NOTHING",
        )
        .bind(kind)
        .bind(frame_version_id)
        .bind(payload_json)
        .bind(at)
        .execute(&mut *tx)
        .await?;
        if inserted.rows_affected() == 1 {
            let event_id = inserted.last_insert_rowid();
            for url in urls {
                sqlx::query(
                    "INSERT INTO webhook_deliveries
                        (event_id, url, status, next_attempt_at, created_at)
                     VALUES (?, ?, 'pending', ?, ?)",
                )
                .bind(event_id)
                .bind(url)
                .bind(at)
                .bind(at)
                .execute(&mut *tx)
                .await?;
            }
        }
        tx.commit().await?;
        Ok(())
    }

    /// Pending deliveries whose next attempt is due now.
    pub async fn due_deliveries(&self, limit: i64) -> StoreResult<Vec<DueDelivery>> {
        Ok(sqlx::query_as(
            "SELECT d.id, d.event_id, e.kind, d.url, d.attempts, e.payload_json
             FROM webhook_deliveries d JOIN webhook_events e ON e.id = d.event_id
             WHERE d.status = 'pending' AND d.next_attempt_at <= ?
             ORDER BY d.next_attempt_at, d.id LIMIT ?",
        )
        .bind(Timestamp::now())
        .bind(limit)
        .fetch_all(&self.pool)
        .await?)
    }

    /// Records an attempt and moves the delivery on: delivered, retried later, or failed.
    pub async fn record_attempt(
        &self,
        delivery_id: i64,
        outcome: &AttemptOutcome<'_>,
    ) -> StoreResult<()> {
        let at = Timestamp::now();
        let mut tx = self.pool.begin().await?;
        sqlx::query(
            "INSERT INTO webhook_attempts
                (delivery_id, attempted_at, http_status, error, duration_ms)
             VALUES (?, ?, ?, ?, ?)",
        )
        .bind(delivery_id)
        .bind(at)
        .bind(outcome.http_status.map(i64::from))
        .bind(outcome.error)
        .bind(outcome.duration_ms)
        .execute(&mut *tx)
        .await?;
        let (status, next) = match (outcome.delivered, outcome.retry_at) {
            (true, _) => (DeliveryStatus::Delivered, at),
            (false, Some(retry)) => (DeliveryStatus::Pending, retry),
            (false, None) => (DeliveryStatus::Failed, at),
        };
        sqlx::query(
            "UPDATE webhook_deliveries
             SET status = ?, attempts = attempts + 1, next_attempt_at = ?, last_error = ?,
                 delivered_at = CASE WHEN ? = 'delivered' THEN ? ELSE NULL END
             WHERE id = ?",
        )
        .bind(status)
        .bind(next)
        .bind(outcome.error)
        .bind(status)
        .bind(at)
        .bind(delivery_id)
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(())
    }

    /// The newest deliveries with their attempts, for the admin.
    pub async fn webhook_deliveries(
        &self,
        limit: i64,
    ) -> StoreResult<(Vec<DeliveryRow>, Vec<AttemptRow>)> {
        let deliveries: Vec<DeliveryRow> = sqlx::query_as(
            "SELECT d.id, d.event_id, e.kind, e.frame_version_id, d.url, d.status, d.attempts,
                    d.next_attempt_at, d.last_error, d.created_at, d.delivered_at
             FROM webhook_deliveries d JOIN webhook_events e ON e.id = d.event_id
             ORDER BY d.id DESC LIMIT ?",
        )
        .bind(limit)
        .fetch_all(&self.pool)
        .await?;
        let oldest = deliveries.last().map_or(0, |d| d.id);
        let attempts: Vec<AttemptRow> = sqlx::query_as(
            "SELECT delivery_id, attempted_at, http_status, error, duration_ms
             FROM webhook_attempts WHERE delivery_id >= ? ORDER BY id",
        )
        .bind(oldest)
        .fetch_all(&self.pool)
        .await?;
        Ok((deliveries, attempts))
    }
}
