//! The REST API's list queries: active frames, a frame's versions, and the totals that
//! `/metrics` reports. (Sessions are listed through the history's query, `history.rs`.)

use sqlx::{QueryBuilder, Sqlite};

use super::frames::{FRAME_SELECT, FrameRow};
use super::{FrameVersion, Store, StoreResult};

/// Optional filters of the active frames; `None` matches everything.
#[derive(Clone, Debug, Default)]
pub struct FrameFilter {
    pub robot: Option<String>,
    pub station: Option<String>,
    pub frame_name: Option<String>,
}

/// Row counts for the metrics endpoint: they cover the wizard and the API alike and survive
/// restarts, unlike counters kept in memory.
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
    /// The newest version of every (robot, station, frame name) that matches.
    pub async fn active_frames(&self, filter: &FrameFilter) -> StoreResult<Vec<FrameVersion>> {
        let mut q: QueryBuilder<Sqlite> = QueryBuilder::new(FRAME_SELECT);
        q.push(
            " f WHERE f.version = (SELECT MAX(g.version) FROM frame_versions g
                WHERE g.robot = f.robot AND g.station = f.station
                  AND g.frame_name = f.frame_name)",
        );
        for (column, value) in [
            ("f.robot", &filter.robot),
            ("f.station", &filter.station),
            ("f.frame_name", &filter.frame_name),
        ] {
            if let Some(value) = value {
                q.push(format!(" AND {column} = ")).push_bind(value.clone());
            }
        }
        q.push(" ORDER BY f.robot, f.station, f.frame_name");
        let rows: Vec<FrameRow> = q.build_query_as().fetch_all(&self.pool).await?;
        rows.into_iter().map(FrameVersion::try_from).collect()
    }

    /// Every version of the frame that version `id` belongs to, newest first.
    pub async fn sibling_versions(&self, id: i64) -> StoreResult<Vec<FrameVersion>> {
        let rows: Vec<FrameRow> = sqlx::query_as(&format!(
            "{FRAME_SELECT} f WHERE EXISTS (SELECT 1 FROM frame_versions o WHERE o.id = ?
                AND o.robot = f.robot AND o.station = f.station AND o.frame_name = f.frame_name)
             ORDER BY f.version DESC"
        ))
        .bind(id)
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(FrameVersion::try_from).collect()
    }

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
