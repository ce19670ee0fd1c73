//! A run as its page and the API show it: status, samples so far and, once completed, the
//! figures next to the reference's (the study's Tables 4/5) and a verdict in plain words.
//! The figures are computed again from the stored samples with `verify`'s formulas, against
//! the reference value stored with the result, so the page and the stored result agree.

use serde::{Deserialize, Serialize};

use super::{Result, VerificationError};
use crate::config::Thresholds;
use crate::iso9283::{RunKind, RunResult};
use crate::kinds::Timestamp;
use crate::store::{RunState, Store, StoreError, VerificationRun};

/// The repeatability a run is compared with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(tag = "source", rename_all = "snake_case")]
pub enum Reference {
    /// The robot's newest completed reference run.
    Measured {
        run_id: i64,
        rp_all_mm: f64,
        /// When its result was computed (RFC 3339, UTC).
        #[schema(value_type = String)]
        measured_at: Timestamp,
    },
    /// No reference run yet: the robot's configured `reference_rp_mm`.
    Configured { rp_all_mm: f64 },
}

impl Reference {
    pub fn rp_all_mm(&self) -> f64 {
        match self {
            Reference::Measured { rp_all_mm, .. } | Reference::Configured { rp_all_mm } => {
                *rp_all_mm
            }
        }
    }

    /// Where the value comes from, for the screen.
    pub fn describe(&self) -> String {
        match self {
            Reference::Measured {
                run_id,
                rp_all_mm,
                measured_at,
            } => format!(
                "the reference run #{run_id} of {}: RP_all {rp_all_mm:.2} mm",
                measured_at.date()
            ),
            Reference::Configured { rp_all_mm } => {
                format!("no reference run yet; using the configured {rp_all_mm:.2} mm")
            }
        }
    }
}

/// Green, amber or red, with the sentence the operator reads.
#[derive(Clone, Debug, Serialize, utoipa::ToSchema)]
pub struct RunVerdict {
    /// `green`, `amber` or `red` (the wizard's CSS classes).
    pub level: &'static str,
    pub text: String,
}

#[derive(Clone, Debug)]
pub struct RunReport {
    pub run: VerificationRun,
    pub samples_taken: usize,
    pub samples_total: usize,
    /// The figures of a completed run.
    pub result: Option<RunResult>,
    /// When the result was written.
    pub computed_at: Option<Timestamp>,
    /// What the result was compared with (absent for a reference run).
    pub reference: Option<Reference>,
    /// The reference run's figures, when it ran the same poses (for the table and box plot).
    pub reference_result: Option<RunResult>,
}

impl RunReport {
    /// The reference run's RP at pose `index` of this run's result, mm, when the reference
    /// ran the same poses (the "RP reference" column of Tables 4/5).
    pub fn reference_rp_mm(&self, index: usize) -> Option<f64> {
        self.reference_result
            .as_ref()
            .and_then(|r| r.poses.get(index))
            .map(|p| p.repeatability.rp_mm)
    }

    pub fn verdict(&self, thresholds: &Thresholds) -> Option<RunVerdict> {
        let result = self.result.as_ref()?;
        let ratio = result.ratio_to_reference?;
        let (level, text) = if ratio <= thresholds.green_ratio {
            (
                "green",
                format!(
                    "Good: this frame repeats within {ratio:.2} × the robot's own repeatability \
                     (1.00 is the physical limit)."
                ),
            )
        } else if ratio <= thresholds.amber_ratio {
            // More points help only a frame taught with fewer than five (the study's plateau).
            let advice = if self.run.spec.poses.len() < 5 {
                "check the markers and consider re-calibrating with five points"
            } else {
                "check that the markers are fixed and clean, and re-calibrate if it matters here"
            };
            (
                "amber",
                format!(
                    "Usable with care: it repeats {ratio:.2} × worse than the robot itself; \
                     {advice}."
                ),
            )
        } else {
            (
                "red",
                format!(
                    "Not good enough: it repeats {ratio:.2} × worse than the robot itself; \
                     re-calibrate this frame."
                ),
            )
        };
        Some(RunVerdict { level, text })
    }
}

/// Everything a screen shows of a run: its report, the progress while its task runs in this
/// server, and why it last stopped when an error stopped it.
#[derive(Clone, Debug)]
pub struct RunView {
    pub report: RunReport,
    /// `None` when no task drives the run (finished, stopped, or left by a restart).
    pub live: Option<super::Live>,
    pub error: Option<String>,
}

/// The reference part of a stored `result_json`.
#[derive(Deserialize)]
struct StoredReference {
    reference: Option<Reference>,
}

pub(super) async fn build(store: &Store, run: VerificationRun) -> Result<RunReport> {
    let samples = store.verification_samples(run.id).await?;
    let samples_total = run.spec.total();
    let mut report = RunReport {
        samples_taken: samples.len(),
        samples_total,
        result: None,
        computed_at: None,
        reference: None,
        reference_result: None,
        run,
    };
    if report.run.state != RunState::Completed {
        return Ok(report);
    }
    let stored = store
        .verification_result(report.run.id)
        .await?
        .ok_or_else(|| {
            StoreError::Corrupt(format!("run {} completed without a result", report.run.id))
        })?;
    let reference = serde_json::from_str::<StoredReference>(&stored.result_json)
        .map_err(|e| StoreError::Corrupt(format!("verification_results.result_json: {e}")))?
        .reference;
    let result = RunResult::compute(&report.run.spec, &samples, stored.reference_rp_all_mm)?;
    if let Some(Reference::Measured { run_id, .. }) = &reference {
        report.reference_result = reference_figures(store, *run_id, &result).await?;
    }
    report.result = Some(result);
    report.computed_at = Some(stored.computed_at);
    report.reference = reference;
    Ok(report)
}

/// The figures of reference run `run_id`, when it measured the same poses as `this`.
async fn reference_figures(
    store: &Store,
    run_id: i64,
    this: &RunResult,
) -> Result<Option<RunResult>> {
    let run = store
        .verification_run(run_id)
        .await?
        .ok_or(VerificationError::NotFound(run_id))?;
    if !matches!(run.spec.kind, RunKind::Reference) {
        return Ok(None);
    }
    let samples = store.verification_samples(run_id).await?;
    let reference = RunResult::compute(&run.spec, &samples, None)?;
    let same_poses = reference.measurement == this.measurement
        && reference.poses.len() == this.poses.len()
        && reference
            .poses
            .iter()
            .zip(&this.poses)
            .all(|(a, b)| a.name == b.name);
    Ok(same_poses.then_some(reference))
}
