//! The study's experiment in software (paper Section 4.3, docs/calibration-math.md): how repeatably the robot
//! returns to five check poses when the user frame is re-taught every cycle with three-point,
//! five-point best fit, five-point affine and nine-point best fit, compared with the robot's
//! own reference repeatability; plus each method's accuracy against the simulator's ground
//! truth. Everything goes through [`RobotBackend`](crate::robot::RobotBackend), the
//! verification runner ([`crate::iso9283`]) and the calibration core, as an operator's session
//! would; only the reference targets and the accuracy judgement read the sim truth.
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
mod plan;
mod report;

use nalgebra::{Vector2, Vector3};
use tokio::sync::watch;

pub use crate::iso9283::{Marker, PROBE_STANDOFF_MM};
pub use layout::Layout;
pub use plan::{NewMarkers, PlanReport, reach_target};
pub use report::{AxisReport, MethodReport, ReferenceReport, StudyMethod, StudyReport};

use crate::calib::landmark::LandmarkMethod;
use crate::calib::{CalibError, Limits, Method, prediction, repeatability};
use crate::iso9283::{
    self, Measurement, Pose, RunControl, RunKind, RunResult, RunSpec, Target, VerifyError,
};
use crate::robot::sim::SimRobot;
use crate::robot::{RobotBackend, RobotError, SimControls};

