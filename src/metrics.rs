//! Prometheus metrics at `/metrics`: requests and latencies by route template (the matched
//! path, so `/api/v1/sessions/{id}` is one series, not one per session), webhook attempts,
//! and, read from the database at scrape time, sessions by status, captures by source, frame
//! versions and webhook deliveries by status (they count the wizard and the API alike and
//! survive restarts).

use prometheus::{
    Encoder, HistogramOpts, HistogramVec, IntCounterVec, IntGauge, IntGaugeVec, Opts, Registry,
    TextEncoder,
};

use crate::store::{Store, StoreError};

#[derive(Debug, thiserror::Error)]
pub enum MetricsError {
    #[error("metrics: {0}")]
    Prometheus(#[from] prometheus::Error),
    #[error("metrics text: {0}")]
    Text(#[from] std::string::FromUtf8Error),
    #[error(transparent)]
    Store(#[from] StoreError),
}

/// The server's metrics; each server has its own registry (tests run several in one process).
pub struct Metrics {
    registry: Registry,
    requests: IntCounterVec,
    latency: HistogramVec,
    webhook_attempts: IntCounterVec,
    sessions: IntGaugeVec,
    captures: IntGaugeVec,
    frame_versions: IntGauge,
    deliveries: IntGaugeVec,
}

impl Metrics {
    pub fn new() -> Result<Self, prometheus::Error> {
        let registry = Registry::new_custom(Some("uframe".into()), None)?;
        let requests = IntCounterVec::new(
            Opts::new(
                "http_requests_total",
                "HTTP requests by route template and status",
            ),
            &["method", "route", "status"],
        )?;
        let latency = HistogramVec::new(
            HistogramOpts::new(
                "http_request_duration_seconds",
                "HTTP request latency by route template, seconds",
            )
            .buckets(vec![
                0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 10.0,
            ]),
            &["method", "route"],
        )?;
        let webhook_attempts = IntCounterVec::new(
            Opts::new(
                "webhook_attempts_total",
                "Webhook delivery attempts by outcome",
            ),
            &["outcome"],
        )?;
        let sessions = IntGaugeVec::new(
            Opts::new("sessions", "Calibration sessions by status"),
            &["status"],
        )?;
        let captures = IntGaugeVec::new(
            Opts::new("captures", "Captures by source (backend, manual)"),
            &["source"],
        )?;
        let frame_versions = IntGauge::new("frame_versions", "Accepted frame versions")?;
        let deliveries = IntGaugeVec::new(
            Opts::new("webhook_deliveries", "Webhook deliveries by status"),
            &["status"],
        )?;
        registry.register(Box::new(requests.clone()))?;
        registry.register(Box::new(latency.clone()))?;
        registry.register(Box::new(webhook_attempts.clone()))?;
        registry.register(Box::new(sessions.clone()))?;
        registry.register(Box::new(captures.clone()))?;
        registry.register(Box::new(frame_versions.clone()))?;
        registry.register(Box::new(deliveries.clone()))?;
        Ok(Self {
            registry,
            requests,
            latency,
            webhook_attempts,
            sessions,
            captures,
            frame_versions,
            deliveries,
        })
    }

    /// One finished request under its route template.
    pub fn request(&self, method: &str, route: &str, status: &str, seconds: f64) {
        self.latency
            .with_label_values(&[method, route])
            .observe(seconds);
        self.requests
            .with_label_values(&[method, route, status])
            .inc();
    }

    pub fn webhook_attempt(&self, outcome: &str) {
        self.webhook_attempts.with_label_values(&[outcome]).inc();
    }

    /// The text exposition, with the database totals refreshed.
    pub async fn render(&self, store: &Store) -> Result<String, MetricsError> {
        let totals = store.totals().await?;
        for (status, n) in &totals.sessions {
            self.sessions.with_label_values(&[status]).set(*n);
        }
        for (source, n) in &totals.captures {
            self.captures.with_label_values(&[source]).set(*n);
        }
        self.frame_versions.set(totals.frame_versions);
        for (status, n) in &totals.webhook_deliveries {
            self.deliveries.with_label_values(&[status]).set(*n);
        }
        let mut out = Vec::new();
        TextEncoder::new().encode(&self.registry.gather(), &mut out)?;
        Ok(String::from_utf8(out)?)
    }
}
