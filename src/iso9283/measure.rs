//! One pose of one cycle: approach the target the same way every time, wait until still,
//! measure; and the unattended re-teaching that "re-teach per cycle" does.

use std::time::Duration;

use nalgebra::Vector3;
use tokio::time::Instant;

use super::{Marker, Measurement, Reading, VerifyError};
use crate::calib::landmark::{
    DetectionSigma, LandmarkMethod, PlacedLandmark, Sighting, solve_landmarks,
};
use crate::calib::{self, Frame, Limits, Method, Point, Solution};
use crate::robot::{BurstSpec, RobotBackend, RobotError};

/// Every pose is approached from this far straight above, mm, so backlash is taken up in the
/// same direction every time (ISO 9283).
const APPROACH_MM: f64 = 10.0;
/// The study's offset FF (Eq. 15) for a pose whose reading is out of range, mm.
const FF_MM: f64 = 0.8;
const TRAVEL_SPEED_MM_S: f64 = 250.0;
const APPROACH_SPEED_MM_S: f64 = 20.0;
/// How long a robot may take to report standing still after a move has returned.
const STILL_TIMEOUT: Duration = Duration::from_secs(5);
const STILL_POLL: Duration = Duration::from_millis(50);

/// Approaches `target_mm` (robot frame) from straight above and measures the arrival.
pub(crate) async fn measure_at(
    robot: &dyn RobotBackend,
    measurement: Measurement,
    target_mm: &Vector3<f64>,
) -> Result<Reading, VerifyError> {
    robot
        .move_linear(
            target_mm + Vector3::new(0.0, 0.0, APPROACH_MM),
            TRAVEL_SPEED_MM_S,
        )
        .await?;
    settle_at(robot, target_mm).await?;
    Ok(match measurement {
        Measurement::Probe1d => probe(robot, target_mm).await?,
        Measurement::External3d => Reading::Position {
            position_mm: robot.read_external_3d().await?,
        },
    })
}

/// Moves slowly to `target_mm` and waits until the robot reports standing still.
async fn settle_at(robot: &dyn RobotBackend, target_mm: &Vector3<f64>) -> Result<(), RobotError> {
    robot.move_linear(*target_mm, APPROACH_SPEED_MM_S).await?;
    let deadline = Instant::now() + STILL_TIMEOUT;
    while !robot.is_still().await? {
        if Instant::now() >= deadline {
            return Err(RobotError::Timeout {
                robot: robot.name().to_string(),
                what: format!(
                    "it did not stand still within {:.0} s of arriving",
                    STILL_TIMEOUT.as_secs_f64()
                ),
            });
        }
        tokio::time::sleep(STILL_POLL).await;
    }
    Ok(())
}

/// Reads the probe at the target. When the reading is out of range, the study's Eq. 15 applies:
/// the pose is shifted by an offset FF along z and the reading corrected by it, so it still
/// reports the distance at the target.
async fn probe(robot: &dyn RobotBackend, target_mm: &Vector3<f64>) -> Result<Reading, VerifyError> {
    let first = match robot.read_probe().await {
        Err(e @ RobotError::ProbeOutOfRange { .. }) => e,
        other => {
            return Ok(Reading::Probe {
                distance_mm: other?,
                offset_mm: 0.0,
            });
        }
    };
    // Up first: that is safe whichever end of the range was left; down only when the probe was
    // too far away, which up then shows, so the tip never moves into the marker.
    for ff in [FF_MM, -FF_MM] {
        settle_at(robot, &(target_mm + Vector3::new(0.0, 0.0, ff))).await?;
        match robot.read_probe().await {
            Ok(d) => {
                return Ok(Reading::Probe {
                    distance_mm: d - ff,
                    offset_mm: ff,
                });
            }
            Err(RobotError::ProbeOutOfRange { .. }) => {}
            Err(e) => return Err(e.into()),
        }
    }
    Err(first.into())
}

/// One teaching pass as an operator does it, unattended: guide the tip onto each marker,
/// capture, solve. A marker listed more than once is touched that many times, and the fit
/// uses every touch ([`calib::touches`]). Only a backend with simulator controls can guide
/// itself.
pub async fn teach(
    robot: &dyn RobotBackend,
    method: Method,
    markers: &[Marker],
    limits: &Limits,
) -> Result<Solution, VerifyError> {
    let sim = robot.sim().ok_or_else(|| VerifyError::Unable {
        robot: robot.name().to_string(),
        why: "it cannot re-capture markers unattended (only the simulator can)".into(),
    })?;
    let mut points = Vec::with_capacity(markers.len());
    for m in markers {
        sim.guide_to_marker(m.user).await?;
        let capture = robot.capture(BurstSpec::default()).await?;
        points.push(Point {
            name: m.name.clone(),
            user: m.user,
            robot: capture.position_mm,
        });
    }
    calib::touches::solve_touched(method, &points, limits).map_err(|source| VerifyError::Teach {
        method: method.name(),
        points: markers.len(),
        source: Box::new(source),
    })
}

/// Re-teaching with landmarks, unattended: the camera is guided over each landmark (which the
/// simulator lays on its table first) and the frame computed from what it saw.
pub async fn teach_landmarks(
    robot: &dyn RobotBackend,
    method: LandmarkMethod,
    landmarks: &[PlacedLandmark],
    limits: &Limits,
) -> Result<Frame, VerifyError> {
    let sim = robot.sim().ok_or_else(|| VerifyError::Unable {
        robot: robot.name().to_string(),
        why: "it cannot guide its camera over landmarks unattended (only the simulator can)".into(),
    })?;
    let mut sightings = Vec::with_capacity(landmarks.len());
    for placed in landmarks {
        sim.place_landmark(placed);
        sim.guide_camera_above(placed.user_mm).await?;
        sightings.push(Sighting {
            placed: placed.clone(),
            detected: robot.detect_landmark().await?,
            sigma: DetectionSigma::default(),
        });
    }
    solve_landmarks(method, &sightings, limits)
        .map(|fit| fit.frame)
        .map_err(|source| VerifyError::Teach {
            method: method.name(),
            points: landmarks.len(),
            source: Box::new(source),
        })
}
