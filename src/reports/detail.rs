//! One session as a supervisor reviews it: each step visit with its time, every capture with
//! its raw burst and what became of it, the fit with its quality and verdict, its
//! verification runs and the frame it produced.

use serde::Serialize;

use super::capture_replay::{CaptureFate, replay};
use super::history::stored_verdict;
use super::{ReviewError, ReviewResult};
use crate::calib::Quality;
use crate::kinds::Timestamp;
use crate::session::{Step, StepTimes, Verdict};
use crate::store::{
    CalibSession, CaptureRecord, FrameVersion, SolutionRecord, StepTime, Store, StoreError,
    VerificationSummary,
};

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StepVisit {
    pub step: Step,
    pub started_at: Timestamp,
    pub ended_at: Option<Timestamp>,
    /// An open visit counts up to now.
    pub seconds: f64,
}

pub struct SessionDetail {
    pub session: CalibSession,
    pub visits: Vec<StepVisit>,
    pub times: StepTimes,
    pub captures: Vec<CaptureRecord>,
    /// One per capture, in the same order: used or superseded, and the distance check after it.
    pub fates: Vec<CaptureFate>,
    pub solution: Option<SolutionRecord>,
    /// The verdict of the accepted frame, else of the latest fit; none without a fit or on a
    /// session from before verdicts were stored.
    pub verdict: Option<Verdict>,
    /// The quality report of the latest fit, read from the stored solution.
    pub quality: Option<Quality>,
    pub verifications: Vec<VerificationSummary>,
    pub frame: Option<FrameVersion>,
}

#[derive(serde::Deserialize)]
struct StoredSolution {
    quality: Quality,
}

/// `tolerance_mm` is the distance check's, as configured.
pub async fn session_detail(
    store: &Store,
    id: i64,
    tolerance_mm: f64,
) -> ReviewResult<SessionDetail> {
    let session = store
        .calib_session(id)
        .await?
        .ok_or(ReviewError::SessionNotFound(id))?;
    let stored_visits = store.step_times(id).await?;
    let now = Timestamp::now();
    let visits = stored_visits
        .iter()
        .map(|v| StepVisit {
            step: v.step,
            started_at: v.started_at,
            ended_at: v.ended_at,
            seconds: StepTimes::new(std::slice::from_ref::<StepTime>(v), now).total_seconds,
        })
        .collect();
    let solution = store.latest_solution(id).await?;
    let quality = solution
        .as_ref()
        .map(|s| {
            serde_json::from_str::<StoredSolution>(&s.result_json)
                .map(|stored| stored.quality)
                .map_err(|e| StoreError::Corrupt(format!("solutions.result_json of {}: {e}", s.id)))
        })
        .transpose()?;
    let frame = match session.frame_version_id {
        Some(frame_id) => store.frame_version(frame_id).await?,
        None => None,
    };
    let verdict_json = match &frame {
        Some(f) => f.verdict_json.as_deref(),
        None => solution.as_ref().and_then(|s| s.verdict_json.as_deref()),
    };
    let verdict = stored_verdict(verdict_json, &format!("session {id}"))?;
    let captures = store.capture_records(id).await?;
    Ok(SessionDetail {
        verifications: store.verifications_of(id, session.frame_version_id).await?,
        times: StepTimes::new(&stored_visits, now),
        fates: replay(&session.markers, &captures, tolerance_mm),
        captures,
        verdict,
        session,
        visits,
        solution,
        quality,
        frame,
    })
}
