//! Rigid least squares (Kabsch / Umeyama without scale): the default for 5 and more points.

use nalgebra::{Matrix3, Vector3};

use super::{CalibError, Frame, Limits, Point, geometry, point::check_points};

/// Minimises Σ |R u_i + t − r_i|² over rotations R and translations t.
///
/// Coplanar user points (all markers on a table) are the normal case; the reflection guard
/// D = diag(1, 1, sign det(V Uᵀ)) keeps R proper. Near-collinear user points are rejected,
/// because the rotation about their line is then undetermined.
pub fn best_fit(points: &[Point], limits: &Limits) -> Result<Frame, CalibError> {
    check(points, limits)?;
    Ok(fit_unchecked(points))
}

/// What a best fit needs of its points: three or more, valid, not on one line.
pub(crate) fn check(points: &[Point], limits: &Limits) -> Result<(), CalibError> {
    if points.len() < 3 {
        return Err(CalibError::PointCount {
            method: "best_fit",
            expected: "at least 3".into(),
            got: points.len(),
        });
    }
    check_points(points, limits)?;
    check_not_collinear(points, limits)
}

/// Rejects user points whose second singular value is below `collinear_ratio` of the first.
pub(crate) fn check_not_collinear(points: &[Point], limits: &Limits) -> Result<(), CalibError> {
    let [s1, s2, _] = geometry::singular_values(points.iter().map(|p| &p.user));
    let ratio = if s1 > 0.0 { s2 / s1 } else { 0.0 };
    if ratio < limits.collinear_ratio {
        return Err(CalibError::CollinearSet {
            n: points.len(),
            ratio_percent: ratio * 100.0,
            min_percent: limits.collinear_ratio * 100.0,
        });
    }
    Ok(())
}

/// The Kabsch solution for points already checked.
pub(crate) fn fit_unchecked(points: &[Point]) -> Frame {
    fit_weighted(points, |_| 1.0)
}

/// The Kabsch solution with a weight per point: Σ w_i |R u_i + t − r_i|². A marker touched k
/// times at its mean position with weight k is the same fit as every touch with weight 1.
pub(crate) fn fit_weighted(points: &[Point], weight: impl Fn(&Point) -> f64) -> Frame {
    let (sw, su, sr) = points.iter().fold(
        (0.0, Vector3::zeros(), Vector3::zeros()),
        |(sw, su, sr), p| {
            let w = weight(p);
            (sw + w, su + p.user * w, sr + p.robot * w)
        },
    );
    let (u_bar, r_bar) = (su / sw, sr / sw);
    let h = points.iter().fold(Matrix3::zeros(), |acc, p| {
        acc + (p.user - u_bar) * (p.robot - r_bar).transpose() * weight(p)
    });
    let svd = h.svd(true, true);
    // Both are requested above, so both are present.
    let (u, v_t) = (svd.u.unwrap_or_default(), svd.v_t.unwrap_or_default());
    let v = v_t.transpose();
    let mut d = Matrix3::identity();
    if (v * u.transpose()).determinant() < 0.0 {
        // Flip the axis of the smallest singular value (the one the data constrains least).
        let smallest = svd.singular_values.imin();
        d[(smallest, smallest)] = -1.0;
    }
    let rotation = v * d * u.transpose();
    Frame {
        rotation,
        translation: r_bar - rotation * u_bar,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn layout() -> Vec<Vector3<f64>> {
        [
            [0.0, 0.0],
            [200.0, 0.0],
            [200.0, 150.0],
            [0.0, 150.0],
            [100.0, 75.0],
        ]
        .iter()
        .map(|[x, y]| Vector3::new(*x, *y, 0.0))
        .collect()
    }

    #[test]
    fn recovers_a_known_frame_from_coplanar_points() {
        let truth = Frame::new(
            Rotation3::from_euler_angles(0.01, -0.02, 1.2).into_inner(),
            Vector3::new(450.0, -150.0, 20.0),
        )
        .unwrap();
        let points: Vec<Point> = layout()
            .iter()
            .enumerate()
            .map(|(i, u)| Point {
                name: format!("P{}", i + 1),
                user: *u,
                robot: truth.to_robot(u),
            })
            .collect();
        let f = best_fit(&points, &Limits::default()).unwrap();
        assert!((f.rotation - truth.rotation).norm() < 1e-12);
        assert!((f.translation - truth.translation).norm() < 1e-9);
    }

    #[test]
    fn a_mirrored_capture_still_gives_a_proper_rotation() {
        // Robot points mirrored in z: the unguarded Kabsch answer would be a reflection.
        let points: Vec<Point> = layout()
            .iter()
            .enumerate()
            .map(|(i, u)| Point {
                name: format!("P{}", i + 1),
                user: *u + Vector3::new(0.0, 0.0, (i as f64) * 3.0),
                robot: Vector3::new(u.x, u.y, -(i as f64) * 3.0),
            })
            .collect();
        let f = best_fit(&points, &Limits::default()).unwrap();
        assert!((f.rotation.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn collinear_markers_are_rejected() {
        let points: Vec<Point> = (0..4)
            .map(|i| {
                let x = i as f64 * 50.0;
                Point::new(format!("P{i}"), [x, (i % 2) as f64, 0.0], [x, 0.0, 0.0])
            })
            .collect();
        let err = best_fit(&points, &Limits::default()).unwrap_err();
        assert_eq!(err.code(), "collinear_points");
        assert!(err.to_string().contains("lie almost on one line"), "{err}");
    }
}
