//! The study's experiment in software (paper Section 4.3, DOMAIN.md): how repeatably the robot
//! returns to five check poses when the user frame is re-taught every cycle with three-point,
//! five-point best fit, five-point affine and nine-point best fit, compared with the robot's
//! own reference repeatability; plus each method's accuracy against the simulator's ground
//! truth. Everything goes through [`RobotBackend`] and the calibration core, as an operator's
//! session would; only the reference targets and the accuracy judgement read the sim truth.
//!
//! Why three points do worse: the probe reads z, so what varies from cycle to cycle is the
//! height error of each capture (contact, backlash while hand guided) plus the arm's scatter at
//! the check pose. Three points have no redundancy: their errors go straight into the plane,
//! and at the corner opposite the origin (P3) they add up, e_X + e_Y − e_O, three times the
//! variance of one capture. A five-point best fit averages them (at most 0.7 of one capture's
//! variance at a corner, 0.2 at the centre) and nine points plateau near the reference. With
//! independent capture errors this geometry bounds the three-point / five-point RP ratio at
//! about sqrt(1.3 / 0.6) ≈ 1.5; the study's close layout shows 2.75, so its three-point
//! captures were likely worse than its five-point ones, which the simulator does not model.

mod layout;
mod report;

use nalgebra::{Vector2, Vector3};

pub use layout::{Layout, Marker};
pub use report::{MethodReport, ReferenceReport, StudyReport};

use crate::calib::{self, CalibError, Limits, Method, Point, Solution, repeatability};
use crate::robot::sim::SimRobot;
use crate::robot::{BurstSpec, RobotBackend, RobotError, SimControls};

/// Height of the probe above the marker top at a check pose, mm: the middle of its 0.2–2.2 mm
/// range, so frame errors of several tenths still read.
pub const PROBE_STANDOFF_MM: f64 = 1.2;
/// Every check pose is approached from this far straight above, mm, so backlash is taken up
/// in the same direction every time (ISO 9283).
const APPROACH_MM: f64 = 10.0;
/// The study's offset FF (Eq. 15) for a check pose whose reading is out of range, mm.
const FF_MM: f64 = 0.8;
const TRAVEL_SPEED_MM_S: f64 = 250.0;
const APPROACH_SPEED_MM_S: f64 = 20.0;

/// Why the study could not run.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error("{0}")]
    Robot(#[from] RobotError),
    #[error("{method} with {points} points: {source}")]
    Calib {
        method: &'static str,
        points: usize,
        source: Box<CalibError>,
    },
    #[error("robot {0} is not the simulator: the study needs guide to marker")]
    NotSimulated(String),
}

/// One calibration procedure of the study.
struct Procedure {
    method: Method,
    markers: Vec<Marker>,
}

/// Runs the study on `robot` (which must be fresh from its seed for the figures to repeat):
/// `cycles` cycles of the reference and of each method, over `layout`.
pub async fn run(
    robot: &SimRobot,
    layout: Layout,
    cycles: usize,
) -> Result<StudyReport, StudyError> {
    let checks = layout.five();
    let limits = Limits::default();
    let reference = reference(robot, &checks, cycles).await?;
    let procedures = [
        Procedure {
            method: Method::ThreePoint,
            markers: layout.three(),
        },
        Procedure {
            method: Method::BestFit,
            markers: layout.five(),
        },
        Procedure {
            method: Method::Affine,
            markers: layout.five(),
        },
        Procedure {
            method: Method::BestFit,
            markers: layout.nine(),
        },
    ];
    let mut methods = Vec::new();
    for p in &procedures {
        methods.push(
            evaluate(
                robot,
                p,
                &checks,
                layout,
                cycles,
                &limits,
                reference.rp_all_mm,
            )
            .await?,
        );
    }
    Ok(StudyReport {
        layout,
        cycles,
        seed: robot.config().seed,
        poses: checks.iter().map(|c| c.name.clone()).collect(),
        methods,
        reference,
    })
}

/// The robot's own repeatability: commanded straight to known robot coordinates above each
/// check pose, no frame involved.
async fn reference(
    robot: &SimRobot,
    checks: &[Marker],
    cycles: usize,
) -> Result<ReferenceReport, StudyError> {
    // Known robot coordinates, as the study wrote them next to its markers.
    let targets: Vec<Vector3<f64>> = checks
        .iter()
        .map(|c| robot.truth_above_marker(&c.user, PROBE_STANDOFF_MM))
        .collect();
    let mut readings = vec![Vec::with_capacity(cycles); checks.len()];
    for _ in 0..cycles {
        for (target, r) in targets.iter().zip(&mut readings) {
            r.push(probe_at(robot, target).await?);
        }
    }
    let rp_mm = rp_per_pose(checks, &readings)?;
    Ok(ReferenceReport {
        rp_all_mm: repeatability::rp_all(&rp_mm),
        rp_mm,
    })
}

