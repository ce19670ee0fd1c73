use sqlx::{FromRow, Sqlite, Transaction};

use super::revisions::{Change, Edit, revise};
use super::{Store, StoreError, StoreResult, from_json, to_json};
use crate::calib::Method;
use crate::kinds::{ChangeKind, SessionStatus, Step, Timestamp};
use crate::layouts::Marker;

/// A calibration session as stored (the layout's markers snapshotted at start, then the
/// markers added since, in the order they were added).
#[derive(Clone, Debug)]
pub struct CalibSession {
    pub id: i64,
    pub robot: String,
    pub station: String,
    pub frame_name: String,
    pub layout_name: String,
    pub markers: Vec<Marker>,
    /// How many of `markers`, at their end, were added to the session (not the layout's).
    pub added_markers: usize,
    pub method: Method,
    pub status: SessionStatus,
    pub step: Step,
    pub operator_id: i64,
    pub operator_name: String,
    pub created_at: Timestamp,
    pub updated_at: Timestamp,
    pub frame_version_id: Option<i64>,
    /// Raised by every change; a form carries the one its screen showed.
    pub revision: i64,
}

impl CalibSession {
    /// Whether marker `i` of `markers` was added to the session, not the layout's.
    pub fn is_added(&self, i: usize) -> bool {
        i + self.added_markers >= self.markers.len()
    }
}

pub struct NewCalibSession<'a> {
    pub robot: &'a str,
    pub station: &'a str,
    pub frame_name: &'a str,
    pub layout_name: &'a str,
    pub markers: &'a [Marker],
    pub method: Method,
    pub operator_id: i64,
    /// When the operator opened the Start screen, so the Start step has a duration too.
    pub start_opened_at: Timestamp,
}

/// One visit of a step; `ended_at` is `None` while it lasts.
#[derive(Clone, Debug, FromRow)]
pub struct StepTime {
    pub step: Step,
    pub started_at: Timestamp,
    pub ended_at: Option<Timestamp>,
}

#[derive(FromRow)]
pub(super) struct CalibSessionRow {
    id: i64,
    robot: String,
    station: String,
    frame_name: String,
    layout_name: String,
    layout_markers_json: String,
    /// The added markers as a JSON array of markers, oldest first.
    added_markers_json: String,
    method: Method,
    status: SessionStatus,
    step: Step,
    operator_id: i64,
    operator_name: String,
    created_at: Timestamp,
    updated_at: Timestamp,
    frame_version_id: Option<i64>,
    revision: i64,
}

impl TryFrom<CalibSessionRow> for CalibSession {
    type Error = StoreError;
    fn try_from(r: CalibSessionRow) -> StoreResult<Self> {
        let mut markers: Vec<Marker> =
            from_json("calib_sessions.layout_markers_json", &r.layout_markers_json)?;
        let added: Vec<Marker> = from_json("session_added_markers", &r.added_markers_json)?;
        let added_markers = added.len();
        markers.extend(added);
        Ok(CalibSession {
            id: r.id,
            robot: r.robot,
            station: r.station,
            frame_name: r.frame_name,
            layout_name: r.layout_name,
            markers,
            added_markers,
            method: r.method,
            status: r.status,
            step: r.step,
            operator_id: r.operator_id,
            operator_name: r.operator_name,
            created_at: r.created_at,
            updated_at: r.updated_at,
            frame_version_id: r.frame_version_id,
            revision: r.revision,
        })
    }
}

pub(super) const SESSION_SELECT: &str =
    "SELECT s.id, s.robot, s.station, s.frame_name, s.layout_name,
        s.layout_markers_json,
        (SELECT json_group_array(json_object('name', a.name, 'x', a.x_mm, 'y', a.y_mm,
                'z', a.z_mm) ORDER BY a.rowid)
            FROM session_added_markers a WHERE a.session_id = s.id) AS added_markers_json,
        s.method, s.status, s.step, s.operator_id,
        u.name AS operator_name, s.created_at, s.updated_at, s.frame_version_id, s.revision
    FROM calib_sessions s JOIN users u ON u.id = s.operator_id";

