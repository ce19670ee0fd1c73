//! The supervisor's figures computed in SQLite: per group of sessions, the count, mean and sum
//! of squared deviations of each value (two passes: the group's mean by a window, then the
//! deviations from it), so `/times` and `/methods` read a handful of rows, not the history.

use sqlx::{FromRow, QueryBuilder, Sqlite};

use super::history::{RMS_MM, push_filter, rp_all_mm};
use super::session_times::{STEP_MS_COLUMNS, push_step_ms_joins};
use super::{HistoryFilter, Store, StoreResult};
use crate::kinds::Timestamp;

/// How the sessions are grouped; each group comes out in this key order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FigureGroup {
    /// method, points
    Method,
    /// operator, method, points
    OperatorMethod,
    /// the Monday of the ISO week (UTC) of `created_at`
    Week,
    /// layout, points, method
    LayoutMethod,
}

impl FigureGroup {
    fn keys(self) -> &'static [&'static str] {
        match self {
            FigureGroup::Method => &["method", "points"],
            FigureGroup::OperatorMethod => &["operator", "method", "points"],
            FigureGroup::Week => &["week"],
            FigureGroup::LayoutMethod => &["layout", "points", "method"],
        }
    }
}

/// A value per session that groups summarise.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FigureValue {
    /// The whole session, ms.
    TotalMs,
    StartMs,
    PlacementMs,
    CaptureMs,
    ResultMs,
    /// RMS residual of the accepted frame, else of the latest fit, mm (none without a fit).
    RmsMm,
    /// RP_all of the latest completed verification run of the frame, mm (none unverified).
    RpAllMm,
}

impl FigureValue {
    pub const ALL: [FigureValue; 7] = [
        FigureValue::TotalMs,
        FigureValue::StartMs,
        FigureValue::PlacementMs,
        FigureValue::CaptureMs,
        FigureValue::ResultMs,
        FigureValue::RmsMm,
        FigureValue::RpAllMm,
    ];

    fn column(self) -> &'static str {
        match self {
            FigureValue::TotalMs => "total_ms",
            FigureValue::StartMs => "start_ms",
            FigureValue::PlacementMs => "placement_ms",
            FigureValue::CaptureMs => "capture_ms",
            FigureValue::ResultMs => "result_ms",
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

/// One group: its keys (those of its [`FigureGroup`], the others `None`) and the moments of
/// each value asked for, indexed like [`FigureValue::ALL`] (`None` where not asked).
#[derive(Clone, Debug, PartialEq)]
pub struct FigureRow {
    pub method: Option<String>,
    pub points: Option<i64>,
    pub operator: Option<String>,
    /// `YYYY-MM-DD`.
    pub week: Option<String>,
    pub layout: Option<String>,
    pub values: [Option<Moments>; 7],
}

#[derive(FromRow)]
struct KeyColumns {
    method: Option<String>,
    points: Option<i64>,
    operator: Option<String>,
    week: Option<String>,
    layout: Option<String>,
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
                u.name AS operator, date(s.created_at, '-6 days', 'weekday 1') AS week,
                s.layout_name AS layout, {rms} AS rms_mm, {rp} AS rp_all_mm, {STEP_MS_COLUMNS}
             FROM calib_sessions s
             JOIN users u ON u.id = s.operator_id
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
        let key_columns: Vec<String> = ["method", "points", "operator", "week", "layout"]
            .iter()
            .map(|k| {
                if keys.contains(k) {
                    (*k).to_owned()
                } else {
                    format!("NULL AS {k}")
                }
            })
            .collect();
        let mut inner = vec![
            key_list.clone(),
            "total_ms, start_ms, placement_ms, capture_ms, result_ms, rms_mm, rp_all_mm".into(),
        ];
        let mut outer = key_columns;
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
                let mut moments = [None; 7];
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
                    operator: k.operator,
                    week: k.week,
                    layout: k.layout,
                    values: moments,
                })
            })
            .collect()
    }
}
