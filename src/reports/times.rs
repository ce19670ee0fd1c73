//! Calibration time: per method (mean ± sd, as the study's Figure 7), per step, per operator
//! (who needs training) and per week (the trend). Only accepted sessions count: a discarded
//! one produced no frame and an open one has not ended. Frame checks are reported beside them:
//! how many, how many failed, and how long one took from the check screen to its verdict.

use std::collections::BTreeMap;

use chrono::{Datelike, NaiveDate, Weekday};
use serde::Serialize;

use super::{HistoryEntry, ReviewResult, Summary, all_history};
use crate::kinds::Timestamp;
use crate::session::{SessionStatus, Step};
use crate::store::{FrameCheck, HistoryFilter, Store};

/// A method as operators experience it: the fit and how many points it takes.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, utoipa::ToSchema)]
pub struct MethodKey {
    pub method: String,
    pub points: i64,
}

impl MethodKey {
    pub fn of(entry: &HistoryEntry) -> MethodKey {
        MethodKey {
            method: entry.row.method.name().to_owned(),
            points: entry.row.points,
        }
    }

    /// E.g. "best_fit · 5 points".
    pub fn label(&self) -> String {
        format!("{} · {} points", self.method, self.points)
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

/// The times report of the accepted sessions matching `filter` (its outcome is ignored).
pub async fn times(store: &Store, filter: &HistoryFilter) -> ReviewResult<TimesReport> {
    let accepted = HistoryFilter {
        outcome: Some(SessionStatus::Accepted),
        ..filter.clone()
    };
    let checks = store.frame_checks_matching(filter, None).await?;
    Ok(TimesReport {
        checks: CheckTimes::of(&checks),
        ..times_report(&all_history(store, &accepted).await?)
    })
}

/// The report of these sessions, whatever their outcome; groups in a stable order (no checks).
pub fn times_report(entries: &[HistoryEntry]) -> TimesReport {
    let mut by_method: BTreeMap<MethodKey, Vec<&HistoryEntry>> = BTreeMap::new();
    let mut by_operator: BTreeMap<(String, MethodKey), Vec<f64>> = BTreeMap::new();
    let mut by_week: BTreeMap<NaiveDate, Vec<f64>> = BTreeMap::new();
    for e in entries {
        let total = e.times.total_seconds;
        by_method.entry(MethodKey::of(e)).or_default().push(e);
        by_operator
            .entry((e.row.operator.clone(), MethodKey::of(e)))
            .or_default()
            .push(total);
        if let Some(week) = week_of(e.row.created_at) {
            by_week.entry(week).or_default().push(total);
        }
    }
    TimesReport {
        by_method: by_method
            .into_iter()
            .filter_map(|(method, group)| {
                let totals: Vec<f64> = group.iter().map(|e| e.times.total_seconds).collect();
                let steps = Step::ALL
                    .into_iter()
                    .filter_map(|step| {
                        let seconds: Vec<f64> = group
                            .iter()
                            .flat_map(|e| e.times.steps.iter())
                            .filter(|s| s.step == step)
                            .map(|s| s.seconds)
                            .collect();
                        Some(StepSummary {
                            step,
                            seconds: Summary::of(&seconds)?,
                        })
                    })
                    .collect();
                Some(MethodTimes {
                    method,
                    total_s: Summary::of(&totals)?,
                    steps,
                })
            })
            .collect(),
        by_operator: by_operator
            .into_iter()
            .filter_map(|((operator, method), totals)| {
                Some(OperatorTimes {
                    operator,
                    method,
                    total_s: Summary::of(&totals)?,
                })
            })
            .collect(),
        by_week: by_week
            .into_iter()
            .filter_map(|(week_start, totals)| {
                Some(WeekTimes {
                    week_start,
                    total_s: Summary::of(&totals)?,
                })
            })
            .collect(),
        checks: CheckTimes::default(),
    }
}

/// The Monday of the ISO week of a stored timestamp.
fn week_of(created_at: Timestamp) -> Option<NaiveDate> {
    let day = created_at.as_utc().date_naive();
    let week = day.iso_week();
    NaiveDate::from_isoywd_opt(week.year(), week.week(), Weekday::Mon)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calib::Method;
    use crate::session::{StepDuration, StepTimes};
    use crate::store::HistoryRow;

    fn entry(
        method: Method,
        points: i64,
        operator: &str,
        at: &str,
        capture_s: f64,
    ) -> HistoryEntry {
        let steps = Step::ALL
            .into_iter()
            .map(|step| StepDuration {
                step,
                seconds: if step == Step::Capture {
                    capture_s
                } else {
                    10.0
                },
            })
            .collect();
        HistoryEntry {
            row: HistoryRow {
                id: 1,
                created_at: at.parse().unwrap(),
                robot: "r".into(),
                station: "s".into(),
                frame_name: "f".into(),
                operator: operator.into(),
                method,
                layout: "l".into(),
                points,
                outcome: SessionStatus::Accepted,
                step: Step::Result,
                updated_at: at.parse().unwrap(),
                rms_mm: None,
                rp_all_mm: None,
                verification_run_id: None,
                frame_version_id: None,
                verdict_json: None,
                red_override_reason: None,
            },
            times: StepTimes {
                steps,
                total_seconds: 30.0 + capture_s,
            },
            evidence: crate::calib::Evidence::of(method, points as usize),
            verdict: None,
        }
    }

    #[test]
    fn groups_by_method_operator_and_week() {
        let entries = [
            entry(
                Method::ThreePoint,
                3,
                "ann",
                "2025-01-06T08:00:00.000Z",
                60.0,
            ),
            entry(
                Method::ThreePoint,
                3,
                "bob",
                "2025-01-12T23:59:00.000Z",
                120.0,
            ),
            entry(Method::BestFit, 5, "ann", "2025-01-13T08:00:00.000Z", 200.0),
        ];
        let r = times_report(&entries);
        assert_eq!(r.by_method.len(), 2);
        let three = &r.by_method[1];
        assert_eq!(three.method.label(), "three_point · 3 points");
        assert_eq!((three.total_s.n, three.total_s.mean), (2, 120.0));
        assert!((three.total_s.sd - 60.0 / 2f64.sqrt()).abs() < 1e-9);
        let capture = three
            .steps
            .iter()
            .find(|s| s.step == Step::Capture)
            .unwrap();
        assert_eq!(capture.seconds.mean, 90.0);
        assert_eq!(r.by_operator.len(), 3);
        let weeks: Vec<String> = r.by_week.iter().map(|w| w.week_start.to_string()).collect();
        assert_eq!(weeks, ["2025-01-06", "2025-01-13"]);
        assert_eq!(r.by_week[0].total_s.n, 2);
    }
}
