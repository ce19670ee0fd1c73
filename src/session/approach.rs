//! Re-teaching from the previous frame where the robot can move: after placement and after
//! each capture, the robot approaches the next marker by itself, to its approach height above
//! the prediction, so the operator makes only the final touch. Any refusal or lost connection
//! stops the approach where it is; the operator then guides by hand.

use super::{Context, SessionError, SessionStatus, Step, check_no_run};

impl Context<'_> {
    /// In a re-teach (the frame has an accepted version) on a robot that can move, sends the
    /// robot above the next marker's prediction and returns that marker; `None` when there is
    /// nothing to approach (not a re-teach, a robot that cannot move, every marker captured).
    pub async fn approach_next(&self, id: i64) -> Result<Option<String>, SessionError> {
        let state = self.state(id).await?;
        let session = &state.session;
        if session.method.landmark().is_some() {
            return self.approach_next_landmark(id).await;
        }
        if session.status != SessionStatus::Open || session.step != Step::Capture {
            return Ok(None);
        }
        let Some((_, previous)) = self.previous_frame(session).await? else {
            return Ok(None);
        };
        let robot = self.robot(&session.robot)?;
        if !robot.backend.capabilities().can_move {
            return Ok(None);
        }
        let Some(next) = state.next_marker() else {
            return Ok(None);
        };
        let Some(prediction) = state.analysis.prediction(&next.name) else {
            return Ok(None);
        };
        check_no_run(self.store, &session.robot).await?;
        // "Above" is the user +Z axis: of the session's own fit once it has one.
        let rotation = state
            .analysis
            .fit
            .as_ref()
            .map_or(previous.rotation, |fit| fit.frame.rotation);
        let target = prediction.robot_mm + rotation.column(2) * robot.settings.approach_height_mm;
        robot
            .backend
            .move_linear(target, robot.settings.approach_speed_mm_s)
            .await
            .map_err(|source| SessionError::ApproachStopped {
                marker: next.name.clone(),
                source,
            })?;
        tracing::info!(session = id, marker = %next.name, "approached the next marker");
        Ok(Some(next.name.clone()))
    }
}
