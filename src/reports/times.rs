//! Calibration time: per method (mean ± sd, as the study's Figure 7), per step, per operator
//! (who needs training) and per week (the trend). Only accepted sessions count: a discarded
//! one produced no frame and an open one has not ended. Frame checks are reported beside them:
//! how many, how many failed, and how long one took from the check screen to its verdict.

use std::collections::BTreeMap;

use chrono::NaiveDate;
use serde::Serialize;

use super::{ReviewResult, Summary};
use crate::calib::Method;
use crate::kinds::Timestamp;
use crate::session::{SessionStatus, Step};
use crate::store::{FrameCheck, HistoryFilter, Store, StoreError};

/// A method as operators experience it: the fit and how many points it takes.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, utoipa::ToSchema)]
pub struct MethodKey {
    pub method: String,
    pub points: i64,
}

impl MethodKey {
    /// E.g. "best_fit · 5 points"; the vision methods as the study names them, e.g.
    /// "multi-landmark fit · 4 landmarks".
    pub fn label(&self) -> String {
        let method = self.method.as_str();
        if method == Method::SingleLandmark.name() {
            "single landmark (RPS) · 1 landmark".into()
        } else if method == Method::MultiLandmark.name() {
            format!("multi-landmark fit · {} landmarks", self.points)
        } else {
            format!("{method} · {} points", self.points)
        }
    }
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

/// The times report of the accepted sessions matching `filter` (its outcome is ignored):
/// SQLite sums each method, operator and week's step times in one scan
/// (`Store::step_time_sums`), and the sums add up exactly into the report's groups.
pub async fn times(store: &Store, filter: &HistoryFilter) -> ReviewResult<TimesReport> {
    let accepted = HistoryFilter {
        outcome: Some(SessionStatus::Accepted),
        ..filter.clone()
    };
    let groups = store.step_time_sums(&accepted, Timestamp::now()).await?;
    let mut by_method: BTreeMap<MethodKey, [Sums; 5]> = BTreeMap::new();
    let mut by_operator: BTreeMap<(String, MethodKey), Sums> = BTreeMap::new();
    let mut by_week: BTreeMap<NaiveDate, Sums> = BTreeMap::new();
    for g in &groups {
        let method = MethodKey {
            method: g.method.clone(),
            points: g.points,
        };
        let values = by_method.entry(method.clone()).or_default();
        for (i, sums) in values.iter_mut().enumerate() {
            sums.add(g.n, g.sum_ms[i], g.sum_sq_ms2[i]);
        }
        let total = (g.n, g.sum_ms[0], g.sum_sq_ms2[0]);
        by_operator
            .entry((g.operator.clone(), method))
            .or_default()
            .add(total.0, total.1, total.2);
        let week = g.week.parse().map_err(|e| {
            StoreError::Corrupt(format!("week {:?} of the times report: {e}", g.week))
        })?;
        by_week
            .entry(week)
            .or_default()
            .add(total.0, total.1, total.2);
    }
    let checks = store.frame_checks_matching(filter, None).await?;
    Ok(TimesReport {
        by_method: by_method
            .into_iter()
            .filter_map(|(method, [total, steps @ ..])| {
                Some(MethodTimes {
                    method,
                    total_s: total.seconds()?,
                    steps: Step::ALL
                        .into_iter()
                        .zip(steps)
                        .filter_map(|(step, sums)| {
                            Some(StepSummary {
                                step,
                                seconds: sums.seconds()?,
                            })
                        })
                        .collect(),
                })
            })
            .collect(),
        by_operator: by_operator
            .into_iter()
            .filter_map(|((operator, method), sums)| {
                Some(OperatorTimes {
                    operator,
                    method,
                    total_s: sums.seconds()?,
                })
            })
            .collect(),
        by_week: by_week
            .into_iter()
            .filter_map(|(week_start, sums)| {
                Some(WeekTimes {
                    week_start,
                    total_s: sums.seconds()?,
                })
            })
            .collect(),
        checks: CheckTimes::of(&checks),
    })
}

/// Exact sums of millisecond values, merged from the store's groups.
#[derive(Clone, Copy, Debug, Default)]
struct Sums {
    n: i64,
    sum: i128,
    sum_sq: i128,
}

impl Sums {
    fn add(&mut self, n: i64, sum_ms: i64, sum_sq_ms2: f64) {
        self.n += n;
        self.sum += i128::from(sum_ms);
        // A whole number of ms², exact as the store sums it below 2⁵³.
        self.sum_sq += sum_sq_ms2.round() as i128;
    }

    /// Mean and sample standard deviation in seconds; none for no sessions.
    fn seconds(&self) -> Option<Summary> {
        let n = usize::try_from(self.n).ok().filter(|&n| n > 0)?;
        let mean = self.sum as f64 / n as f64 / 1000.0;
        let sd = if n > 1 {
            // n · Σ(x − mean)² = n · Σx² − (Σx)², in whole ms²: no cancellation.
            let spread = (self.n as i128 * self.sum_sq - self.sum * self.sum).max(0);
            (spread as f64 / (n as f64 * (n - 1) as f64)).sqrt() / 1000.0
        } else {
            0.0
        };
        Some(Summary { n, mean, sd })
    }
}