impl Store {
    /// Creates a session that has finished its Start step and stands at Placement.
    pub async fn create_calib_session(&self, new: NewCalibSession<'_>) -> StoreResult<i64> {
        let at = Timestamp::now();
        let mut tx = self.pool.begin().await?;
        let id = sqlx::query(
            "INSERT INTO calib_sessions (robot, station, frame_name, layout_name,
                layout_markers_json, method, status, step, operator_id, created_at, updated_at)
             VALUES (?, ?, ?, ?, ?, ?, 'open', ?, ?, ?, ?)",
        )
        .bind(new.robot)
        .bind(new.station)
        .bind(new.frame_name)
        .bind(new.layout_name)
        .bind(to_json(&new.markers)?)
        .bind(new.method)
        .bind(Step::Placement)
        .bind(new.operator_id)
        .bind(at)
        .bind(at)
        .execute(&mut *tx)
        .await?
        .last_insert_rowid();
        sqlx::query(
            "INSERT INTO session_steps (session_id, step, started_at, ended_at)
             VALUES (?, 'start', ?, ?)",
        )
        .bind(id)
        .bind(new.start_opened_at)
        .bind(at)
        .execute(&mut *tx)
        .await?;
        begin_step(&mut tx, id, Step::Placement, at).await?;
        tx.commit().await?;
        Ok(id)
    }

    /// Adds `marker` to open session `id` (a marker its layout does not have), raising its
    /// revision; a name the session has already is a conflict.
    pub async fn add_session_marker(
        &self,
        id: i64,
        marker: &Marker,
        edit: Edit,
    ) -> StoreResult<()> {
        let at = Timestamp::now();
        let mut tx = self.pool.begin().await?;
        revise(&mut tx, id, edit, Change::MarkerAdded(&marker.name), at).await?;
        let added = sqlx::query(
            "INSERT INTO session_added_markers (session_id, name, x_mm, y_mm, z_mm, added_by,
                added_at)
             VALUES (?, ?, ?, ?, ?, ?, ?)
             ON CONFLICT DO NOTHING",
        )
        .bind(id)
        .bind(&marker.name)
        .bind(marker.x)
        .bind(marker.y)
        .bind(marker.z)
        .bind(edit.by)
        .bind(at)
        .execute(&mut *tx)
        .await?
        .rows_affected();
        if added == 0 {
            return Err(StoreError::Conflict(format!(
                "session {id} has a marker {} already; reload the page",
                marker.name
            )));
        }
        tx.commit().await?;
        Ok(())
    }

    pub async fn calib_session(&self, id: i64) -> StoreResult<Option<CalibSession>> {
        let row: Option<CalibSessionRow> =
            sqlx::query_as(&format!("{SESSION_SELECT} WHERE s.id = ?"))
                .bind(id)
                .fetch_optional(&self.pool)
                .await?;
        row.map(CalibSession::try_from).transpose()
    }

    /// The robot's open session (the newest, should there be several from before the rule of
    /// one open session per robot), with how many markers it has captured.
    pub async fn open_calib_session_of_robot(
        &self,
        robot: &str,
    ) -> StoreResult<Option<(CalibSession, i64)>> {
        let row: Option<CalibSessionRow> = sqlx::query_as(&format!(
            "{SESSION_SELECT} WHERE s.robot = ? AND s.status = 'open' ORDER BY s.id DESC LIMIT 1"
        ))
        .bind(robot)
        .fetch_optional(&self.pool)
        .await?;
        let Some(session) = row.map(CalibSession::try_from).transpose()? else {
            return Ok(None);
        };
        let captured: i64 =
            sqlx::query_scalar("SELECT COUNT(DISTINCT marker) FROM captures WHERE session_id = ?")
                .bind(session.id)
                .fetch_one(&self.pool)
                .await?;
        Ok(Some((session, captured)))
    }

    /// Open sessions, newest first, for the home screen's "resume" list.
    pub async fn open_calib_sessions(&self, limit: i64) -> StoreResult<Vec<CalibSession>> {
        let rows: Vec<CalibSessionRow> = sqlx::query_as(&format!(
            "{SESSION_SELECT} WHERE s.status = 'open' ORDER BY s.created_at DESC LIMIT ?"
        ))
        .bind(limit)
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(CalibSession::try_from).collect()
    }

    /// Moves an open session from step `from` to `to`, closing the one and opening the other
    /// visit. Refused when the session is no longer open or stands elsewhere (a second tab).
    pub async fn change_step(&self, id: i64, from: Step, to: Step, edit: Edit) -> StoreResult<()> {
        let at = Timestamp::now();
        let mut tx = self.pool.begin().await?;
        revise(&mut tx, id, edit, Change::Step(to), at).await?;
        let changed = sqlx::query(
            "UPDATE calib_sessions SET step = ?, updated_at = ?
             WHERE id = ? AND status = 'open' AND step = ?",
        )
        .bind(to)
        .bind(at)
        .bind(id)
        .bind(from)
        .execute(&mut *tx)
        .await?
        .rows_affected();
        if changed == 0 {
            return Err(StoreError::Conflict(format!(
                "session {id} is not open at step {from} any more; reload the page"
            )));
        }
        end_step(&mut tx, id, at).await?;
        begin_step(&mut tx, id, to, at).await?;
        tx.commit().await?;
        Ok(())
    }

    /// Ends an open session without a frame.
    pub async fn discard_calib_session(&self, id: i64, edit: Edit) -> StoreResult<()> {
        let at = Timestamp::now();
        let mut tx = self.pool.begin().await?;
        revise(&mut tx, id, edit, Change::Closed(ChangeKind::Discarded), at).await?;
        close_session(&mut tx, id, SessionStatus::Discarded, None, at).await?;
        tx.commit().await?;
        Ok(())
    }

    pub async fn step_times(&self, id: i64) -> StoreResult<Vec<StepTime>> {
        Ok(sqlx::query_as(
            "SELECT step, started_at, ended_at FROM session_steps
             WHERE session_id = ? ORDER BY id",
        )
        .bind(id)
        .fetch_all(&self.pool)
        .await?)
    }

    /// Stores a computed fit for the session (every solve is kept, the newest is shown).
    pub async fn insert_solution(
        &self,
        session_id: i64,
        method: Method,
        result_json: &str,
        verdict_json: &str,
    ) -> StoreResult<i64> {
        let id = sqlx::query(
            "INSERT INTO solutions (session_id, method, result_json, verdict_json, created_at)
             VALUES (?, ?, ?, ?, ?)",
        )
        .bind(session_id)
        .bind(method)
        .bind(result_json)
        .bind(verdict_json)
        .bind(Timestamp::now())
        .execute(&self.pool)
        .await?
        .last_insert_rowid();
        Ok(id)
    }
}

