//! Session revisions: every change of a calibration session raises its revision in the same
//! transaction as the change, and records what it was. A caller that states the revision its
//! screen showed gets [`StoreError::Stale`] instead of a change on top of work it has not seen.

use sqlx::{FromRow, Sqlite, Transaction};

use super::{Store, StoreError, StoreResult};
use crate::kinds::{ChangeKind, Step, Timestamp};

/// Who changes a session, and the revision their screen showed (`None`: not checked, for
/// callers that hold no screen, such as the REST API).
#[derive(Clone, Copy, Debug)]
pub struct Edit {
    pub by: i64,
    pub seen: Option<i64>,
}

/// One recorded change of a session.
#[derive(Clone, Debug, FromRow)]
pub struct SessionChange {
    pub revision: i64,
    pub change: ChangeKind,
    pub marker: Option<String>,
    pub step: Option<Step>,
    pub changed_by_name: String,
    pub changed_at: Timestamp,
}

/// The change being recorded.
pub(super) enum Change<'a> {
    Captured(&'a str),
    MarkerAdded(&'a str),
    Step(Step),
    Closed(ChangeKind),
}

/// Raises the revision of open session `id` (only from `edit.seen`, when given) and records
/// the change. Fails with [`StoreError::Stale`] when the session changed since, and with a
/// conflict when it is closed.
pub(super) async fn revise(
    tx: &mut Transaction<'_, Sqlite>,
    id: i64,
    edit: Edit,
    change: Change<'_>,
    at: Timestamp,
) -> StoreResult<()> {
    let revision: Option<i64> = sqlx::query_scalar(
        "UPDATE calib_sessions SET revision = revision + 1, updated_at = ?1
         WHERE id = ?2 AND status = 'open' AND (?3 IS NULL OR revision = ?3)
         RETURNING revision",
    )
    .bind(at)
    .bind(id)
    .bind(edit.seen)
    .fetch_optional(&mut **tx)
    .await?;
    let Some(revision) = revision else {
        let status: Option<(String, i64)> =
            sqlx::query_as("SELECT status, revision FROM calib_sessions WHERE id = ?")
                .bind(id)
                .fetch_optional(&mut **tx)
                .await?;
        return Err(match status {
            Some((status, _)) if status != "open" => {
                StoreError::Conflict(format!("session {id} was already {status}"))
            }
            Some((_, now)) => StoreError::Stale {
                session: id,
                seen: edit.seen.unwrap_or_default(),
                now,
            },
            None => StoreError::Conflict(format!("session {id} does not exist")),
        });
    };
    let (kind, marker, step) = match change {
        Change::Captured(marker) => (ChangeKind::Captured, Some(marker), None),
        Change::MarkerAdded(marker) => (ChangeKind::MarkerAdded, Some(marker), None),
        Change::Step(step) => (ChangeKind::Step, None, Some(step)),
        Change::Closed(kind) => (kind, None, None),
    };
    sqlx::query(
        "INSERT INTO session_changes (session_id, revision, change, marker, step, changed_by,
            changed_at)
         VALUES (?, ?, ?, ?, ?, ?, ?)",
    )
    .bind(id)
    .bind(revision)
    .bind(kind)
    .bind(marker)
    .bind(step)
    .bind(edit.by)
    .bind(at)
    .execute(&mut **tx)
    .await?;
    Ok(())
}

impl Store {
    /// The changes of session `id` after revision `seen`, oldest first.
    pub async fn session_changes_since(
        &self,
        id: i64,
        seen: i64,
    ) -> StoreResult<Vec<SessionChange>> {
        Ok(sqlx::query_as(
            "SELECT c.revision, c.change, c.marker, c.step, u.name AS changed_by_name,
                    c.changed_at
             FROM session_changes c JOIN users u ON u.id = c.changed_by
             WHERE c.session_id = ? AND c.revision > ?
             ORDER BY c.revision",
        )
        .bind(id)
        .bind(seen)
        .fetch_all(&self.pool)
        .await?)
    }
}
