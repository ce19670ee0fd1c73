//! The supervisor's figures computed in SQLite, so `/times` and `/methods` read a few rows,
//! not the history: for `/methods`, per layout and method, the count, mean and sum of squared
//! deviations of each value (two passes: the group's mean by a window, then the deviations
//! from it); for `/times`, the exact sums of each step's milliseconds and of their squares
//! per method, operator and week, which the report adds up into coarser groups.

use sqlx::{FromRow, QueryBuilder, Sqlite};

use super::history::{RMS_MM, push_filter, rp_all_mm};
use super::session_times::{STEP_MS_COLUMNS, push_step_ms_joins};
use super::{HistoryFilter, Store, StoreResult};
use crate::kinds::Timestamp;

/// How the sessions are grouped; each group comes out in this key order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FigureGroup {
    /// layout, points, method
    LayoutMethod,
}

impl FigureGroup {
    fn keys(self) -> &'static [&'static str] {
        match self {
            FigureGroup::LayoutMethod => &["layout", "points", "method"],
        }
    }
}

/// A value per session that groups summarise.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FigureValue {
    /// The whole session, ms.
    TotalMs,
    /// RMS residual of the accepted frame, else of the latest fit, mm (none without a fit).
    RmsMm,
    /// RP_all of the latest completed verification run of the frame, mm (none unverified).
    RpAllMm,
}

impl FigureValue {
    fn column(self) -> &'static str {
        match self {
            FigureValue::TotalMs => "total_ms",
            FigureValue::RmsMm => "rms_mm",
            FigureValue::RpAllMm => "rp_all_mm",
        }
    }

    /// Where the value's moments are in [`FigureRow::values`].
    pub fn index(self) -> usize {
        self as usize
    }
}

/// Count, mean and Σ(x − mean)² of one value over a group; the sessions without the value
/// (a NULL) are not counted.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    pub n: i64,
    pub mean: f64,
    pub squared_deviations: f64,
}

/// One group: its keys and the moments of each value asked for, at
/// [`FigureValue::index`] (`None` where not asked).
#[derive(Clone, Debug, PartialEq)]
pub struct FigureRow {
    pub method: String,
    pub points: i64,
    pub layout: String,
    pub values: [Option<Moments>; 3],
}

#[derive(FromRow)]
struct KeyColumns {
    method: String,
    points: i64,
    layout: String,
}

impl Store {
    /// The moments of `values` per `group` of the sessions of `filter`, a running step
    /// counting up to `now`; groups in key order.
    pub async fn figures(
        &self,
        filter: &HistoryFilter,
        now: Timestamp,
        group: FigureGroup,
        values: &[FigureValue],
    ) -> StoreResult<Vec<FigureRow>> {
        let keys = group.keys();
        let key_list = keys.join(", ");
        let mut q = QueryBuilder::<Sqlite>::new(format!(
            "WITH per AS (SELECT s.method, json_array_length(s.layout_markers_json) AS points,
                s.layout_name AS layout, {rms} AS rms_mm, {rp} AS rp_all_mm, {STEP_MS_COLUMNS}
             FROM calib_sessions s
             LEFT JOIN frame_versions f ON f.id = s.frame_version_id",
            rms = if values.contains(&FigureValue::RmsMm) {
                RMS_MM
            } else {
                "NULL"
            },
            rp = if values.contains(&FigureValue::RpAllMm) {
                rp_all_mm()
            } else {
                "NULL".into()
            },
        ));
        push_step_ms_joins(&mut q, now);
        q.push(" WHERE 1 = 1");
        push_filter(&mut q, filter);
        let mut inner = vec![
            key_list.clone(),
            "total_ms, start_ms, placement_ms, capture_ms, result_ms, rms_mm, rp_all_mm".into(),
        ];
        let mut outer = vec![key_list.clone()];
        for v in values {
            let c = v.column();
            inner.push(format!("AVG({c}) OVER w AS mean_{c}"));
            outer.push(format!(
                "COUNT({c}) AS n_{c}, COALESCE(AVG({c}), 0.0) AS mean_{c},
                 COALESCE(SUM(({c} - mean_{c}) * ({c} - mean_{c})), 0.0) AS dev_{c}"
            ));
        }
        q.push(format!(
            "), timed AS (SELECT *, start_ms + placement_ms + capture_ms + result_ms AS total_ms
                FROM per),
             windowed AS (SELECT {inner} FROM timed WINDOW w AS (PARTITION BY {key_list}))
             SELECT {outer} FROM windowed GROUP BY {key_list} ORDER BY {key_list}",
            inner = inner.join(", "),
            outer = outer.join(", "),
        ));
        let rows = q.build().fetch_all(&self.pool).await?;
        rows.iter()
            .map(|row| {
                use sqlx::Row;
                let k = KeyColumns::from_row(row)?;
                let mut moments = [None; 3];
                for v in values {
                    let c = v.column();
                    moments[v.index()] = Some(Moments {
                        n: row.try_get(format!("n_{c}").as_str())?,
                        mean: row.try_get(format!("mean_{c}").as_str())?,
                        squared_deviations: row.try_get(format!("dev_{c}").as_str())?,
                    });
                }
                Ok(FigureRow {
                    method: k.method,
                    points: k.points,
                    layout: k.layout,
                    values: moments,
                })
            })
            .collect()
    }
}