/// Why the study could not run: the verification runner's reasons.
pub type StudyError = VerifyError;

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
    for (method, landmarks) in [
        (LandmarkMethod::SingleLandmark, layout.one_landmark()),
        (LandmarkMethod::MultiLandmark, layout.four_landmarks()),
    ] {
        let kind = RunKind::LandmarksPerCycle {
            method,
            landmarks,
            limits: limits.clone(),
        };
        methods.push(evaluate_landmarks(robot, kind, &checks, layout, cycles, &reference).await?);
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

/// The robot's own repeatability: a reference run to known robot coordinates above each
/// check pose, no frame involved.
async fn reference(
    robot: &SimRobot,
    checks: &[Marker],
    cycles: usize,
) -> Result<ReferenceReport, StudyError> {
    // Known robot coordinates, as the study wrote them next to its markers.
    let poses: Vec<Pose> = checks
        .iter()
        .map(|c| Pose {
            name: c.name.clone(),
            target: Target::RobotMm(robot.truth_above_marker(&c.user, PROBE_STANDOFF_MM)),
        })
        .collect();
    let result = run_to_end(robot, RunKind::Reference, poses.clone(), cycles, None).await?;
    Ok(ReferenceReport {
        rp_all_mm: result.rp_all_mm,
        rp_mm: rp_per_pose(&result),
        axes: per_axis(robot, RunKind::Reference, poses, cycles).await?,
    })
}

/// The study's Tables 1–3: RP along each user axis, from a second run measured by the
/// simulator's external 3-D sensor (the study moved its probe to face each axis in turn).
/// `None` when the robot has no such sensor.
async fn per_axis(
    robot: &SimRobot,
    kind: RunKind,
    poses: Vec<Pose>,
    cycles: usize,
) -> Result<Option<AxisReport>, StudyError> {
    if !robot.capabilities().external_3d {
        return Ok(None);
    }
    let (spec, outcome) = unattended(robot, kind, poses, cycles, Measurement::External3d).await?;
    let user_axes = robot.truth().rotation;
    let mut rp_mm: [Vec<f64>; 3] = Default::default();
    for pose in &spec.poses {
        let along: Vec<nalgebra::Vector3<f64>> = outcome
            .samples
            .iter()
            .filter(|s| s.pose == pose.name)
            .filter_map(|s| match s.reading {
                iso9283::Reading::Position { position_mm } => {
                    Some(user_axes.transpose() * position_mm)
                }
                iso9283::Reading::Probe { .. } => None,
            })
            .collect();
        for (axis, rp) in rp_mm.iter_mut().enumerate() {
            let values: Vec<f64> = along.iter().map(|p| p[axis]).collect();
            rp.push(
                repeatability::rp_1d(&pose.name, &values, None)
                    .map_err(VerifyError::calib)?
                    .rp_mm,
            );
        }
    }
    let rp_all_mm = [0, 1, 2].map(|axis| repeatability::rp_all(&rp_mm[axis]));
    Ok(Some(AxisReport { rp_mm, rp_all_mm }))
}

/// A vision method: the camera guided over the landmarks and the frame computed from what
/// it saw, every cycle; its accuracy from one such teaching.
async fn evaluate_landmarks(
    robot: &SimRobot,
    kind: RunKind,
    checks: &[Marker],
    layout: Layout,
    cycles: usize,
    reference: &ReferenceReport,
) -> Result<MethodReport, StudyError> {
    let RunKind::LandmarksPerCycle {
        method,
        landmarks,
        limits,
    } = &kind
    else {
        return Err(VerifyError::InvalidSpec {
            why: "a landmark procedure needs a landmark run".into(),
        });
    };
    let taught_once = iso9283::teach_landmarks(robot, *method, landmarks, limits).await?;
    let (accuracy_mean_mm, accuracy_max_mm) = accuracy(robot, &|u| taught_once.to_robot(u), layout);
    let poses = user_poses(checks);
    let run = run_to_end(
        robot,
        kind.clone(),
        poses.clone(),
        cycles,
        Some(reference.rp_all_mm),
    )
    .await;
    let result = match run {
        // Far from one landmark the frame errs by more than the probe can read, even with
        // the study's offset FF: the study ran its landmark method on the close set-up only.
        Err(VerifyError::Robot(e @ RobotError::ProbeOutOfRange { .. })) => {
            return Ok(MethodReport::unavailable(
                StudyMethod::Seen(*method),
                landmarks.len(),
                format!("its frame errs beyond what the probe can measure on this layout: {e}"),
            ));
        }
        other => other?,
    };
    Ok(MethodReport {
        method: StudyMethod::Seen(*method),
        points: landmarks.len(),
        rp_mm: Some(rp_per_pose(&result)),
        rp_all_mm: Some(result.rp_all_mm),
        ratio_to_reference: result.ratio_to_reference,
        accuracy_mean_mm: Some(accuracy_mean_mm),
        accuracy_max_mm: Some(accuracy_max_mm),
        predicted_ratio: None,
        floor_ratio: None,
        axes: per_axis(robot, kind, poses, cycles).await?,
        unavailable: None,
    })
}

/// The check poses in user coordinates, as a verification commands them.
fn user_poses(checks: &[Marker]) -> Vec<Pose> {
    checks
        .iter()
        .map(|c| Pose {
            name: c.name.clone(),
            target: Target::UserMm(c.user),
        })
        .collect()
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
    let taught_once = match iso9283::teach(robot, method, &procedure.markers, limits).await {
        Ok(solution) => solution,
        Err(VerifyError::Teach { source, .. })
            if matches!(*source, CalibError::CoplanarAffine { .. }) =>
        {
            // Markers on a table do not span 3-D; the reason is the core's own message.
            return Ok(MethodReport::unavailable(
                StudyMethod::Touched(method),
                points,
                source.to_string(),
            ));
        }
        Err(e) => return Err(e),
    };
    let (accuracy_mean_mm, accuracy_max_mm) = accuracy(robot, &|u| taught_once.to_robot(u), layout);
    let predicted = forecast(robot, procedure, checks, Touch::AsConfigured)?;
    let floor = forecast(robot, procedure, checks, Touch::Perfect)?;

    let kind = RunKind::ReteachPerCycle {
        method,
        markers: procedure.markers.clone(),
        limits: limits.clone(),
    };
    let poses = user_poses(checks);
    let result = run_to_end(
        robot,
        kind.clone(),
        poses.clone(),
        cycles,
        Some(reference_rp_all),
    )
    .await?;
    Ok(MethodReport {
        method: StudyMethod::Touched(method),
        points,
        rp_mm: Some(rp_per_pose(&result)),
        rp_all_mm: Some(result.rp_all_mm),
        ratio_to_reference: result.ratio_to_reference,
        accuracy_mean_mm: Some(accuracy_mean_mm),
        accuracy_max_mm: Some(accuracy_max_mm),
        predicted_ratio: Some(predicted.ratio_to_reference),
        floor_ratio: Some(floor.ratio_to_reference),
        axes: per_axis(robot, kind, poses, cycles).await?,
        unavailable: None,
    })
}

/// How the markers are touched in a forecast.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Touch {
    /// With the simulator's contact and reading noise.
    AsConfigured,
    /// Without them: only the arm's own scatter while guided, the floor for that many touches.
    Perfect,
}

