//! Calibration time: per method (mean ± sd, as the study's Figure 7), per step, per operator
//! (who needs training) and per week (the trend). Only accepted sessions count: a discarded
//! one produced no frame and an open one has not ended. Frame checks are reported beside them:
//! how many, how many failed, and how long one took from the check screen to its verdict.

use chrono::NaiveDate;
use serde::Serialize;

use super::{ReviewResult, Summary};
use crate::kinds::Timestamp;
use crate::session::{SessionStatus, Step};
use crate::store::{
    FigureGroup, FigureRow, FigureValue, FrameCheck, HistoryFilter, Store, StoreError, StoreResult,
};

/// A method as operators experience it: the fit and how many points it takes.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, utoipa::ToSchema)]
pub struct MethodKey {
    pub method: String,
    pub points: i64,
}

impl MethodKey {
    /// The key of a group the store summarised by method and points.
    pub(super) fn of_group(row: &FigureRow) -> StoreResult<MethodKey> {
        Ok(MethodKey {
            method: key(row.method.clone(), "method")?,
            points: key(row.points, "points")?,
        })
    }

    /// E.g. "best_fit · 5 points".
    pub fn label(&self) -> String {
        format!("{} · {} points", self.method, self.points)
    }
}

/// A key column the query grouped by; missing, the query and this code disagree.
pub(super) fn key<T>(value: Option<T>, name: &str) -> StoreResult<T> {
    value.ok_or_else(|| StoreError::Corrupt(format!("a figures group without its {name}")))
}

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct StepSummary {
    pub step: Step,
    /// Seconds.
    pub seconds: Summary,
}

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct MethodTimes {
    pub method: MethodKey,
    /// Whole session, seconds.
    pub total_s: Summary,
    /// Each wizard step, seconds.
    pub steps: Vec<StepSummary>,
}

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct OperatorTimes {
    pub operator: String,
    pub method: MethodKey,
    pub total_s: Summary,
}

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct WeekTimes {
    /// The Monday of the ISO week, UTC.
    #[schema(value_type = String, format = Date)]
    pub week_start: NaiveDate,
    pub total_s: Summary,
}

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct TimesReport {
    pub by_method: Vec<MethodTimes>,
    /// Per operator and method (times of different methods do not compare).
    pub by_operator: Vec<OperatorTimes>,
    /// Oldest week first.
    pub by_week: Vec<WeekTimes>,
    /// Frame checks in the same filter (robot, station, frame, operator, time range).
    pub checks: CheckTimes,
}

/// Frame checks beside the calibrations.
#[derive(Clone, Debug, Default, PartialEq, Serialize, utoipa::ToSchema)]
pub struct CheckTimes {
    pub count: usize,
    pub failed: usize,
    /// From the check screen's opening to the verdict, seconds (checks from the pages only:
    /// an API check has no screen).
    pub duration_s: Option<Summary>,
}

impl CheckTimes {
    pub fn of(checks: &[FrameCheck]) -> Self {
        let durations: Vec<f64> = checks.iter().filter_map(FrameCheck::duration_s).collect();
        Self {
            count: checks.len(),
            failed: checks.iter().filter(|c| !c.passed).count(),
            duration_s: Summary::of(&durations),
        }
    }
}

/// The times report of the accepted sessions matching `filter` (its outcome is ignored),
/// added up by SQLite from one row per session (`store::figures`).
pub async fn times(store: &Store, filter: &HistoryFilter) -> ReviewResult<TimesReport> {
    let accepted = HistoryFilter {
        outcome: Some(SessionStatus::Accepted),
        ..filter.clone()
    };
    let now = Timestamp::now();
    let steps = [
        (Step::Start, FigureValue::StartMs),
        (Step::Placement, FigureValue::PlacementMs),
        (Step::Capture, FigureValue::CaptureMs),
        (Step::Result, FigureValue::ResultMs),
    ];
    let mut step_values = vec![FigureValue::TotalMs];
    step_values.extend(steps.map(|(_, v)| v));
    let total = [FigureValue::TotalMs];
    let by_method = store
        .figures(&accepted, now, FigureGroup::Method, &step_values)
        .await?
        .iter()
        .map(|row| {
            Ok(MethodTimes {
                method: MethodKey::of_group(row)?,
                total_s: seconds(row, FigureValue::TotalMs)?,
                steps: steps
                    .iter()
                    .map(|&(step, value)| {
                        Ok(StepSummary {
                            step,
                            seconds: seconds(row, value)?,
                        })
                    })
                    .collect::<StoreResult<_>>()?,
            })
        })
        .collect::<StoreResult<_>>()?;
    let by_operator = store
        .figures(&accepted, now, FigureGroup::OperatorMethod, &total)
        .await?
        .iter()
        .map(|row| {
            Ok(OperatorTimes {
                operator: key(row.operator.clone(), "operator")?,
                method: MethodKey::of_group(row)?,
                total_s: seconds(row, FigureValue::TotalMs)?,
            })
        })
        .collect::<StoreResult<_>>()?;
    let by_week = store
        .figures(&accepted, now, FigureGroup::Week, &total)
        .await?
        .iter()
        .map(|row| {
            let week = key(row.week.as_deref(), "week")?;
            Ok(WeekTimes {
                week_start: week.parse().map_err(|e| {
                    StoreError::Corrupt(format!("week {week:?} of the times report: {e}"))
                })?,
                total_s: seconds(row, FigureValue::TotalMs)?,
            })
        })
        .collect::<StoreResult<_>>()?;
    let checks = store.frame_checks_matching(filter, None).await?;
    Ok(TimesReport {
        by_method,
        by_operator,
        by_week,
        checks: CheckTimes::of(&checks),
    })
}

/// A group's summary of a time value, in seconds; every session of a group has its times.
fn seconds(row: &FigureRow, value: FigureValue) -> StoreResult<Summary> {
    Summary::of_moments(row.values[value.index()], 1000.0)
        .ok_or_else(|| StoreError::Corrupt(format!("a times group without its {value:?}")))
}
