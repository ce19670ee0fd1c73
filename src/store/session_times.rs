//! The time of each session per wizard step, from `session_times` (migration 0017: the ended
//! visits, kept by triggers) plus the visit still running, counted up to a given "now".
//! Reading one row per session is what keeps the history's exports and figures fast.

use sqlx::{QueryBuilder, Sqlite};

use crate::kinds::Timestamp;

/// Joins `t` and `o` on `calib_sessions s`, a running visit counting up to `now`: `o`
/// holds the running visits, few at any time, read off the partial index
/// `session_steps_running`.
pub(super) fn push_step_ms_joins(q: &mut QueryBuilder<'_, Sqlite>, now: Timestamp) {
    q.push(
        "
    LEFT JOIN session_times t ON t.session_id = s.id
    LEFT JOIN (SELECT session_id,
            SUM(CASE step WHEN 'start' THEN ms ELSE 0 END) AS start_ms,
            SUM(CASE step WHEN 'placement' THEN ms ELSE 0 END) AS placement_ms,
            SUM(CASE step WHEN 'capture' THEN ms ELSE 0 END) AS capture_ms,
            SUM(CASE step WHEN 'result' THEN ms ELSE 0 END) AS result_ms
        FROM (SELECT session_id, step,
                MAX(0, CAST(ROUND((julianday(",
    )
    .push_bind(now)
    .push(
        ") - julianday(started_at)) * 86400000)
                            AS INTEGER)) AS ms
              FROM session_steps WHERE ended_at IS NULL)
        GROUP BY session_id) o ON o.session_id = s.id",
    );
}

/// The four step times (ms) of `s`, in wizard order, as `start_ms` … `result_ms`.
pub(super) const STEP_MS_COLUMNS: &str = "
    COALESCE(t.start_ms, 0) + COALESCE(o.start_ms, 0) AS start_ms,
    COALESCE(t.placement_ms, 0) + COALESCE(o.placement_ms, 0) AS placement_ms,
    COALESCE(t.capture_ms, 0) + COALESCE(o.capture_ms, 0) AS capture_ms,
    COALESCE(t.result_ms, 0) + COALESCE(o.result_ms, 0) AS result_ms";
