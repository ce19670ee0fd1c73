//! The calibration core: pure math, no I/O, no async (docs/calibration-math.md describes it).
//!
//! Convention everywhere: P_robot = M · P_user, lengths in millimetres, M a proper rigid
//! transform (right-handed). The CLI, the wizard and the REST API all call [`solve`].

pub mod advice;
mod affine;
mod best_fit;
pub mod box_stats;
mod error;
pub mod error_map;
mod evidence;
mod formats;
mod frame;
pub mod geometry;
pub mod landmark;
pub mod new_marker;
pub mod noise;
mod plane_forecast;
mod point;
pub mod prediction;
mod quality;
pub mod repeatability;
pub mod surface;
mod three_point;
pub mod touches;

pub use affine::{AffineFit, affine_fit};
pub use best_fit::best_fit;
pub use error::CalibError;
pub use evidence::Evidence;
pub use formats::{Formats, RosTransform, Vendor, frame_from_vendor};
pub use frame::{Frame, FrameDelta};
pub use point::{Point, check_number, check_vector};
pub use quality::{Outlier, PairDistance, Quality, distance_check, rms};
pub use three_point::{pendant_user_coordinates, three_point};

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use quality::Fitted;

/// How a frame is computed from the captured points.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Origin, +X, XY: the pendant method; exactly three points.
    ThreePoint,
    /// Rigid least squares over N ≥ 3 points: the default for five and more.
    BestFit,
    /// The study's 12-parameter affine fit, for comparison only.
    Affine,
    /// One vision landmark's detected pose is the frame (the Sawyer's RPS).
    SingleLandmark,
    /// Two or more vision landmarks fitted into one frame.
    MultiLandmark,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::ThreePoint => "three_point",
            Method::BestFit => "best_fit",
            Method::Affine => "affine",
            Method::SingleLandmark => "single_landmark",
            Method::MultiLandmark => "multi_landmark",
        }
    }

    /// The landmark method this is, for a frame computed from camera detections rather than
    /// touched points.
    pub fn landmark(self) -> Option<landmark::LandmarkMethod> {
        match self {
            Method::SingleLandmark => Some(landmark::LandmarkMethod::SingleLandmark),
            Method::MultiLandmark => Some(landmark::LandmarkMethod::MultiLandmark),
            Method::ThreePoint | Method::BestFit | Method::Affine => None,
        }
    }
}

impl From<landmark::LandmarkMethod> for Method {
    fn from(method: landmark::LandmarkMethod) -> Self {
        match method {
            landmark::LandmarkMethod::SingleLandmark => Method::SingleLandmark,
            landmark::LandmarkMethod::MultiLandmark => Method::MultiLandmark,
        }
    }
}

/// The thresholds of every check; the server reads them from its configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Limits {
    /// Markers closer than this (mm) are rejected.
    pub min_separation_mm: f64,
    /// Three-point: the angle at the origin must lie within [min, max] degrees.
    pub min_angle_deg: f64,
    pub max_angle_deg: f64,
    /// N-point: the second singular value of the centred user points must be at least this
    /// fraction of the first (and the third, for the affine fit).
    pub collinear_ratio: f64,
    /// Distance check: a pair whose user and robot distances differ by more (mm) is flagged.
    pub distance_tolerance_mm: f64,
    /// Outlier rule: leave-one-out error at least this many times the others' median ...
    pub outlier_ratio: f64,
    /// ... and at least this large (mm).
    pub outlier_min_mm: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            min_separation_mm: 10.0,
            min_angle_deg: 10.0,
            max_angle_deg: 170.0,
            collinear_ratio: 0.05,
            distance_tolerance_mm: 1.0,
            outlier_ratio: 3.0,
            outlier_min_mm: 0.1,
        }
    }
}

/// A computed frame with its quality.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    pub method: Method,
    /// The rigid frame. For the affine method: the rotation nearest to its 3 × 3 part,
    /// placed so that the centroids match, since vendors accept only rigid frames.
    pub frame: Frame,
    /// The affine map itself, for the affine method.
    pub affine: Option<AffineFit>,
    pub quality: Quality,
}

impl Solution {
    /// Where the robot should go for a user point: M · u (the affine map for that method).
    pub fn to_robot(&self, user: &Vector3<f64>) -> Vector3<f64> {
        match &self.affine {
            Some(a) => a.to_robot(user),
            None => self.frame.to_robot(user),
        }
    }
}

impl Fitted for Frame {
    fn predict(&self, user: &Vector3<f64>) -> Vector3<f64> {
        self.to_robot(user)
    }
}

impl Fitted for AffineFit {
    fn predict(&self, user: &Vector3<f64>) -> Vector3<f64> {
        self.to_robot(user)
    }
}

/// Computes the frame and its quality report with the given method.
pub fn solve(method: Method, points: &[Point], limits: &Limits) -> Result<Solution, CalibError> {
    match method {
        Method::ThreePoint => {
            let frame = three_point(points, limits)?;
            let quality = quality::assess(method, points, &frame, limits, |_| None::<Frame>);
            Ok(Solution {
                method,
                frame,
                affine: None,
                quality,
            })
        }
        Method::BestFit => best_fit_solution(points, |_| 1.0, limits),
        Method::Affine => {
            let fit = affine_fit(points, limits)?;
            let quality = quality::assess(method, points, &fit, limits, |subset| {
                affine_fit(subset, limits).ok()
            });
            Ok(Solution {
                method,
                frame: nearest_rigid(&fit, points),
                affine: Some(fit),
                quality,
            })
        }
        Method::SingleLandmark | Method::MultiLandmark => Err(CalibError::InvalidInput(format!(
            "{} computes a frame from landmark detections (position and orientation), not from \
             touched points; use the landmark solve (POST /api/v1/solve/landmarks)",
            method.name()
        ))),
    }
}

/// The best fit with a weight per point (a marker's touch count, [`touches`]), and its quality:
/// every leave-one-out refit keeps the other points' weights.
fn best_fit_solution(
    points: &[Point],
    weight: impl Fn(&Point) -> f64 + Copy,
    limits: &Limits,
) -> Result<Solution, CalibError> {
    best_fit::check(points, limits)?;
    let frame = best_fit::fit_weighted(points, weight);
    let quality = quality::assess(Method::BestFit, points, &frame, limits, |subset| {
        best_fit::check_not_collinear(subset, limits)
            .ok()
            .map(|()| best_fit::fit_weighted(subset, weight))
    });
    Ok(Solution {
        method: Method::BestFit,
        frame,
        affine: None,
        quality,
    })
}

/// The rotation nearest to the affine 3 × 3 part (polar decomposition), with the translation
/// that maps the user centroid onto the robot centroid.
fn nearest_rigid(fit: &AffineFit, points: &[Point]) -> Frame {
    let svd = fit.linear().svd(true, true);
    let (u, v_t) = (svd.u.unwrap_or_default(), svd.v_t.unwrap_or_default());
    let mut d = Matrix3::identity();
    if (u * v_t).determinant() < 0.0 {
        let smallest = svd.singular_values.imin();
        d[(smallest, smallest)] = -1.0;
    }
    let rotation = u * d * v_t;
    let n = points.len() as f64;
    let u_bar = points.iter().map(|p| p.user).sum::<Vector3<f64>>() / n;
    let r_bar = points.iter().map(|p| p.robot).sum::<Vector3<f64>>() / n;
    Frame {
        rotation,
        translation: r_bar - rotation * u_bar,
    }
}
