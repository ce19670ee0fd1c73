//! A frame's surface correction (issue 17, `calib::surface`): fitted again from the captures
//! of the session that made the version, which are append-only, so the same version always
//! gets the same correction.

use super::{Context, SessionError, fitted_points};
use crate::calib::surface::{SurfaceCorrection, choose_surface};

impl Context<'_> {
    /// The correction of frame version `frame_id`, or in words why it has none (what the
    /// exports say); an error only for a frame that does not exist or a failing store.
    pub async fn surface_or_why(
        &self,
        frame_id: i64,
    ) -> Result<Result<SurfaceCorrection, String>, SessionError> {
        match self.surface(frame_id).await {
            Ok(surface) => Ok(Ok(surface)),
            Err(SessionError::NoSurface { why, .. }) => Ok(Err(why)),
            Err(other) => Err(other),
        }
    }

    /// The correction of frame version `frame_id`, or why it has none.
    pub async fn surface(&self, frame_id: i64) -> Result<SurfaceCorrection, SessionError> {
        let frame = self
            .store
            .frame_version(frame_id)
            .await?
            .ok_or(SessionError::FrameNotFound(frame_id))?;
        let none = |why: String| SessionError::NoSurface { frame_id, why };
        let session_id = frame
            .session_id
            .ok_or_else(|| none("it did not come from a calibration session".into()))?;
        let points = fitted_points(&self.state(session_id).await?);
        let choice = choose_surface(&points, &self.limits()).map_err(|e| none(e.to_string()))?;
        choice.correction.ok_or_else(|| {
            none(format!(
                "its markers show no shape a rigid frame misses (left-out heights {:.3} mm \
                 rigid, {:.3} mm with a correction): the table is flat enough",
                choice.leave_one_out_rigid_mm, choice.leave_one_out_bow_mm
            ))
        })
    }
}
