//! Frames from vision landmarks: printed fiducials whose pose a wrist camera estimates
//! (docs/calibration-math.md, "Landmarks"). Two methods:
//!
//! - **single landmark**, the way the Sawyer's Robot Positioning System works: the frame is the
//!   detected pose of one landmark, moved by where the layout puts the landmark in user
//!   coordinates. A monocular pose estimate tilts by a fraction of a degree, and that tilt acts
//!   through the lever arm to every point of the work area: small next to the landmark, large
//!   far from it (the study's Tables 1–3).
//! - **multi-landmark fit**: two or more landmarks over the work area, their detected positions
//!   and orientations fitted together into one rigid frame, each term weighted by the error
//!   expected of it. The positions constrain the rotation through the landmarks' spread, which
//!   is far stiffer than any one landmark's tilt; the orientations carry what the positions do
//!   not (the turn about the line through two landmarks).
//!
//! The fit minimises Σ |R uᵢ + t − pᵢ|² / σ_p² + Σ θ(R Lᵢ, Dᵢ)² / σ_θ², with θ the angle
//! between the landmark's placed orientation carried by the frame and its detected one. With
//! |A − B|²_F ≈ 2θ² for nearby rotations this is a weighted orthogonal Procrustes problem:
//! R maximises tr(Rᵀ B), B = Σ (pᵢ − p̄)(uᵢ − ū)ᵀ/σ_p² + Σ Dᵢ Lᵢᵀ/(2σ_θ²), solved in closed form
//! by the SVD of B with a reflection guard, and t = p̄ − R ū (weighted centroids).

use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

use super::frame::angle_between_deg;
use super::point::check_vector;
use super::{CalibError, Frame, Limits, Method, Point, Solution, quality};

/// Where the layout puts a landmark: its centre in user coordinates, mm, and the turn of its
/// grid about user z, degrees. A printed landmark lies flat on the table, so its normal is
/// user z.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct PlacedLandmark {
    /// The landmark's id, as the detector reports it (printed on the landmark).
    pub id: String,
    #[schema(value_type = [f64; 3])]
    pub user_mm: Vector3<f64>,
    pub yaw_deg: f64,
}

impl PlacedLandmark {
    /// A landmark of a layout: flat on the table, its grid along user x.
    pub fn along_x(id: &str, user_mm: Vector3<f64>) -> Self {
        Self {
            id: id.to_owned(),
            user_mm,
            yaw_deg: 0.0,
        }
    }

    /// The landmark's axes in user coordinates.
    pub fn orientation(&self) -> Matrix3<f64> {
        *Rotation3::from_axis_angle(&Vector3::z_axis(), self.yaw_deg.to_radians()).matrix()
    }
}

/// A landmark as the camera saw it, in the robot base frame: its centre, mm, and its axes
/// (a proper rotation matrix whose columns are the landmark's x, y and normal).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DetectedLandmark {
    /// The id the detector read off the landmark; `None` from a detector that does not say
    /// (a single-marker node publishing one `PoseStamped`, such as aruco_ros's).
    pub id: Option<String>,
    pub position_mm: Vector3<f64>,
    pub rotation: Matrix3<f64>,
}

/// How far a detection is expected to be off: its position, mm, and its orientation,
/// degrees (one standard deviation each). The fit weights every term by them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DetectionSigma {
    pub position_mm: f64,
    pub rotation_deg: f64,
}

impl Default for DetectionSigma {
    /// A monocular fiducial estimate at about 200 mm: a few tenths of a millimetre in
    /// position, a few tenths of a degree in tilt.
    fn default() -> Self {
        Self {
            position_mm: 0.2,
            rotation_deg: 0.3,
        }
    }
}

/// One landmark: where it was placed and how it was seen.
#[derive(Clone, Debug, PartialEq)]
pub struct Sighting {
    pub placed: PlacedLandmark,
    pub detected: DetectedLandmark,
    pub sigma: DetectionSigma,
}

/// How well one landmark agrees with the fitted frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct LandmarkResidual {
    pub id: String,
    /// |M · u − p|, mm.
    pub position_mm: f64,
    /// Angle between the placed orientation carried by M and the detected one, degrees.
    pub rotation_deg: f64,
}

