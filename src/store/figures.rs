//! `/methods` computed in SQLite, so it reads a few rows, not the history: per layout and
//! method, the count and mean of the session time and the RMS, and the count, mean and sum of
//! squared deviations of RP_all (two passes: the group's mean, then the deviations from it,
//! over the verified sessions only).

use sqlx::{FromRow, QueryBuilder, Sqlite};

use super::history::{RMS_MM, push_filter};
use super::session_times::{push_step_ms_joins, step_ms_columns};
use super::{HistoryFilter, Store, StoreResult};
use crate::kinds::Timestamp;

/// Count and mean of one value over a group; the sessions without the value (a NULL) are not
/// counted.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Mean {
    pub n: i64,
    pub mean: f64,
}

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
    pub total_ms: Mean,
    /// RMS residual of the accepted frame, else of the latest fit, mm (none without a fit).
    pub rms_mm: Mean,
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
    n_rms_mm: i64,
    mean_rms_mm: f64,
    n_rp_all_mm: i64,
    mean_rp_all_mm: f64,
    dev_rp_all_mm: f64,
}

/// RP_all of each frame version's latest completed (it has a result) verification run: a few
/// rows (verified versions only), read once for all the sessions.
const VERIFIED: &str = "verified AS (
    SELECT latest.frame_version_id, res.rp_all_mm
    FROM (SELECT vr.frame_version_id, MAX(vr.id) AS run_id FROM verification_runs vr
          JOIN verification_results done ON done.run_id = vr.id
          GROUP BY vr.frame_version_id) latest
    JOIN verification_results res ON res.run_id = latest.run_id)";

impl Store {
    /// The figures of the sessions of `filter` per layout, points and method (in that
    /// order), a running step counting up to `now`.
    pub async fn method_figures(
        &self,
        filter: &HistoryFilter,
        now: Timestamp,
    ) -> StoreResult<Vec<MethodFigures>> {
        // `per` reads `calib_sessions_methods` (0020) in group order: no sort.
        let mut q = QueryBuilder::<Sqlite>::new(format!(
            "WITH {VERIFIED}, per AS (SELECT s.layout_name AS layout,
                json_array_length(s.layout_markers_json) AS points, s.method,
                {RMS_MM} AS rms_mm, v.rp_all_mm, {steps}
             FROM calib_sessions s
             LEFT JOIN frame_versions f ON f.id = s.frame_version_id
             LEFT JOIN verified v ON v.frame_version_id = s.frame_version_id",
            steps = step_ms_columns(),
        ));
        push_step_ms_joins(&mut q, now);
        q.push(" WHERE 1 = 1");
        push_filter(&mut q, filter);
        q.push(
            "), groups AS (SELECT layout, points, method,
                COUNT(*) AS n_total_ms,
                COALESCE(AVG(start_ms + placement_ms + capture_ms + result_ms), 0.0)
                    AS mean_total_ms,
                COUNT(rms_mm) AS n_rms_mm, COALESCE(AVG(rms_mm), 0.0) AS mean_rms_mm,
                COUNT(rp_all_mm) AS n_rp_all_mm,
                COALESCE(AVG(rp_all_mm), 0.0) AS mean_rp_all_mm
             FROM per GROUP BY layout, points, method)
             SELECT g.*, (SELECT COALESCE(SUM((p.rp_all_mm - g.mean_rp_all_mm)
                                              * (p.rp_all_mm - g.mean_rp_all_mm)), 0.0)
                          FROM per p WHERE p.layout = g.layout AND p.points = g.points
                              AND p.method = g.method AND p.rp_all_mm IS NOT NULL)
                 AS dev_rp_all_mm
             FROM groups g ORDER BY layout, points, method",
        );
        let rows: Vec<FiguresRow> = q.build_query_as().fetch_all(&self.pool).await?;
        Ok(rows
            .into_iter()
            .map(|r| MethodFigures {
                layout: r.layout,
                points: r.points,
                method: r.method,
                total_ms: Mean {
                    n: r.n_total_ms,
                    mean: r.mean_total_ms,
                },
                rms_mm: Mean {
                    n: r.n_rms_mm,
                    mean: r.mean_rms_mm,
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
