//! The row counts `/metrics` reports: read at scrape time, so they cover the wizard and the
//! API alike and survive restarts.

use super::{Store, StoreResult};

/// Row counts by status or source; unlike counters kept in memory, they survive restarts.
#[derive(Clone, Debug, Default)]
pub struct Totals {
    /// (status, count) of calibration sessions.
    pub sessions: Vec<(String, i64)>,
    /// (source, count) of captures.
    pub captures: Vec<(String, i64)>,
    pub frame_versions: i64,
    /// (status, count) of webhook deliveries.
    pub webhook_deliveries: Vec<(String, i64)>,
}

impl Store {
    pub async fn totals(&self) -> StoreResult<Totals> {
        let grouped = |sql: &'static str| sqlx::query_as::<_, (String, i64)>(sql);
        Ok(Totals {
            sessions: grouped("SELECT status, COUNT(*) FROM calib_sessions GROUP BY status")
                .fetch_all(&self.pool)
                .await?,
            captures: grouped("SELECT source, COUNT(*) FROM captures GROUP BY source")
                .fetch_all(&self.pool)
                .await?,
            frame_versions: sqlx::query_as::<_, (i64,)>("SELECT COUNT(*) FROM frame_versions")
                .fetch_one(&self.pool)
                .await?
                .0,
            webhook_deliveries: grouped(
                "SELECT status, COUNT(*) FROM webhook_deliveries GROUP BY status",
            )
            .fetch_all(&self.pool)
            .await?,
        })
    }
}