/// A landmark frame: the frame, each landmark's residual and, for a fit, how far the frame
/// fitted without each landmark predicts its position (leave-one-out, mm).
#[derive(Clone, Debug, PartialEq)]
pub struct LandmarkFit {
    pub frame: Frame,
    pub residuals: Vec<LandmarkResidual>,
    pub leave_one_out_mm: Option<Vec<f64>>,
}

/// How a frame is computed from landmarks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum LandmarkMethod {
    /// One landmark's pose is the frame (the Sawyer's RPS): exactly one landmark.
    SingleLandmark,
    /// Two or more landmarks fitted into one frame.
    MultiLandmark,
}

impl LandmarkMethod {
    pub fn name(self) -> &'static str {
        match self {
            LandmarkMethod::SingleLandmark => "single_landmark",
            LandmarkMethod::MultiLandmark => "multi_landmark",
        }
    }
}

/// The frame by `method` from `sightings`, with each landmark's residual (a single landmark
/// agrees with its own frame exactly, and has no leave-one-out).
pub fn solve_landmarks(
    method: LandmarkMethod,
    sightings: &[Sighting],
    limits: &Limits,
) -> Result<LandmarkFit, CalibError> {
    match (method, sightings) {
        (LandmarkMethod::SingleLandmark, [one]) => {
            let frame = single_landmark(one)?;
            Ok(LandmarkFit {
                residuals: vec![residual(&frame, one)],
                frame,
                leave_one_out_mm: None,
            })
        }
        (LandmarkMethod::SingleLandmark, _) => Err(CalibError::PointCount {
            method: method.name(),
            expected: "exactly 1 landmark".into(),
            got: sightings.len(),
        }),
        (LandmarkMethod::MultiLandmark, _) => landmark_fit(sightings, limits),
    }
}

/// A landmark frame as a calibration session keeps it: the frame with the quality report of
/// the detected positions (residuals, leave-one-out from four landmarks on, the distance
/// check, flatness, outlier), as touched points have it, plus each landmark's orientation
/// residual, degrees.
pub fn landmark_solution(
    method: LandmarkMethod,
    sightings: &[Sighting],
    limits: &Limits,
) -> Result<Solution, CalibError> {
    let fit = solve_landmarks(method, sightings, limits)?;
    let points: Vec<Point> = sightings
        .iter()
        .map(|s| Point {
            name: s.placed.id.clone(),
            user: s.placed.user_mm,
            robot: s.detected.position_mm,
        })
        .collect();
    let method = Method::from(method);
    let mut quality = quality::assess(method, &points, &fit.frame, limits, |subset| {
        let rest: Vec<Sighting> = sightings
            .iter()
            .filter(|s| subset.iter().any(|p| p.name == s.placed.id))
            .cloned()
            .collect();
        (rest.len() >= 2).then(|| fit_unchecked(&rest))
    });
    quality.rotation_residuals_deg = Some(fit.residuals.iter().map(|r| r.rotation_deg).collect());
    if method == Method::SingleLandmark {
        quality.notes.push(
            "One landmark defines the frame by its detected pose alone: nothing checks it, and \
             its tilt acts through the lever arm, so the error grows with the distance from the \
             landmark (the study's RPS: RP 1.42 mm in z). Use four landmarks for a fitted frame."
                .to_string(),
        );
    }
    Ok(Solution {
        method,
        frame: fit.frame,
        affine: None,
        quality,
    })
}

/// The frame from one landmark: M · L_user = D, so R = D · Lᵀ and t = p − R · u.
pub fn single_landmark(sighting: &Sighting) -> Result<Frame, CalibError> {
    check_sighting(sighting)?;
    let rotation = sighting.detected.rotation * sighting.placed.orientation().transpose();
    Frame::new(
        rotation,
        sighting.detected.position_mm - rotation * sighting.placed.user_mm,
    )
}

/// The weighted fit of two or more landmarks into one frame (see the module comment).
pub fn landmark_fit(sightings: &[Sighting], limits: &Limits) -> Result<LandmarkFit, CalibError> {
    if sightings.len() < 2 {
        return Err(CalibError::PointCount {
            method: "multi_landmark",
            expected: "at least 2 landmarks".into(),
            got: sightings.len(),
        });
    }
    for (i, s) in sightings.iter().enumerate() {
        check_sighting(s)?;
        for other in &sightings[..i] {
            check_apart(other, s, limits)?;
        }
    }
    let frame = fit_unchecked(sightings);
    let residuals = sightings.iter().map(|s| residual(&frame, s)).collect();
    let leave_one_out_mm = (0..sightings.len())
        .map(|i| {
            let rest: Vec<Sighting> = sightings
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, s)| s.clone())
                .collect();
            let without = fit_unchecked(&rest);
            let s = &sightings[i];
            (without.to_robot(&s.placed.user_mm) - s.detected.position_mm).norm()
        })
        .collect();
    Ok(LandmarkFit {
        frame,
        residuals,
        leave_one_out_mm: Some(leave_one_out_mm),
    })
}

