//! The study's general 12-parameter fit B = M · A (Eq. 6–8), kept only as a comparison
//! method: it absorbs noise into shear and scale, and is undetermined for coplanar markers.

use nalgebra::{Matrix3, Matrix3x4, Matrix4, Vector3, Vector4};
use serde::Serialize;

use super::{CalibError, Limits, Point, geometry, point::check_points};

/// An affine map p_robot = A · p_user + b, with how far A is from a rotation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct AffineFit {
    /// The 3 × 4 map [A | b] as a 4 × 4 homogeneous matrix, row-major.
    pub matrix: [[f64; 4]; 4],
    /// ‖AᵀA − I‖ (Frobenius): 0 for a rigid map; scale and shear make it grow.
    pub rotation_deviation: f64,
    #[serde(skip)]
    linear: Matrix3<f64>,
    #[serde(skip)]
    offset: Vector3<f64>,
}

impl AffineFit {
    pub fn to_robot(&self, user: &Vector3<f64>) -> Vector3<f64> {
        self.linear * user + self.offset
    }

    /// The 3 × 3 part A.
    pub fn linear(&self) -> Matrix3<f64> {
        self.linear
    }

    pub fn offset(&self) -> Vector3<f64> {
        self.offset
    }
}

/// Least squares M = B Aᵀ (A Aᵀ)⁻¹ over homogeneous user points A (4 × N) and robot points
/// B (3 × N). Refused unless at least 4 user points span 3-D.
pub fn affine_fit(points: &[Point], limits: &Limits) -> Result<AffineFit, CalibError> {
    if points.len() < 4 {
        return Err(CalibError::PointCount {
            method: "affine",
            expected: "at least 4, not all in one plane".into(),
            got: points.len(),
        });
    }
    check_points(points, limits)?;
    let users: Vec<Vector3<f64>> = points.iter().map(|p| p.user).collect();
    let spread = geometry::spread(&users);
    let [s1, _, s3] = spread.singular_values;
    if s3 < limits.collinear_ratio * s1 {
        let normal = spread.axes.column(2);
        let thickness_mm = users
            .iter()
            .map(|u| (u - spread.centroid).dot(&normal).abs())
            .fold(0.0, f64::max);
        return Err(CalibError::CoplanarAffine {
            n: points.len(),
            thickness_mm,
        });
    }
    let (mut aat, mut bat) = (Matrix4::zeros(), Matrix3x4::zeros());
    for p in points {
        let a = Vector4::new(p.user.x, p.user.y, p.user.z, 1.0);
        aat += a * a.transpose();
        bat += p.robot * a.transpose();
    }
    let inverse = aat.try_inverse().ok_or(CalibError::CoplanarAffine {
        n: points.len(),
        thickness_mm: 0.0,
    })?;
    let m = bat * inverse;
    let linear: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    let offset: Vector3<f64> = m.column(3).into_owned();
    let rotation_deviation = (linear.transpose() * linear - Matrix3::identity()).norm();
    let matrix = std::array::from_fn(|r| {
        std::array::from_fn(|c| {
            if r < 3 {
                m[(r, c)]
            } else if c == 3 {
                1.0
            } else {
                0.0
            }
        })
    });
    Ok(AffineFit {
        matrix,
        rotation_deviation,
        linear,
        offset,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coplanar_markers_are_refused_with_the_reason() {
        let points: Vec<Point> = [
            [0.0, 0.0],
            [200.0, 0.0],
            [200.0, 150.0],
            [0.0, 150.0],
            [100.0, 75.0],
        ]
        .iter()
        .enumerate()
        .map(|(i, [x, y])| Point::new(format!("P{}", i + 1), [*x, *y, 0.0], [*x, *y, 5.0]))
        .collect();
        let err = affine_fit(&points, &Limits::default()).unwrap_err();
        assert_eq!(err.code(), "coplanar_points");
        assert!(
            err.to_string().contains("lie within 0.00 mm of one plane"),
            "{err}"
        );
    }

    #[test]
    fn recovers_a_known_affine_map_and_measures_its_shear() {
        let a = Matrix3::new(1.0, 0.01, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        let b = Vector3::new(10.0, 20.0, 30.0);
        let users = [
            [0.0, 0.0, 0.0],
            [200.0, 0.0, 0.0],
            [0.0, 150.0, 0.0],
            [0.0, 0.0, 100.0],
            [100.0, 75.0, 50.0],
        ];
        let points: Vec<Point> = users
            .iter()
            .enumerate()
            .map(|(i, u)| {
                let r = a * Vector3::from(*u) + b;
                Point::new(format!("P{i}"), *u, [r.x, r.y, r.z])
            })
            .collect();
        let fit = affine_fit(&points, &Limits::default()).unwrap();
        assert!((fit.linear() - a).norm() < 1e-9);
        assert!((fit.offset() - b).norm() < 1e-7);
        // AᵀA − I has 0.01 at (0,1) and (1,0) and 0.0001 at (1,1).
        let expected = (2.0 * 0.01f64.powi(2) + 0.0001f64.powi(2)).sqrt();
        assert!((fit.rotation_deviation - expected).abs() < 1e-9);
    }
}