async fn evaluate(
    robot: &SimRobot,
    procedure: &Procedure,
    checks: &[Marker],
    layout: Layout,
    cycles: usize,
    limits: &Limits,
    reference_rp_all: f64,
) -> Result<MethodReport, StudyError> {
    let method = procedure.method;
    let points = procedure.markers.len();
    let taught_once = match teach(robot, procedure, limits).await? {
        Ok(solution) => solution,
        Err(e @ CalibError::CoplanarAffine { .. }) => {
            // Markers on a table do not span 3-D; the reason is the core's own message.
            return Ok(MethodReport::unavailable(method, points, e.to_string()));
        }
        Err(source) => {
            return Err(StudyError::Calib {
                method: method.name(),
                points,
                source: Box::new(source),
            });
        }
    };
    let (accuracy_mean_mm, accuracy_max_mm) = accuracy(robot, &taught_once, layout);

    let mut readings = vec![Vec::with_capacity(cycles); checks.len()];
    for _ in 0..cycles {
        let solution =
            teach(robot, procedure, limits)
                .await?
                .map_err(|source| StudyError::Calib {
                    method: method.name(),
                    points,
                    source: Box::new(source),
                })?;
        for (check, r) in checks.iter().zip(&mut readings) {
            let target =
                solution.to_robot(&(check.user + Vector3::new(0.0, 0.0, PROBE_STANDOFF_MM)));
            r.push(probe_at(robot, &target).await?);
        }
    }
    let rp_mm = rp_per_pose(checks, &readings)?;
    let rp_all_mm = repeatability::rp_all(&rp_mm);
    Ok(MethodReport {
        method,
        points,
        rp_mm: Some(rp_mm),
        rp_all_mm: Some(rp_all_mm),
        ratio_to_reference: Some(rp_all_mm / reference_rp_all),
        accuracy_mean_mm: Some(accuracy_mean_mm),
        accuracy_max_mm: Some(accuracy_max_mm),
        unavailable: None,
    })
}

/// One teaching pass as an operator does it: guide the tip onto each marker, capture, solve.
/// The outer error is the robot's, the inner one the calibration's.
async fn teach(
    robot: &SimRobot,
    procedure: &Procedure,
    limits: &Limits,
) -> Result<Result<Solution, CalibError>, StudyError> {
    let sim: &dyn SimControls = robot
        .sim()
        .ok_or_else(|| StudyError::NotSimulated(robot.name().to_string()))?;
    let mut points = Vec::with_capacity(procedure.markers.len());
    for m in &procedure.markers {
        sim.guide_to_marker(m.user).await?;
        let capture = robot.capture(BurstSpec::default()).await?;
        points.push(Point {
            name: m.name.clone(),
            user: m.user,
            robot: capture.position_mm,
        });
    }
    Ok(calib::solve(procedure.method, &points, limits))
}

/// Approaches `target` from straight above, as every cycle does, and reads the probe. When the
/// reading is out of range, the study's Eq. 15 applies: the pose is shifted by an offset FF
/// along z and the reading corrected by it, so it still reports the distance at `target`.
async fn probe_at(robot: &SimRobot, target: &Vector3<f64>) -> Result<f64, StudyError> {
    robot
        .move_linear(
            target + Vector3::new(0.0, 0.0, APPROACH_MM),
            TRAVEL_SPEED_MM_S,
        )
        .await?;
    robot.move_linear(*target, APPROACH_SPEED_MM_S).await?;
    let first = match robot.read_probe().await {
        Err(e @ RobotError::ProbeOutOfRange { .. }) => e,
        other => return Ok(other?),
    };
    // Up first: that is safe whichever end of the range was left; down only when the probe was
    // too far away, which up then shows, so the tip never moves into the marker.
    for ff in [FF_MM, -FF_MM] {
        robot
            .move_linear(target + Vector3::new(0.0, 0.0, ff), APPROACH_SPEED_MM_S)
            .await?;
        match robot.read_probe().await {
            Ok(d) => return Ok(d - ff),
            Err(RobotError::ProbeOutOfRange { .. }) => {}
            Err(e) => return Err(e.into()),
        }
    }
    Err(first.into())
}

fn rp_per_pose(checks: &[Marker], readings: &[Vec<f64>]) -> Result<Vec<f64>, StudyError> {
    checks
        .iter()
        .zip(readings)
        .map(|(c, d)| {
            repeatability::rp_1d(&c.name, d, None)
                .map(|p| p.rp_mm)
                .map_err(|source| StudyError::Calib {
                    method: "repeatability",
                    points: d.len(),
                    source: Box::new(source),
                })
        })
        .collect()
}

/// Mean and largest distance, over a grid covering the layout, between where the tip goes when
/// the frame sends it to a user point on the table and where that point really is on the
/// (bowed) table: the error an operator lives with after one teaching.
fn accuracy(robot: &SimRobot, solution: &Solution, layout: Layout) -> (f64, f64) {
    let errors: Vec<f64> = layout
        .accuracy_grid()
        .iter()
        .map(|u| {
            let reached = robot.truth_reached(&solution.to_robot(u));
            let wanted = robot.truth_surface_point(&Vector2::new(u.x, u.y), u.z);
            (reached - wanted).norm()
        })
        .collect();
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    (mean, errors.iter().copied().fold(0.0, f64::max))
}
