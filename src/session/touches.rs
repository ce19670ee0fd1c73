//! A marker touched more than once (issue 17): "touch again" adds a touch, a recapture still
//! replaces every touch of its marker (the fix for a wrong touch). The fit uses every touch
//! ([`calib::touches`]); the screens show each marker's mean and its touch count. From the
//! fourth touch the advice ([`calib::advice`]) says whether the station's target is reached
//! (compute now, even with markers untouched) or which touch lowers the worst expected RP
//! over the work area the most.

use nalgebra::Vector3;

use super::capture_check::{self, FarCapture};
use super::{Context, LiveForecast, SessionError, SessionState};
use crate::calib::advice::{self, Advice, PlannedMarker};
use crate::calib::{self, Point, prediction};
use crate::layouts::Marker;
use crate::store::{CalibSession, CaptureRow, NewCapture, Store, StoreResult};

/// Whether a capture replaces its marker's touches or adds one more.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Touch {
    /// A first capture, or a recapture: the marker's earlier touches no longer count.
    Replace,
    /// One more touch, fitted with the marker's touches so far.
    Again,
}

/// Stores a capture as `touch` says.
pub(super) async fn store_touch(
    store: &Store,
    touch: Touch,
    new: NewCapture<'_>,
) -> StoreResult<i64> {
    match touch {
        Touch::Replace => store.insert_capture(new).await,
        Touch::Again => store.insert_touch_again(new).await,
    }
}

/// Each marker's touches as one row, in the order the markers were first touched: the mean
/// robot position, with the newest touch's id, source, time and burst spread.
pub(super) fn per_marker(touches: &[CaptureRow]) -> Vec<CaptureRow> {
    let mut markers: Vec<(CaptureRow, Vector3<f64>, usize)> = Vec::new();
    for touch in touches {
        let robot = Vector3::from(touch.robot_mm);
        match markers.iter_mut().find(|(c, ..)| c.marker == touch.marker) {
            Some((newest, sum, count)) => {
                *newest = touch.clone();
                *sum += robot;
                *count += 1;
            }
            None => markers.push((touch.clone(), robot, 1)),
        }
    }
    markers
        .into_iter()
        .map(|(mut row, sum, count)| {
            row.robot_mm = (sum / count as f64).into();
            row
        })
        .collect()
}

/// Every touch as a point, markers in layout order: what the fit uses.
pub(super) fn touch_points(markers: &[Marker], touches: &[CaptureRow]) -> Vec<Point> {
    markers
        .iter()
        .flat_map(|m| {
            touches
                .iter()
                .filter(move |t| t.marker == m.name)
                .map(move |t| Point {
                    name: m.name.clone(),
                    user: m.user_mm(),
                    robot: Vector3::from(t.robot_mm),
                })
        })
        .collect()
}

/// How many touches of `marker` are in force.
pub(super) fn count_of(touches: &[CaptureRow], marker: &str) -> usize {
    touches.iter().filter(|t| t.marker == marker).count()
}

impl SessionState {
    /// How many touches of `marker` the fit uses (0: not captured).
    pub fn touch_count(&self, marker: &str) -> usize {
        count_of(&self.touches, marker)
    }
}

/// What a touch again must pass: the marker has touches to add to, the tip is not at another
/// marker's place, and (unless the operator confirms) it is within `far_limit_mm` of the
/// marker's touches so far.
pub(super) fn vet_again(
    state: &SessionState,
    marker: &str,
    robot_mm: &Vector3<f64>,
    far_limit_mm: f64,
    far: FarCapture,
) -> Result<(), SessionError> {
    let Some(mean) = state.capture_of(marker) else {
        return Err(SessionError::NotTouchedYet {
            marker: marker.into(),
        });
    };
    capture_check::vet(state, marker, robot_mm, far_limit_mm, FarCapture::Confirmed)?;
    let distance_mm = (robot_mm - Vector3::from(mean.robot_mm)).norm();
    if far == FarCapture::Ask && distance_mm > far_limit_mm {
        return Err(SessionError::FarFromPrediction {
            marker: marker.into(),
            distance_mm,
            limit_mm: far_limit_mm,
            predicted_by: format!("its {} touches so far", state.touch_count(marker)),
        });
    }
    Ok(())
}

impl Context<'_> {
    /// The advice from the fourth touch, with the capture noise the touches show (`expected`)
    /// and the station's target; none before four touches.
    pub(super) async fn advice(
        &self,
        session: &CalibSession,
        touches: &[CaptureRow],
        expected: &LiveForecast,
    ) -> Result<Option<Advice>, SessionError> {
        if touches.len() < 4 {
            return Ok(None);
        }
        let target_mm = self
            .station_target(&session.station)
            .await?
            .and_then(|t| t.accuracy_mm);
        let (reference_rp_mm, _) = self.reference(&session.robot).await?;
        let plan: Vec<PlannedMarker<'_>> = session
            .markers
            .iter()
            .enumerate()
            .map(|(i, m)| PlannedMarker {
                name: &m.name,
                user: m.user_mm(),
                touches: count_of(touches, &m.name),
                added: session.is_added(i),
            })
            .collect();
        let (work_area, marker_area) = self.areas().await?;
        let advice = advice::advise(
            session.method,
            &plan,
            expected.noise.sigma_mm,
            reference_rp_mm / prediction::RP_PER_SIGMA,
            (work_area, Some(marker_area)),
            target_mm,
        );
        // Markers the forecast cannot judge (no spread) get no advice, as they get no forecast.
        match advice {
            Ok(advice) => Ok(Some(advice)),
            Err(calib::CalibError::PointCount { .. } | calib::CalibError::CollinearSet { .. }) => {
                Ok(None)
            }
            Err(other) => Err(other.into()),
        }
    }
}
