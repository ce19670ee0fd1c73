//! What a fit is judged against and how: the robot's reference repeatability (its newest
//! reference run, else its configured value) and the verdict, computed alike when the capture
//! step finishes (stored with the fit), on the result screen and on accept.

use super::{Context, SessionError, SessionState, Verdict};
use crate::calib::Solution;

impl Context<'_> {
    /// The repeatability a verdict of `robot` compares with, mm, and where it comes from: the
    /// robot's newest reference run, or its configured value while it has none.
    pub(super) async fn reference(&self, robot: &str) -> Result<(f64, String), SessionError> {
        Ok(match self.store.latest_reference_run(robot).await? {
            Some((run, result)) => (
                result.rp_all_mm,
                format!(
                    "measured by reference run #{} on {}",
                    run.id,
                    result.computed_at.date()
                ),
            ),
            None => (
                self.robot(robot)?.settings.reference_rp_mm,
                "configured value: no reference run yet".to_string(),
            ),
        })
    }

    pub(super) fn verdict(
        &self,
        state: &SessionState,
        solution: &Solution,
        reference_rp_mm: f64,
    ) -> Verdict {
        Verdict::new(
            solution,
            &state.analysis,
            reference_rp_mm,
            &self.settings.thresholds,
        )
    }
}
