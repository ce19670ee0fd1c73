use sqlx::{FromRow, Sqlite, Transaction};

use super::revisions::{Change, Edit, revise};
use super::{Store, StoreResult};
use crate::kinds::{CaptureSource, Timestamp};

/// A stored capture: the robot position (mm, robot frame) taken for a marker.
#[derive(Clone, Debug)]
pub struct CaptureRow {
    pub id: i64,
    pub marker: String,
    pub robot_mm: [f64; 3],
    pub spread_mm: Option<f64>,
    pub source: CaptureSource,
    pub captured_by: i64,
    pub captured_at: Timestamp,
}

pub struct NewCapture<'a> {
    pub session_id: i64,
    pub marker: &'a str,
    pub robot_mm: [f64; 3],
    pub spread_mm: Option<f64>,
    /// Every reading of the burst, for the session's detail page.
    pub burst_json: Option<String>,
    pub source: CaptureSource,
    /// Who captures, from which revision of the session.
    pub edit: Edit,
}

#[derive(FromRow)]
struct CaptureDbRow {
    id: i64,
    marker: String,
    x: f64,
    y: f64,
    z: f64,
    spread_mm: Option<f64>,
    source: CaptureSource,
    captured_by: i64,
    captured_at: Timestamp,
}

impl Store {
    /// Commits a capture at once, so a lost tablet or a restart keeps it. Only for an open
    /// session, and only from the revision the capturing screen showed. It replaces every
    /// earlier touch of its marker (a first capture, or a recapture).
    pub async fn insert_capture(&self, new: NewCapture<'_>) -> StoreResult<i64> {
        self.insert_touch(new, Touch::Replaces).await
    }

    /// Commits one more touch of a marker, fitted with its touches since its newest
    /// replacing capture; otherwise as [`Store::insert_capture`].
    pub async fn insert_touch_again(&self, new: NewCapture<'_>) -> StoreResult<i64> {
        self.insert_touch(new, Touch::Adds).await
    }

    async fn insert_touch(&self, new: NewCapture<'_>, touch: Touch) -> StoreResult<i64> {
        let mut tx = self.pool.begin().await?;
        let id = insert_capture_in(&mut tx, new, touch).await?;
        tx.commit().await?;
        Ok(id)
    }

    /// Every touch in force, oldest first: per marker, its newest replacing capture and the
    /// touches added after it (migration 0019).
    pub async fn active_touches(&self, session_id: i64) -> StoreResult<Vec<CaptureRow>> {
        let rows: Vec<CaptureDbRow> = sqlx::query_as(
            "SELECT c.id, c.marker, c.x, c.y, c.z, c.spread_mm, c.source, c.captured_by,
                    c.captured_at
             FROM captures c
             WHERE c.session_id = ? AND c.id >= (
                SELECT MAX(id) FROM captures
                WHERE session_id = c.session_id AND marker = c.marker AND touch = 'replaces')
             ORDER BY c.id",
        )
        .bind(session_id)
        .fetch_all(&self.pool)
        .await?;
        Ok(rows
            .into_iter()
            .map(|r| CaptureRow {
                id: r.id,
                marker: r.marker,
                robot_mm: [r.x, r.y, r.z],
                spread_mm: r.spread_mm,
                source: r.source,
                captured_by: r.captured_by,
                captured_at: r.captured_at,
            })
            .collect())
    }
}

/// Whether a capture replaces its marker's earlier touches or adds one (`captures.touch`).
#[derive(Clone, Copy)]
pub(super) enum Touch {
    Replaces,
    Adds,
}

impl Touch {
    fn stored(self) -> &'static str {
        match self {
            Touch::Replaces => "replaces",
            Touch::Adds => "adds",
        }
    }
}

/// The capture's row, with the session's revision raised, inside `tx` (a landmark capture
/// adds its detection in the same transaction).
pub(super) async fn insert_capture_in(
    tx: &mut Transaction<'_, Sqlite>,
    new: NewCapture<'_>,
    touch: Touch,
) -> StoreResult<i64> {
    let at = Timestamp::now();
    revise(
        tx,
        new.session_id,
        new.edit,
        Change::Captured(new.marker),
        at,
    )
    .await?;
    let [x, y, z] = new.robot_mm;
    let id = sqlx::query(
        "INSERT INTO captures (session_id, marker, x, y, z, spread_mm, burst_json, source,
            captured_by, captured_at, touch)
         VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
    )
    .bind(new.session_id)
    .bind(new.marker)
    .bind(x)
    .bind(y)
    .bind(z)
    .bind(new.spread_mm)
    .bind(new.burst_json)
    .bind(new.source)
    .bind(new.edit.by)
    .bind(at)
    .bind(touch.stored())
    .execute(&mut **tx)
    .await?
    .last_insert_rowid();
    Ok(id)
}