async fn begin_step(
    tx: &mut Transaction<'_, Sqlite>,
    id: i64,
    step: Step,
    at: Timestamp,
) -> StoreResult<()> {
    sqlx::query("INSERT INTO session_steps (session_id, step, started_at) VALUES (?, ?, ?)")
        .bind(id)
        .bind(step)
        .bind(at)
        .execute(&mut **tx)
        .await?;
    Ok(())
}

async fn end_step(tx: &mut Transaction<'_, Sqlite>, id: i64, at: Timestamp) -> StoreResult<()> {
    sqlx::query("UPDATE session_steps SET ended_at = ? WHERE session_id = ? AND ended_at IS NULL")
        .bind(at)
        .bind(id)
        .execute(&mut **tx)
        .await?;
    Ok(())
}

/// Sets the final status of an open session and ends its running step.
pub(super) async fn close_session(
    tx: &mut Transaction<'_, Sqlite>,
    id: i64,
    status: SessionStatus,
    frame_version_id: Option<i64>,
    at: Timestamp,
) -> StoreResult<()> {
    let changed = sqlx::query(
        "UPDATE calib_sessions SET status = ?, frame_version_id = ?, updated_at = ?
         WHERE id = ? AND status = 'open'",
    )
    .bind(status)
    .bind(frame_version_id)
    .bind(at)
    .bind(id)
    .execute(&mut **tx)
    .await?
    .rows_affected();
    if changed == 0 {
        return Err(StoreError::Conflict(format!(
            "session {id} was already accepted or discarded"
        )));
    }
    end_step(tx, id, at).await
}
