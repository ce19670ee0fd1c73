//! Settings of the REST API's outside connections: signed webhooks and their retries.

use serde::Deserialize;

use super::{ConfigError, Secret, invalid};

/// A receiver of events (`[[webhooks]]`): every event is POSTed to `url` as JSON, signed with
/// HMAC-SHA256 under `secret` in `X-Uframe-Signature: sha256=<hex>`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WebhookSettings {
    pub url: String,
    pub secret: Secret,
}

/// How failed deliveries are retried (`[webhook_retry]`): the n-th retry waits
/// `first_delay_ms · 2^(n−1)`, at most `max_delay_ms`; after `max_attempts` it gives up.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct WebhookRetry {
    pub max_attempts: u32,
    pub first_delay_ms: u64,
    pub max_delay_ms: u64,
    /// How often the outbox is looked at, ms.
    pub poll_interval_ms: u64,
    /// One attempt's time limit, ms.
    pub timeout_ms: u64,
}

impl Default for WebhookRetry {
    /// Twelve attempts over about an hour and a half: long enough for a receiver's restart or
    /// a network outage on the line.
    fn default() -> Self {
        Self {
            max_attempts: 12,
            first_delay_ms: 2_000,
            max_delay_ms: 30 * 60 * 1000,
            poll_interval_ms: 1_000,
            timeout_ms: 10_000,
        }
    }
}

impl WebhookRetry {
    /// The wait before retry number `attempts` (1 after the first failure).
    pub fn delay(&self, attempts: u32) -> std::time::Duration {
        let factor = 2u64.saturating_pow(attempts.saturating_sub(1));
        std::time::Duration::from_millis(
            self.first_delay_ms
                .saturating_mul(factor)
                .min(self.max_delay_ms),
        )
    }
}

pub(super) fn validate(
    webhooks: &[WebhookSettings],
    retry: &WebhookRetry,
) -> Result<(), ConfigError> {
    for hook in webhooks {
        if !(hook.url.starts_with("http://") || hook.url.starts_with("https://")) {
            return Err(invalid(
                "webhooks.url",
                format!("{:?} must start with http:// or https://", hook.url),
            ));
        }
        if hook.secret.expose().len() < 16 {
            return Err(invalid(
                "webhooks.secret",
                format!("the secret for {} needs at least 16 characters", hook.url),
            ));
        }
    }
    if retry.max_attempts == 0 || retry.poll_interval_ms == 0 || retry.timeout_ms == 0 {
        return Err(invalid(
            "webhook_retry",
            "max_attempts, poll_interval_ms and timeout_ms must be positive",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_delay_doubles_up_to_its_limit() {
        let retry = WebhookRetry {
            first_delay_ms: 100,
            max_delay_ms: 350,
            ..WebhookRetry::default()
        };
        let ms: Vec<u128> = (1..=4).map(|n| retry.delay(n).as_millis()).collect();
        assert_eq!(ms, [100, 200, 350, 350]);
    }
}
