//! `/methods` computed in SQLite, so it reads a few rows, not the history: per layout and
//! method, the count, mean and sum of squared deviations of the session time, the RMS and
//! RP_all (two passes: the group's mean by a window, then the deviations from it).

use sqlx::{FromRow, QueryBuilder, Sqlite};

use super::history::{RMS_MM, push_filter, rp_all_mm};
use super::session_times::{STEP_MS_COLUMNS, push_step_ms_joins};
use super::{HistoryFilter, Store, StoreResult};
use crate::kinds::Timestamp;

/// Count, mean and Σ(x − mean)² of one value over a group; the sessions without the value
/// (a NULL) are not counted.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    pub n: i64,
    pub mean: f64,
    pub squared_deviations: f64,
}

/// The sessions of one layout and method.
#[derive(Clone, Debug, PartialEq)]
pub struct MethodFigures {
    pub layout: String,
    pub points: i64,
    pub method: String,
    /// The whole session, ms.
    pub total_ms: Moments,
    /// RMS residual of the accepted frame, else of the latest fit, mm (none without a fit).
    pub rms_mm: Moments,
    /// RP_all of the latest completed verification run of the frame, mm (none unverified).
    pub rp_all_mm: Moments,
}

#[derive(FromRow)]
struct FiguresRow {
    layout: String,
    points: i64,
    method: String,
    n_total_ms: i64,
    mean_total_ms: f64,
    dev_total_ms: f64,
    n_rms_mm: i64,
    mean_rms_mm: f64,
    dev_rms_mm: f64,
    n_rp_all_mm: i64,
    mean_rp_all_mm: f64,
    dev_rp_all_mm: f64,
}

const VALUES: [&str; 3] = ["total_ms", "rms_mm", "rp_all_mm"];

impl Store {
    /// The figures of the sessions of `filter` per layout, points and method (in that
    /// order), a running step counting up to `now`.
    pub async fn method_figures(
        &self,
        filter: &HistoryFilter,
        now: Timestamp,
    ) -> StoreResult<Vec<MethodFigures>> {
        let keys = "layout, points, method";
        let mut q = QueryBuilder::<Sqlite>::new(format!(
            "WITH per AS (SELECT s.method, json_array_length(s.layout_markers_json) AS points,
                s.layout_name AS layout, {RMS_MM} AS rms_mm, {rp} AS rp_all_mm, {STEP_MS_COLUMNS}
             FROM calib_sessions s
             LEFT JOIN frame_versions f ON f.id = s.frame_version_id",
            rp = rp_all_mm(),
        ));
        push_step_ms_joins(&mut q, now);
        q.push(" WHERE 1 = 1");
        push_filter(&mut q, filter);
        let means: Vec<String> = VALUES
            .iter()
            .map(|c| format!("AVG({c}) OVER w AS mean_{c}"))
            .collect();
        let moments: Vec<String> = VALUES
            .iter()
            .map(|c| {
                format!(
                    "COUNT({c}) AS n_{c}, COALESCE(AVG({c}), 0.0) AS mean_{c},
                     COALESCE(SUM(({c} - mean_{c}) * ({c} - mean_{c})), 0.0) AS dev_{c}"
                )
            })
            .collect();
        q.push(format!(
            "), timed AS (SELECT *, start_ms + placement_ms + capture_ms + result_ms AS total_ms
                FROM per),
             windowed AS (SELECT {keys}, total_ms, rms_mm, rp_all_mm, {means}
                FROM timed WINDOW w AS (PARTITION BY {keys}))
             SELECT {keys}, {moments} FROM windowed GROUP BY {keys} ORDER BY {keys}",
            means = means.join(", "),
            moments = moments.join(", "),
        ));
        let rows: Vec<FiguresRow> = q.build_query_as().fetch_all(&self.pool).await?;
        Ok(rows
            .into_iter()
            .map(|r| MethodFigures {
                layout: r.layout,
                points: r.points,
                method: r.method,
                total_ms: Moments {
                    n: r.n_total_ms,
                    mean: r.mean_total_ms,
                    squared_deviations: r.dev_total_ms,
                },
                rms_mm: Moments {
                    n: r.n_rms_mm,
                    mean: r.mean_rms_mm,
                    squared_deviations: r.dev_rms_mm,
                },
                rp_all_mm: Moments {
                    n: r.n_rp_all_mm,
                    mean: r.mean_rp_all_mm,
                    squared_deviations: r.dev_rp_all_mm,
                },
            })
            .collect())
    }
}