/// The closed-form weighted Procrustes solution for sightings already checked.
fn fit_unchecked(sightings: &[Sighting]) -> Frame {
    let weight = |s: &Sighting| 1.0 / s.sigma.position_mm.powi(2);
    let total: f64 = sightings.iter().map(weight).sum();
    let (u_bar, p_bar) =
        sightings
            .iter()
            .fold((Vector3::zeros(), Vector3::zeros()), |(u, p), s| {
                let w = weight(s) / total;
                (u + s.placed.user_mm * w, p + s.detected.position_mm * w)
            });
    let b = sightings.iter().fold(Matrix3::zeros(), |acc, s| {
        let positions =
            (s.detected.position_mm - p_bar) * (s.placed.user_mm - u_bar).transpose() * weight(s);
        let theta = s.sigma.rotation_deg.to_radians();
        let orientation =
            s.detected.rotation * s.placed.orientation().transpose() / (2.0 * theta * theta);
        acc + positions + orientation
    });
    let svd = b.svd(true, true);
    // Both are requested above, so both are present.
    let (u, v_t) = (svd.u.unwrap_or_default(), svd.v_t.unwrap_or_default());
    let mut d = Matrix3::identity();
    if (u * v_t).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let rotation = u * d * v_t;
    Frame {
        rotation,
        translation: p_bar - rotation * u_bar,
    }
}

fn residual(frame: &Frame, s: &Sighting) -> LandmarkResidual {
    let carried = frame.rotation * s.placed.orientation();
    LandmarkResidual {
        id: s.placed.id.clone(),
        position_mm: (frame.to_robot(&s.placed.user_mm) - s.detected.position_mm).norm(),
        rotation_deg: angle_between_deg(&carried, &s.detected.rotation),
    }
}

/// Finite numbers within reach, a proper rotation, the ids matching and sigmas that can weigh.
fn check_sighting(s: &Sighting) -> Result<(), CalibError> {
    let id = &s.placed.id;
    if let Some(seen) = s.detected.id.as_ref().filter(|seen| *seen != id) {
        return Err(CalibError::InvalidFrame {
            why: format!(
                "the camera saw landmark {seen} where the layout puts {id}; move the camera above {id}"
            ),
        });
    }
    check_vector(&format!("landmark {id} user position"), &s.placed.user_mm)?;
    check_vector(
        &format!("landmark {id} detected position"),
        &s.detected.position_mm,
    )?;
    super::check_number(&format!("landmark {id} yaw"), s.placed.yaw_deg)?;
    let r = &s.detected.rotation;
    if r.iter().any(|v| !v.is_finite())
        || (r.transpose() * r - Matrix3::identity()).norm() > 1e-6
        || r.determinant() < 0.0
    {
        return Err(CalibError::InvalidFrame {
            why: format!("the detected orientation of landmark {id} is not a rotation"),
        });
    }
    for (what, sigma) in [
        ("position", s.sigma.position_mm),
        ("orientation", s.sigma.rotation_deg),
    ] {
        if !(sigma.is_finite() && sigma > 0.0) {
            return Err(CalibError::InvalidFrame {
                why: format!("the expected {what} error of landmark {id} must be above 0"),
            });
        }
    }
    Ok(())
}

