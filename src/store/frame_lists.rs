//! Lists of frame versions: the active ones (filtered), and every version of one frame.
//! (Sessions are listed through the history's query, `history.rs`.)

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
}