/// What the first-order model ([`prediction`]) expects of the procedure, from the simulator's
/// noise where each marker and check pose is: a capture's height scatters with the contact,
/// the arm's backlash while guided and the burst's averaged reading noise; a check pose with
/// the arm's scatter there and the probe's.
fn forecast(
    robot: &SimRobot,
    procedure: &Procedure,
    checks: &[Marker],
    touch: Touch,
) -> Result<prediction::Forecast, StudyError> {
    let config = robot.config();
    let burst = crate::robot::BurstSpec::default().samples.max(1) as f64;
    let touch_variance = match touch {
        Touch::AsConfigured => {
            config.contact_sigma_mm.powi(2) + config.reading_noise_mm.powi(2) / burst
        }
        Touch::Perfect => 0.0,
    };
    let sigma_at = |user: &nalgebra::Vector3<f64>, standoff: f64| {
        robot.truth_repeatability_sigma(&robot.truth_above_marker(user, standoff))
    };
    let markers: Vec<prediction::NoisyMarker> = procedure
        .markers
        .iter()
        .map(|m| prediction::NoisyMarker {
            user: m.user,
            sigma_mm: (touch_variance + sigma_at(&m.user, 0.0).powi(2)).sqrt(),
        })
        .collect();
    let poses: Vec<prediction::CheckPose> = checks
        .iter()
        .map(|c| prediction::CheckPose {
            user: c.user,
            robot_sigma_mm: sigma_at(&c.user, PROBE_STANDOFF_MM),
        })
        .collect();
    prediction::forecast(procedure.method, &markers, &poses, config.probe_noise_mm)
        .map_err(VerifyError::calib)
}

/// A probe run of `cycles` cycles without operator control, evaluated.
async fn run_to_end(
    robot: &SimRobot,
    kind: RunKind,
    poses: Vec<Pose>,
    cycles: usize,
    reference_rp_all: Option<f64>,
) -> Result<RunResult, StudyError> {
    let (spec, outcome) = unattended(robot, kind, poses, cycles, Measurement::Probe1d).await?;
    RunResult::compute(&spec, &outcome.samples, reference_rp_all)
}

/// A run of `cycles` cycles without operator control, with its spec.
async fn unattended(
    robot: &SimRobot,
    kind: RunKind,
    poses: Vec<Pose>,
    cycles: usize,
    measurement: Measurement,
) -> Result<(RunSpec, iso9283::RunOutcome), StudyError> {
    let spec = RunSpec {
        kind,
        poses,
        cycles,
        measurement,
    };
    let (_control, watch) = watch::channel(RunControl::Run);
    let outcome = iso9283::run(robot, &spec, Vec::new(), &(), watch).await?;
    Ok((spec, outcome))
}

fn rp_per_pose(result: &RunResult) -> Vec<f64> {
    result.poses.iter().map(|p| p.repeatability.rp_mm).collect()
}

/// Mean and largest distance, over a grid covering the layout, between where the tip goes when
/// the frame sends it to a user point on the table and where that point really is on the
/// (bowed) table: the error an operator lives with after one teaching.
fn accuracy(
    robot: &SimRobot,
    to_robot: &dyn Fn(&Vector3<f64>) -> Vector3<f64>,
    layout: Layout,
) -> (f64, f64) {
    let errors: Vec<f64> = layout
        .accuracy_grid()
        .iter()
        .map(|u| {
            let reached = robot.truth_reached(&to_robot(u));
            let wanted = robot.truth_surface_point(&Vector2::new(u.x, u.y), u.z);
            (reached - wanted).norm()
        })
        .collect();
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    (mean, errors.iter().copied().fold(0.0, f64::max))
}
