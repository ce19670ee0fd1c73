use serde::{Deserialize, Serialize};

use crate::calib::{self, CalibError, Formats, Frame, Limits, Method, Point, Quality, Solution};

/// `{"method": ..., "points": [{"name", "user": [x, y, z], "robot": [x, y, z]}, ...]}`, mm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SolveRequest {
    pub method: Method,
    pub points: Vec<PointInput>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PointInput {
    pub name: String,
    /// The marker in the user frame, mm; may be left out for `three_point` (origin, +X, XY).
    #[serde(default)]
    #[schema(min_items = 3, max_items = 3)]
    pub user: Option<[f64; 3]>,
    /// The captured robot position, mm.
    #[schema(min_items = 3, max_items = 3)]
    pub robot: [f64; 3],
}

/// The frame, its quality and every vendor format.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct SolveResponse {
    pub method: Method,
    pub frame: Frame,
    pub quality: Quality,
    pub formats: Formats,
    /// Only for the affine method: the fitted affine map itself.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub affine: Option<AffineReport>,
}

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct AffineReport {
    /// [A | b] as a homogeneous 4 × 4 matrix, row-major; `frame` is the nearest rigid frame.
    pub matrix: [[f64; 4]; 4],
    /// ‖AᵀA − I‖: how far the fitted 3 × 3 part is from a rotation.
    pub rotation_deviation: f64,
}

impl SolveRequest {
    /// The points as the core takes them; three-point user coordinates are implied when absent.
    pub fn points(&self, limits: &Limits) -> Result<Vec<Point>, CalibError> {
        let missing: Vec<&str> = self
            .points
            .iter()
            .filter(|p| p.user.is_none())
            .map(|p| p.name.as_str())
            .collect();
        let as_points = || {
            self.points
                .iter()
                .map(|p| Point::new(p.name.clone(), p.user.unwrap_or_default(), p.robot))
                .collect::<Vec<_>>()
        };
        match (self.method, missing.len()) {
            (_, 0) => Ok(as_points()),
            (Method::ThreePoint, n) if n == self.points.len() => {
                calib::pendant_user_coordinates(&as_points(), limits)
            }
            (method, _) => Err(CalibError::InvalidInput(format!(
                "{} has no user coordinates; {} needs every marker's position in the user frame (mm){}",
                missing.join(", "),
                method.name(),
                if method == Method::ThreePoint {
                    " or none of them (origin, +X, XY)"
                } else {
                    ""
                }
            ))),
        }
    }
}

impl From<&Solution> for SolveResponse {
    fn from(s: &Solution) -> Self {
        SolveResponse {
            method: s.method,
            frame: s.frame,
            quality: s.quality.clone(),
            formats: Formats::from_frame(&s.frame),
            affine: s.affine.map(|a| AffineReport {
                matrix: a.matrix,
                rotation_deviation: a.rotation_deviation,
            }),
        }
    }
}

/// Runs a solve document.
pub fn solve(request: &SolveRequest, limits: &Limits) -> Result<SolveResponse, CalibError> {
    let points = request.points(limits)?;
    calib::solve(request.method, &points, limits).map(|s| SolveResponse::from(&s))
}
