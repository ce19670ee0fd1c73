//! Time per step and in total, from the stored step visits.

use super::Step;
use crate::kinds::Timestamp;
use crate::store::StepTime;

#[derive(Clone, Debug, serde::Serialize, utoipa::ToSchema)]
pub struct StepDuration {
    pub step: Step,
    pub seconds: f64,
}

#[derive(Clone, Debug, serde::Serialize, utoipa::ToSchema)]
pub struct StepTimes {
    /// One entry per step, in wizard order, visits of the same step added up.
    pub steps: Vec<StepDuration>,
    pub total_seconds: f64,
}

impl StepTimes {
    /// A step still running counts up to `now`.
    pub fn new(visits: &[StepTime], now: Timestamp) -> Self {
        Self::of_ms(Step::ALL.map(|step| {
            visits
                .iter()
                .filter(|v| v.step == step)
                .map(|v| milliseconds(v, now))
                .sum()
        }))
    }

    /// From the milliseconds of each step in wizard order ([`Step::ALL`]), as the store adds
    /// them up for the history (`store::HistoryRow::step_ms`).
    pub fn of_ms(step_ms: [i64; 4]) -> Self {
        let steps: Vec<StepDuration> = Step::ALL
            .into_iter()
            .zip(step_ms)
            .map(|(step, ms)| StepDuration {
                step,
                seconds: ms as f64 / 1000.0,
            })
            .collect();
        let total_seconds = steps.iter().map(|s| s.seconds).sum();
        Self {
            steps,
            total_seconds,
        }
    }
}

fn milliseconds(visit: &StepTime, now: Timestamp) -> i64 {
    let end = visit.ended_at.unwrap_or(now);
    (end - visit.started_at).num_milliseconds().max(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn visits_of_a_step_add_up_and_an_open_one_runs_to_now() {
        let visit = |step, started: &str, ended: Option<&str>| StepTime {
            step,
            started_at: started.parse().unwrap(),
            ended_at: ended.map(|t| t.parse().unwrap()),
        };
        let visits = [
            visit(
                Step::Capture,
                "2025-01-01T10:00:00.000Z",
                Some("2025-01-01T10:01:00.000Z"),
            ),
            visit(
                Step::Result,
                "2025-01-01T10:01:00.000Z",
                Some("2025-01-01T10:01:30.000Z"),
            ),
            visit(Step::Capture, "2025-01-01T10:01:30.000Z", None),
        ];
        let now = "2025-01-01T10:02:00.000Z".parse().unwrap();
        let times = StepTimes::new(&visits, now);
        let capture = times
            .steps
            .iter()
            .find(|s| s.step == Step::Capture)
            .unwrap();
        assert_eq!(capture.seconds, 90.0);
        assert_eq!(times.total_seconds, 120.0);
    }
}
