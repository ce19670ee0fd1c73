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

/// The four step times (ms) of `s`, in wizard order: `start_ms` … `result_ms`.
const STEP_MS_NAMES: [&str; 4] = ["start_ms", "placement_ms", "capture_ms", "result_ms"];

/// The four step times (ms) of `s`, in wizard order, as columns `start_ms` … `result_ms`.
pub(super) fn step_ms_columns() -> String {
    STEP_MS_NAMES
        .map(|name| format!("{} AS {name}", step_ms(name)))
        .join(", ")
}

/// The four step times (ms) of `s`, in wizard order, as bare values (for a list such as
/// `json_array(…)`).
pub(super) fn step_ms_values() -> String {
    STEP_MS_NAMES.map(step_ms).join(", ")
}

/// One step's ended visits (`t`) plus its running one (`o`).
fn step_ms(name: &str) -> String {
    format!("COALESCE(t.{name}, 0) + COALESCE(o.{name}, 0)")
}
