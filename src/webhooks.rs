//! Signed webhooks through an outbox. A background task turns every new frame version into a
//! `frame.accepted` event and every active frame older than `thresholds.max_frame_age_days`
//! into a `frame.due` event, and the first failed check of a version into a
//! `frame.check_failed` event (each once), queues one delivery per configured URL, and POSTs
//! due deliveries, retrying failures with exponential backoff. Everything lives in the
//! database, so nothing is lost across a restart: pending deliveries simply go on. It reads
//! `frame_versions` itself, so frames accepted in the wizard and through the API alike are
//! announced, without either of them knowing about webhooks.
//!
//! Each POST carries the JSON event, `X-Uframe-Event` (its type), `X-Uframe-Delivery` (the
//! delivery id, the same on every retry, for the receiver to de-duplicate) and
//! `X-Uframe-Signature: sha256=<hex of HMAC-SHA256(secret, body)>`.

use std::time::{Duration, Instant};

use hmac::{Hmac, Mac};
use serde::Serialize;
use sha2::Sha256;
use tokio::task::JoinHandle;

use std::sync::Arc;

use crate::config::Settings;
use crate::contract::{CheckView, FrameView, frame_document};
use crate::kinds::Timestamp;
use crate::metrics::Metrics;
use crate::store::{AttemptOutcome, DueDelivery, EventKind, Store, StoreError};

pub const SIGNATURE_HEADER: &str = "x-uframe-signature";
pub const EVENT_HEADER: &str = "x-uframe-event";
pub const DELIVERY_HEADER: &str = "x-uframe-delivery";

/// Work per tick, so one tick never takes long.
const BATCH: i64 = 50;

/// What a receiver gets.
#[derive(Serialize)]
struct Event<'a> {
    #[serde(rename = "type")]
    kind: EventKind,
    occurred_at: Timestamp,
    frame: &'a FrameView,
    /// For `frame.due`: the age limit that it passed, days.
    #[serde(skip_serializing_if = "Option::is_none")]
    max_age_days: Option<u32>,
    /// For `frame.check_failed`: the check that failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    check: Option<CheckView>,
}

/// `sha256=<hex>` of the body under the secret (`None` only for a key HMAC refuses, which
/// SHA-256's HMAC never does).
pub fn signature(secret: &str, body: &[u8]) -> Option<String> {
    let mut mac = Hmac::<Sha256>::new_from_slice(secret.as_bytes()).ok()?;
    mac.update(body);
    Some(format!(
        "sha256={}",
        hex::encode(mac.finalize().into_bytes())
    ))
}

/// What the dispatcher reads and writes.
#[derive(Clone)]
pub struct Outbox {
    pub store: Store,
    pub settings: Arc<Settings>,
    pub metrics: Arc<Metrics>,
}

#[derive(Debug, thiserror::Error)]
enum DispatchError {
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error("event: {0}")]
    Json(#[from] serde_json::Error),
    #[error("frame {0} no longer exists")]
    NoFrame(i64),
}

/// Starts the dispatcher; none when no webhook is configured.
pub fn spawn(state: Outbox) -> Option<JoinHandle<()>> {
    if state.settings.webhooks.is_empty() {
        return None;
    }
    let client = match reqwest::Client::builder()
        .timeout(Duration::from_millis(
            state.settings.webhook_retry.timeout_ms,
        ))
        .build()
    {
        Ok(client) => client,
        Err(e) => {
            tracing::error!(error = %e, "webhooks disabled: no HTTP client");
            return None;
        }
    };
    Some(tokio::spawn(async move {
        let interval = Duration::from_millis(state.settings.webhook_retry.poll_interval_ms);
        loop {
            if let Err(e) = tick(&state, &client).await {
                tracing::warn!(error = %e, "webhook outbox");
            }
            tokio::time::sleep(interval).await;
        }
    }))
}

