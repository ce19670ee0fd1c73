//! The REST API's list queries: active frames, a frame's versions, sessions filtered like the
//! history with keyset (cursor) pagination, and the totals that `/metrics` reports.

use sqlx::{QueryBuilder, Sqlite};

use super::calib_sessions::{CalibSessionRow, SESSION_SELECT};
use super::frames::{FRAME_SELECT, FrameRow};
use super::{CalibSession, FrameVersion, Store, StoreResult};

/// Optional filters of the active frames; `None` matches everything.
#[derive(Clone, Debug, Default)]
pub struct FrameFilter {
    pub robot: Option<String>,
    pub station: Option<String>,
    pub frame_name: Option<String>,
}

/// Optional filters of the session list; times are stored RFC 3339 text, compared as text.
#[derive(Clone, Debug, Default)]
pub struct SessionFilter {
    pub robot: Option<String>,
    pub station: Option<String>,
    pub frame_name: Option<String>,
    pub operator: Option<String>,
    pub method: Option<String>,
    /// `open`, `accepted` or `discarded`.
    pub outcome: Option<String>,
    /// Created at or after.
    pub from: Option<String>,
    /// Created before.
    pub to: Option<String>,
    /// Only sessions with an id below this one (the previous page's last id).
    pub before_id: Option<i64>,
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

    /// Sessions matching `filter`, newest first, at most `limit`.
    pub async fn list_calib_sessions(
        &self,
        filter: &SessionFilter,
        limit: i64,
    ) -> StoreResult<Vec<CalibSession>> {
        let mut q: QueryBuilder<Sqlite> = QueryBuilder::new(SESSION_SELECT);
        q.push(" WHERE 1 = 1");
        for (column, op, value) in [
            ("s.robot", "=", &filter.robot),
            ("s.station", "=", &filter.station),
            ("s.frame_name", "=", &filter.frame_name),
            ("u.name", "=", &filter.operator),
            ("s.method", "=", &filter.method),
            ("s.status", "=", &filter.outcome),
            ("s.created_at", ">=", &filter.from),
            ("s.created_at", "<", &filter.to),
        ] {
            if let Some(value) = value {
                q.push(format!(" AND {column} {op} "))
                    .push_bind(value.clone());
            }
        }
        if let Some(before) = filter.before_id {
            q.push(" AND s.id < ").push_bind(before);
        }
        q.push(" ORDER BY s.id DESC LIMIT ").push_bind(limit);
        let rows: Vec<CalibSessionRow> = q.build_query_as().fetch_all(&self.pool).await?;
        rows.into_iter().map(CalibSession::try_from).collect()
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
