//! `/times` in one scan: per method, points, operator and ISO week, the number of sessions
//! and, for the whole session and each step, the sum of the milliseconds and of their
//! squares. Sums merge exactly, so the report adds these fine groups up into its coarser ones
//! (per method, per operator, per week) without another pass over the sessions.

use sqlx::{FromRow, QueryBuilder, Sqlite};

use super::history::push_filter;
use super::session_times::{push_step_ms_joins, step_ms_columns};
use super::{HistoryFilter, Store, StoreResult};
use crate::kinds::Timestamp;

/// One fine group of sessions. Values in wizard order after the total: total, start,
/// placement, capture, result.
#[derive(Clone, Debug, PartialEq)]
pub struct StepTimeSums {
    pub method: String,
    pub points: i64,
    pub operator: String,
    /// The Monday of the ISO week (UTC) of `created_at`, `YYYY-MM-DD`.
    pub week: String,
    pub n: i64,
    /// Σ ms.
    pub sum_ms: [i64; 5],
    /// Σ ms², summed as floating point (exact while a group's sum stays below 2⁵³ ms²,
    /// about 100 sessions of 2.5 h each; close beyond, never an overflow).
    pub sum_sq_ms2: [f64; 5],
}

#[derive(FromRow)]
struct SumsRow {
    method: String,
    points: i64,
    operator: String,
    week: String,
    n: i64,
    s_total: i64,
    s_start: i64,
    s_placement: i64,
    s_capture: i64,
    s_result: i64,
    q_total: f64,
    q_start: f64,
    q_placement: f64,
    q_capture: f64,
    q_result: f64,
}

impl Store {
    /// The step time sums of the sessions of `filter`, a running step counting up to `now`,
    /// by method, points, operator and week (in that order).
    pub async fn step_time_sums(
        &self,
        filter: &HistoryFilter,
        now: Timestamp,
    ) -> StoreResult<Vec<StepTimeSums>> {
        // Grouped by the operator's id and named after: the groups are those of the names
        // (unique), and the scan reads `calib_sessions_times` (0020) in group order, no sort.
        let mut q = QueryBuilder::<Sqlite>::new(format!(
            "SELECT g.method, g.points, u.name AS operator, g.week, g.n, g.s_total, g.s_start,
                g.s_placement, g.s_capture, g.s_result, g.q_total, g.q_start, g.q_placement,
                g.q_capture, g.q_result
             FROM (SELECT method, points, operator_id, week, COUNT(*) AS n,
                SUM(total_ms) AS s_total, SUM(start_ms) AS s_start,
                SUM(placement_ms) AS s_placement, SUM(capture_ms) AS s_capture,
                SUM(result_ms) AS s_result,
                TOTAL(CAST(total_ms AS REAL) * total_ms) AS q_total,
                TOTAL(CAST(start_ms AS REAL) * start_ms) AS q_start,
                TOTAL(CAST(placement_ms AS REAL) * placement_ms) AS q_placement,
                TOTAL(CAST(capture_ms AS REAL) * capture_ms) AS q_capture,
                TOTAL(CAST(result_ms AS REAL) * result_ms) AS q_result
             FROM (SELECT *, start_ms + placement_ms + capture_ms + result_ms AS total_ms
                   FROM (SELECT s.method, json_array_length(s.layout_markers_json) AS points,
                            s.operator_id, date(s.created_at, '-6 days', 'weekday 1') AS week,
                            {steps}
                         FROM calib_sessions s",
            steps = step_ms_columns(),
        ));
        push_step_ms_joins(&mut q, now);
        q.push(" WHERE 1 = 1");
        push_filter(&mut q, filter);
        q.push(
            ")) GROUP BY method, points, operator_id, week) g
             JOIN users u ON u.id = g.operator_id
             ORDER BY g.method, g.points, u.name, g.week",
        );
        let rows: Vec<SumsRow> = q.build_query_as().fetch_all(&self.pool).await?;
        Ok(rows
            .into_iter()
            .map(|r| StepTimeSums {
                method: r.method,
                points: r.points,
                operator: r.operator,
                week: r.week,
                n: r.n,
                sum_ms: [r.s_total, r.s_start, r.s_placement, r.s_capture, r.s_result],
                sum_sq_ms2: [r.q_total, r.q_start, r.q_placement, r.q_capture, r.q_result],
            })
            .collect())
    }
}
