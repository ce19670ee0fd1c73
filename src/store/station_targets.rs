//! A station's required positioning accuracy over its work area, as supervisors set it.
//! Append-only: the newest row is in force; a row without a value clears the target.

use sqlx::FromRow;

use super::{Store, StoreResult};
use crate::kinds::Timestamp;

/// The target in force at a station, with who set it and when.
#[derive(Clone, Debug, PartialEq, FromRow)]
pub struct StationTarget {
    pub station: String,
    /// Expected RP of a re-taught frame over the work area, mm; `None`: cleared.
    pub accuracy_mm: Option<f64>,
    pub set_by_name: String,
    pub set_at: Timestamp,
}

impl Store {
    /// The newest target of `station`; `None` when none was ever set.
    pub async fn station_target(&self, station: &str) -> StoreResult<Option<StationTarget>> {
        Ok(sqlx::query_as(
            "SELECT t.station, t.accuracy_mm, u.name AS set_by_name, t.set_at
             FROM station_targets t JOIN users u ON u.id = t.set_by
             WHERE t.station = ? ORDER BY t.id DESC LIMIT 1",
        )
        .bind(station)
        .fetch_optional(&self.pool)
        .await?)
    }

    pub async fn set_station_target(
        &self,
        station: &str,
        accuracy_mm: Option<f64>,
        by: i64,
    ) -> StoreResult<()> {
        sqlx::query(
            "INSERT INTO station_targets (station, accuracy_mm, set_by, set_at)
             VALUES (?, ?, ?, ?)",
        )
        .bind(station)
        .bind(accuracy_mm)
        .bind(by)
        .bind(Timestamp::now())
        .execute(&self.pool)
        .await?;
        Ok(())
    }
}
