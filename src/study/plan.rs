//! Reach a target, then stop (issue 17), measured on the simulator: touch a layout's markers
//! as an operator following the capture screen's advice would (the first four touches in
//! layout order, then whatever [`advice::advise`] says, with the capture noise the touches so far
//! show) until it says the target is reached; then re-teach that very plan of touches every
//! cycle of an ISO 9283 run and measure its RP against the robot's reference.

use nalgebra::Vector3;
use serde::Serialize;

use super::{Layout, Marker, StudyError, reference, run_to_end, user_poses};
use crate::calib::advice::{self, Action, PlannedMarker};
use crate::calib::error_map::WorkArea;
use crate::calib::new_marker;
use crate::calib::touches::solve_touched;
use crate::calib::{Limits, Method, Point, noise, prediction};
use crate::iso9283::{RunKind, VerifyError};
use crate::robot::sim::SimRobot;
use crate::robot::{BurstSpec, RobotBackend, SimControls};

/// The advice is first given at the fourth touch.
const ADVICE_FROM: usize = 4;

/// What following the advice gave on one procedure.
#[derive(Clone, Debug, Serialize)]
pub struct PlanReport {
    pub layout: Layout,
    pub method: Method,
    /// The procedure's markers, with any the advice added.
    pub markers: usize,
    /// The target as a ratio to the robot's reference repeatability, and in mm.
    pub target_ratio: f64,
    pub target_mm: f64,
    /// The robot's measured reference RP_all, mm.
    pub reference_rp_mm: f64,
    /// Whether the advice said "compute" within `max_touches`.
    pub reached: bool,
    /// Touches per marker when it stopped, in layout order (0: never touched).
    pub touches: Vec<(String, usize)>,
    pub total_touches: usize,
    /// The worst expected RP over the work area when it stopped, mm.
    pub expected_worst_mm: Option<f64>,
    /// The measured RP_all of the re-taught plan over the five check poses, mm, and its
    /// ratio to the reference.
    pub rp_all_mm: f64,
    pub ratio_to_reference: Option<f64>,
    pub cycles: usize,
}

/// Whether the advice may add markers the procedure does not have.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NewMarkers {
    /// Within the rectangle the check poses span, as the wizard allows within the layouts'.
    Allowed,
    /// The procedure's markers only.
    None,
}

/// Follows the advice for `method` over `markers` of `layout` on `robot` toward a target of
/// `target_ratio` × the measured reference (over the area round the five check poses), at most
/// `max_touches` touches, then measures the plan re-taught every cycle for `cycles` cycles.
pub async fn reach_target(
    robot: &SimRobot,
    layout: Layout,
    (method, markers, new_markers): (Method, &[Marker], NewMarkers),
    target_ratio: f64,
    max_touches: usize,
    cycles: usize,
) -> Result<PlanReport, StudyError> {
    let checks = layout.five();
    let limits = Limits::default();
    let reference = reference(robot, &checks, cycles).await?;
    let target_mm = target_ratio * reference.rp_all_mm;
    let robot_sigma_mm = reference.rp_all_mm / prediction::RP_PER_SIGMA;
    let config = robot.config();
    let burst = BurstSpec::default().samples.max(1) as f64;
    let touch_sigma_mm =
        (config.contact_sigma_mm.powi(2) + config.reading_noise_mm.powi(2) / burst).sqrt();
    let assumed_sigma_mm = touch_sigma_mm.hypot(robot_sigma_mm);
    let check_users: Vec<Vector3<f64>> = checks.iter().map(|c| c.user).collect();
    let area = WorkArea::around(&check_users);

    // The layout's markers and any the advice adds (A1, A2, …), with their touches.
    let layout_markers = markers.len();
    let mut markers = markers.to_vec();
    let mut counts = vec![0usize; markers.len()];
    let mut touches: Vec<Point> = Vec::new();
    let mut advice = None;
    while touches.len() < max_touches {
        let next = if touches.len() < ADVICE_FROM.min(markers.len()) {
            touches.len()
        } else {
            let sigma_mm = solve_touched(Method::BestFit, &touches, &limits)
                .ok()
                .and_then(|fit| noise::estimate(assumed_sigma_mm, &fit.frame, &touches))
                .map_or(assumed_sigma_mm, |e| e.sigma_mm);
            let plan: Vec<PlannedMarker<'_>> = markers
                .iter()
                .zip(&counts)
                .enumerate()
                .map(|(i, (m, &touches))| PlannedMarker {
                    name: &m.name,
                    user: m.user,
                    touches,
                    added: i >= layout_markers,
                })
                .collect();
            let a = advice::advise(
                method,
                &plan,
                sigma_mm,
                robot_sigma_mm,
                (
                    area,
                    WorkArea::spanned(&check_users).filter(|_| new_markers == NewMarkers::Allowed),
                ),
                Some(target_mm),
            )
            .map_err(VerifyError::calib)?;
            let chosen = match &a.action {
                Action::Compute => None,
                Action::Touch { marker, .. } | Action::TouchAgain { marker, .. } => {
                    markers.iter().position(|m| &m.name == marker)
                }
                Action::AddMarker { x_mm, y_mm } => {
                    markers.push(Marker {
                        name: new_marker::added_name(markers.len() - layout_markers + 1),
                        user: Vector3::new(*x_mm, *y_mm, 0.0),
                    });
                    counts.push(0);
                    Some(markers.len() - 1)
                }
            };
            advice = Some(a);
            match chosen {
                Some(i) => i,
                None => break,
            }
        };
        touches.push(touch(robot, &markers[next]).await?);
        counts[next] += 1;
        advice = None;
    }
    let reached = advice.as_ref().is_some_and(|a| a.action == Action::Compute);
    let plan: Vec<Marker> = markers
        .iter()
        .zip(&counts)
        .flat_map(|(m, &k)| std::iter::repeat_n(m.clone(), k))
        .collect();
    let kind = RunKind::ReteachPerCycle {
        method,
        markers: plan,
        limits,
    };
    let result = run_to_end(
        robot,
        kind,
        user_poses(&checks),
        cycles,
        Some(reference.rp_all_mm),
    )
    .await?;
    let expected_worst_mm = match &advice {
        Some(a) => a.now.map(|e| e.worst_mm),
        // The touches ran out before the advice had its say on the last one.
        None => {
            let plan: Vec<(Vector3<f64>, usize)> = markers
                .iter()
                .zip(&counts)
                .map(|(m, &k)| (m.user, k))
                .collect();
            advice::expected_rp(method, &plan, assumed_sigma_mm, robot_sigma_mm, area)
                .map(|e| e.worst_mm)
        }
    };
    Ok(PlanReport {
        layout,
        method,
        markers: markers.len(),
        target_ratio,
        target_mm,
        reference_rp_mm: reference.rp_all_mm,
        reached,
        touches: markers
            .iter()
            .zip(&counts)
            .map(|(m, &k)| (m.name.clone(), k))
            .collect(),
        total_touches: counts.iter().sum(),
        expected_worst_mm,
        rp_all_mm: result.rp_all_mm,
        ratio_to_reference: result.ratio_to_reference,
        cycles,
    })
}

/// One touch as the operator makes it: the tip guided onto the marker, a capture.
async fn touch(robot: &SimRobot, marker: &Marker) -> Result<Point, StudyError> {
    robot.guide_to_marker(marker.user).await?;
    let capture = robot.capture(BurstSpec::default()).await?;
    Ok(Point {
        name: marker.name.clone(),
        user: marker.user,
        robot: capture.position_mm,
    })
}