async fn tick(state: &Outbox, client: &reqwest::Client) -> Result<(), DispatchError> {
    let urls: Vec<String> = state
        .settings
        .webhooks
        .iter()
        .map(|w| w.url.clone())
        .collect();
    for id in state.store.versions_without_accepted_event(BATCH).await? {
        enqueue(state, EventKind::FrameAccepted, id, Extra::None, &urls).await?;
    }
    let max_age_days = state.settings.thresholds.max_frame_age_days;
    let due_before = Timestamp::now() - chrono::Duration::days(i64::from(max_age_days));
    for id in state
        .store
        .due_versions_without_event(due_before, BATCH)
        .await?
    {
        enqueue(
            state,
            EventKind::FrameDue,
            id,
            Extra::MaxAge(max_age_days),
            &urls,
        )
        .await?;
    }
    for check in state.store.failed_checks_without_event(BATCH).await? {
        let extra = Extra::Check(Box::new(CheckView::from(&check)));
        enqueue(
            state,
            EventKind::FrameCheckFailed,
            check.frame_version_id,
            extra,
            &urls,
        )
        .await?;
    }
    for delivery in state.store.due_deliveries(BATCH).await? {
        deliver(state, client, &delivery).await?;
    }
    Ok(())
}

/// What an event carries beside the frame.
enum Extra {
    None,
    MaxAge(u32),
    Check(Box<CheckView>),
}

async fn enqueue(
    state: &Outbox,
    kind: EventKind,
    frame_id: i64,
    extra: Extra,
    urls: &[String],
) -> Result<(), DispatchError> {
    let frame = frame_document(&state.store, frame_id)
        .await?
        .ok_or(DispatchError::NoFrame(frame_id))?;
    let (max_age_days, check) = match extra {
        Extra::None => (None, None),
        Extra::MaxAge(days) => (Some(days), None),
        Extra::Check(check) => (None, Some(*check)),
    };
    let event = Event {
        kind,
        occurred_at: Timestamp::now(),
        frame: &frame,
        max_age_days,
        check,
    };
    let payload = serde_json::to_string(&event)?;
    state
        .store
        .enqueue_event(kind, frame_id, &payload, urls)
        .await?;
    Ok(())
}

async fn deliver(
    state: &Outbox,
    client: &reqwest::Client,
    delivery: &DueDelivery,
) -> Result<(), DispatchError> {
    let retry = &state.settings.webhook_retry;
    let attempt = u32::try_from(delivery.attempts + 1).unwrap_or(u32::MAX);
    let Some(hook) = state
        .settings
        .webhooks
        .iter()
        .find(|w| w.url == delivery.url)
    else {
        let outcome = AttemptOutcome {
            http_status: None,
            error: Some("this URL is no longer configured"),
            duration_ms: 0,
            delivered: false,
            retry_at: None,
        };
        state.metrics.webhook_attempt("dropped");
        return Ok(state.store.record_attempt(delivery.id, &outcome).await?);
    };
    let Some(signed) = signature(hook.secret.expose(), delivery.payload_json.as_bytes()) else {
        return Ok(());
    };
    let started = Instant::now();
    let sent = client
        .post(&delivery.url)
        .header(reqwest::header::CONTENT_TYPE, "application/json")
        .header(EVENT_HEADER, delivery.kind.as_str())
        .header(DELIVERY_HEADER, delivery.id.to_string())
        .header(SIGNATURE_HEADER, signed)
        .body(delivery.payload_json.clone())
        .send()
        .await;
    let duration_ms = i64::try_from(started.elapsed().as_millis()).unwrap_or(i64::MAX);
    let (http_status, error) = match &sent {
        Ok(response) if response.status().is_success() => (Some(response.status().as_u16()), None),
        Ok(response) => (
            Some(response.status().as_u16()),
            Some(format!("the receiver answered {}", response.status())),
        ),
        Err(e) => (None, Some(format!("not delivered: {e}"))),
    };
    let delivered = error.is_none();
    let retry_at = (!delivered && attempt < retry.max_attempts).then(|| {
        Timestamp::now()
            + chrono::Duration::from_std(retry.delay(attempt)).unwrap_or(chrono::Duration::MAX)
    });
    state.metrics.webhook_attempt(match (delivered, retry_at) {
        (true, _) => "delivered",
        (false, Some(_)) => "retry",
        (false, None) => "failed",
    });
    let outcome = AttemptOutcome {
        http_status,
        error: error.as_deref(),
        duration_ms,
        delivered,
        retry_at,
    };
    state.store.record_attempt(delivery.id, &outcome).await?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_signature_is_hmac_sha256_of_the_body() {
        // RFC 4231 test case 2.
        assert_eq!(
            signature("Jefe", b"what do ya want for nothing?").as_deref(),
            Some("sha256=5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843")
        );
    }
}