/// Two landmarks with one id, or at one place, are one landmark seen twice.
fn check_apart(a: &Sighting, b: &Sighting, limits: &Limits) -> Result<(), CalibError> {
    if a.placed.id == b.placed.id {
        return Err(CalibError::DuplicateName {
            name: a.placed.id.clone(),
        });
    }
    let distance_mm = (a.placed.user_mm - b.placed.user_mm).norm();
    if distance_mm < limits.min_separation_mm {
        return Err(CalibError::TooClose {
            a: a.placed.id.clone(),
            b: b.placed.id.clone(),
            space: "user",
            distance_mm,
            min_mm: limits.min_separation_mm,
            hint: "; place the landmarks apart over the work area",
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A true frame: turned 30° about z, tilted 0.5° about x, 400 mm out.
    fn truth() -> Frame {
        let r = Rotation3::from_axis_angle(&Vector3::x_axis(), 0.5f64.to_radians())
            * Rotation3::from_axis_angle(&Vector3::z_axis(), 30f64.to_radians());
        Frame::new(*r.matrix(), Vector3::new(400.0, -50.0, 120.0)).unwrap()
    }

    fn placed(id: &str, x: f64, y: f64, yaw_deg: f64) -> PlacedLandmark {
        PlacedLandmark {
            id: id.into(),
            user_mm: Vector3::new(x, y, 0.0),
            yaw_deg,
        }
    }

    /// How `truth` shows `placed`, its orientation turned by `tilt` (radians about its own x).
    fn seen(frame: &Frame, placed: &PlacedLandmark, tilt: f64) -> Sighting {
        let turn = Rotation3::from_axis_angle(&Vector3::x_axis(), tilt);
        Sighting {
            detected: DetectedLandmark {
                id: Some(placed.id.clone()),
                position_mm: frame.to_robot(&placed.user_mm),
                rotation: frame.rotation * placed.orientation() * turn.matrix(),
            },
            placed: placed.clone(),
            sigma: DetectionSigma::default(),
        }
    }

    fn corners() -> Vec<PlacedLandmark> {
        vec![
            placed("L1", 0.0, 0.0, 0.0),
            placed("L2", 200.0, 0.0, 90.0),
            placed("L3", 200.0, 150.0, 180.0),
            placed("L4", 0.0, 150.0, -90.0),
        ]
    }

    #[test]
    fn one_exact_landmark_gives_the_true_frame() {
        let truth = truth();
        let frame = single_landmark(&seen(&truth, &placed("L1", 120.0, 80.0, 45.0), 0.0)).unwrap();
        let delta = frame.difference(&truth);
        assert!(
            delta.translation_mm < 1e-9 && delta.rotation_deg < 1e-9,
            "{delta:?}"
        );
    }

    #[test]
    fn a_tilted_single_landmark_errs_with_the_lever_arm() {
        let truth = truth();
        let tilt = 0.3f64.to_radians();
        let landmark = placed("L1", 100.0, 75.0, 0.0);
        let frame = single_landmark(&seen(&truth, &landmark, tilt)).unwrap();
        let error_at = |x: f64, y: f64| {
            let u = Vector3::new(x, y, 0.0);
            (frame.to_robot(&u) - truth.to_robot(&u)).norm()
        };
        // Next to the landmark nothing; 150 mm away along y, 150 mm × 0.3° ≈ 0.79 mm.
        assert!(error_at(100.0, 75.0) < 1e-9);
        let far = error_at(100.0, 225.0);
        assert!((far - 150.0 * tilt).abs() < 0.01, "{far}");
    }

    #[test]
    fn four_landmarks_average_their_tilts_away() {
        let truth = truth();
        let tilts = [0.3f64, -0.2, 0.25, -0.35].map(f64::to_radians);
        let sightings: Vec<Sighting> = corners()
            .iter()
            .zip(tilts)
            .map(|(p, t)| seen(&truth, p, t))
            .collect();
        let fit = landmark_fit(&sightings, &Limits::default()).unwrap();
        // Exact positions pin the frame; the tilts only show as orientation residuals.
        let delta = fit.frame.difference(&truth);
        assert!(
            delta.rotation_deg < 0.01 && delta.translation_mm < 0.01,
            "{delta:?}"
        );
        assert!(fit.residuals.iter().all(|r| r.position_mm < 0.05));
        assert!((fit.residuals[3].rotation_deg - 0.35).abs() < 0.02);
        // Each one left out is predicted from the other three within its weighted tilt's pull.
        let loo = fit.leave_one_out_mm.unwrap();
        assert!(loo.iter().all(|&d| d < 0.1), "{loo:?}");
        let single = single_landmark(&sightings[0]).unwrap();
        assert!(single.difference(&truth).rotation_deg > 0.25);
    }

    #[test]
    fn two_landmarks_need_their_orientations_for_the_turn_about_their_line() {
        let truth = truth();
        let two: Vec<Sighting> = corners()[..2]
            .iter()
            .map(|p| seen(&truth, p, 0.0))
            .collect();
        let fit = landmark_fit(&two, &Limits::default()).unwrap();
        let delta = fit.frame.difference(&truth);
        assert!(
            delta.rotation_deg < 1e-6 && delta.translation_mm < 1e-6,
            "{delta:?}"
        );
    }

    #[test]
    fn a_moved_landmark_shows_in_its_residual_and_leave_one_out() {
        let truth = truth();
        let mut sightings: Vec<Sighting> = corners().iter().map(|p| seen(&truth, p, 0.0)).collect();
        sightings[2].detected.position_mm += Vector3::new(0.0, 0.0, 3.0);
        let fit = landmark_fit(&sightings, &Limits::default()).unwrap();
        let loo = fit.leave_one_out_mm.unwrap();
        let worst = loo
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .unwrap();
        assert_eq!(worst.0, 2, "{loo:?}");
        assert!(*worst.1 > 2.5);
    }

    #[test]
    fn a_session_solution_reports_positions_like_touched_points_and_orientations_beside() {
        let truth = truth();
        let tilts = [0.3f64, -0.2, 0.25, -0.35].map(f64::to_radians);
        let mut sightings: Vec<Sighting> = corners()
            .iter()
            .zip(tilts)
            .map(|(p, t)| seen(&truth, p, t))
            .collect();
        let limits = Limits::default();
        let multi = LandmarkMethod::MultiLandmark;
        let solution = landmark_solution(multi, &sightings, &limits).unwrap();
        assert_eq!(solution.method, Method::MultiLandmark);
        assert_eq!(solution.quality.residuals_mm.len(), 4);
        let turns = solution.quality.rotation_residuals_deg.unwrap();
        assert!((turns[3] - 0.35).abs() < 0.02, "{turns:?}");

        // A landmark seen 3 mm off has the largest leave-one-out error.
        sightings[2].detected.position_mm += Vector3::new(0.0, 0.0, 3.0);
        let moved = landmark_solution(multi, &sightings, &limits).unwrap();
        let loo: Vec<f64> = moved
            .quality
            .loo_mm
            .unwrap()
            .into_iter()
            .flatten()
            .collect();
        assert_eq!(loo.len(), 4);
        let worst = (0..4).max_by(|&a, &b| loo[a].total_cmp(&loo[b]));
        assert_eq!(worst, Some(2), "{loo:?}");

        let single = LandmarkMethod::SingleLandmark;
        let one = landmark_solution(single, &sightings[..1], &limits).unwrap();
        assert_eq!(one.method, Method::SingleLandmark);
        assert!(one.quality.loo_mm.is_none());
        let notes = one.quality.notes.join(" ");
        assert!(notes.contains("grows with the distance"), "{notes}");
        assert!(landmark_solution(single, &sightings, &limits).is_err());
    }

    #[test]
    fn bad_sightings_are_refused_with_a_reason() {
        let truth = truth();
        let limits = Limits::default();
        let one = seen(&truth, &corners()[0], 0.0);
        assert!(matches!(
            landmark_fit(std::slice::from_ref(&one), &limits),
            Err(CalibError::PointCount { got: 1, .. })
        ));
        let mut twice = vec![one.clone(), one.clone()];
        twice[1].placed.user_mm.x = 100.0;
        assert!(matches!(
            landmark_fit(&twice, &limits),
            Err(CalibError::DuplicateName { .. })
        ));
        let mut close = vec![one.clone(), seen(&truth, &placed("L2", 1.0, 0.0, 0.0), 0.0)];
        assert!(matches!(
            landmark_fit(&close, &limits),
            Err(CalibError::TooClose { .. })
        ));
        close[1].detected.rotation[(0, 0)] = f64::NAN;
        let mut wrong = one.clone();
        wrong.detected.id = Some("L9".into());
        let message = single_landmark(&wrong).unwrap_err().to_string();
        assert!(
            message.contains("saw landmark L9 where the layout puts L1"),
            "{message}"
        );
        let mut skew = one.clone();
        skew.detected.rotation[(0, 1)] += 0.1;
        assert!(
            single_landmark(&skew)
                .unwrap_err()
                .to_string()
                .contains("is not a rotation")
        );
        let mut nan = one;
        nan.detected.position_mm.y = f64::NAN;
        assert!(matches!(
            single_landmark(&nan),
            Err(CalibError::NotFinite { .. })
        ));
    }
}
