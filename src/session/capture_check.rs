//! What a new capture must pass before it is stored, beyond the core's coordinate limits: it
//! is not where another marker was captured (the operator has not moved on yet), and it lies
//! near where its marker is predicted, unless the operator confirms it.

use nalgebra::Vector3;

use super::{SessionError, SessionState};

/// Two captures closer than this are at one place. Layout markers lie far more apart; a tip
/// resting on one marker reads within a fraction of a millimetre of its capture.
pub const SAME_PLACE_MM: f64 = 5.0;

/// Whether a capture far from its prediction is asked about or was confirmed by the operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FarCapture {
    Ask,
    Confirmed,
}

/// Refuses a capture of `marker` at `robot_mm` that repeats another marker's place, or that
/// lies farther than `far_limit_mm` from the marker's prediction (unless confirmed).
pub fn vet(
    state: &SessionState,
    marker: &str,
    robot_mm: &Vector3<f64>,
    far_limit_mm: f64,
    far: FarCapture,
) -> Result<(), SessionError> {
    let user = state.marker(marker)?.user_mm();
    for other in state.captures.iter().filter(|c| c.marker != marker) {
        let distance_mm = (robot_mm - Vector3::from(other.robot_mm)).norm();
        let apart_on_table = state
            .marker(&other.marker)
            .map(|m| (m.user_mm() - user).norm() > 2.0 * SAME_PLACE_MM)
            .unwrap_or(true);
        if distance_mm < SAME_PLACE_MM && apart_on_table {
            return Err(SessionError::NotMoved {
                marker: marker.into(),
                other: other.marker.clone(),
                distance_mm,
            });
        }
    }
    if far == FarCapture::Ask
        && let Some(prediction) = state.analysis.prediction(marker)
    {
        let distance_mm = (robot_mm - prediction.robot_mm).norm();
        if distance_mm > far_limit_mm {
            return Err(SessionError::FarFromPrediction {
                marker: marker.into(),
                distance_mm,
                limit_mm: far_limit_mm,
                predicted_by: prediction.by.to_string(),
            });
        }
    }
    Ok(())
}
