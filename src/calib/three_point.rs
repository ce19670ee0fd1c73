//! The pendant method (origin, +X, XY) of FANUC, ABB, KUKA and UR: three touched points
//! define the frame exactly.

use nalgebra::{Matrix3, Vector3};

use super::{CalibError, Frame, Limits, Point, point::check_points};

/// Builds the frame from three points in the order origin O, a point X on +X, a point Y on
/// the +Y side of the XY plane.
///
/// The triad x̂ = (X − O)/|X − O|, ẑ = x̂ × (Y − O) normalised, ŷ = ẑ × x̂ (right-handed; the
/// paper's Eq. 4 is left-handed) is built from the robot points and from the user points, and
/// M maps one onto the other. With the usual pendant layout (user O = 0, X on the x axis, Y in
/// the XY plane) the user triad is the identity and t = O.
pub fn three_point(points: &[Point], limits: &Limits) -> Result<Frame, CalibError> {
    let [o, x, y] = points else {
        return Err(CalibError::PointCount {
            method: "three_point",
            expected: "exactly 3 (origin, +X, XY)".into(),
            got: points.len(),
        });
    };
    check_points(points, limits)?;
    let robot = triad(
        [o, x, y].map(|p| (p.name.as_str(), p.robot)),
        "robot",
        limits,
    )?;
    let user = triad([o, x, y].map(|p| (p.name.as_str(), p.user)), "user", limits)?;
    let rotation = robot * user.transpose();
    Frame::new(rotation, o.robot - rotation * o.user)
}

/// The right-handed orthonormal triad (columns x̂, ŷ, ẑ) of three points.
fn triad(
    [(o_name, o), (x_name, x), (y_name, y)]: [(&str, Vector3<f64>); 3],
    space: &'static str,
    limits: &Limits,
) -> Result<Matrix3<f64>, CalibError> {
    let ox = x - o;
    let oy = y - o;
    let angle_deg = ox.angle(&oy).to_degrees();
    if !(limits.min_angle_deg..=limits.max_angle_deg).contains(&angle_deg) {
        return Err(CalibError::NearlyCollinear {
            origin: o_name.into(),
            x: x_name.into(),
            y: y_name.into(),
            space,
            angle_deg,
            min_deg: limits.min_angle_deg,
            max_deg: limits.max_angle_deg,
        });
    }
    let x_hat = ox.normalize();
    let z_hat = x_hat.cross(&oy).normalize();
    let y_hat = z_hat.cross(&x_hat);
    Ok(Matrix3::from_columns(&[x_hat, y_hat, z_hat]))
}

/// Fills in the user coordinates implied by three pendant points (origin, +X, XY) when the
/// operator gives none: O = 0, X on the x axis, Y in the XY plane with y > 0. The robot points
/// get the same checks as in [`three_point`].
pub fn pendant_user_coordinates(
    points: &[Point],
    limits: &Limits,
) -> Result<Vec<Point>, CalibError> {
    let [o, x, y] = points else {
        return Err(CalibError::PointCount {
            method: "three_point",
            expected: "exactly 3 (origin, +X, XY)".into(),
            got: points.len(),
        });
    };
    let mut filled = points.to_vec();
    for p in &mut filled {
        p.user = Vector3::zeros();
    }
    // Spread the placeholders so that only the robot points are judged.
    filled[1].user = Vector3::new(limits.min_separation_mm, 0.0, 0.0);
    filled[2].user = Vector3::new(0.0, limits.min_separation_mm, 0.0);
    check_points(&filled, limits)?;
    let r = triad(
        [o, x, y].map(|p| (p.name.as_str(), p.robot)),
        "robot",
        limits,
    )?;
    let local = |p: &Point| r.transpose() * (p.robot - o.robot);
    filled[1].user = local(x);
    filled[2].user = local(y);
    Ok(filled)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pendant(o: [f64; 3], x: [f64; 3], y: [f64; 3]) -> Vec<Point> {
        let o_v = Vector3::from(o);
        let xd = (Vector3::from(x) - o_v).norm();
        vec![
            Point::new("O", [0.0, 0.0, 0.0], o),
            Point::new("X", [xd, 0.0, 0.0], x),
            // A user y that is consistent for a square layout in these tests.
            Point::new("Y", [0.0, (Vector3::from(y) - o_v).norm(), 0.0], y),
        ]
    }

    #[test]
    fn axis_aligned_points_give_a_pure_translation() {
        let pts = pendant(
            [100.0, 200.0, 10.0],
            [300.0, 200.0, 10.0],
            [100.0, 350.0, 10.0],
        );
        let f = three_point(&pts, &Limits::default()).unwrap();
        assert!((f.rotation - Matrix3::identity()).norm() < 1e-12);
        assert_eq!(f.translation, Vector3::new(100.0, 200.0, 10.0));
    }

    #[test]
    fn the_frame_is_right_handed() {
        // X along robot +y, Y towards robot −x: then user +Z must be robot +Z.
        let pts = pendant([0.0; 3], [0.0, 100.0, 0.0], [-100.0, 0.0, 0.0]);
        let f = three_point(&pts, &Limits::default()).unwrap();
        assert!((f.rotation.column(2) - Vector3::z()).norm() < 1e-12);
        assert!((f.rotation.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn near_collinear_points_are_named_with_the_angle() {
        let pts = pendant(
            [0.0; 3],
            [100.0, 0.0, 0.0],
            [150.0, 150.0 * 3.1f64.to_radians().tan(), 0.0],
        );
        let err = three_point(&pts, &Limits::default()).unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.starts_with("O, X and Y lie almost on one line (angle 3.1°"),
            "{msg}"
        );
    }

    #[test]
    fn close_points_are_named_with_the_distance() {
        let pts = pendant([0.0; 3], [0.4, 0.0, 0.0], [0.0, 100.0, 0.0]);
        let msg = three_point(&pts, &Limits::default())
            .unwrap_err()
            .to_string();
        assert!(msg.starts_with("O and X are 0.4 mm apart"), "{msg}");
        assert!(msg.contains("at least 10 mm apart"), "{msg}");
    }

    #[test]
    fn needs_exactly_three_points() {
        let mut pts = pendant([0.0; 3], [100.0, 0.0, 0.0], [0.0, 100.0, 0.0]);
        pts.pop();
        assert_eq!(
            three_point(&pts, &Limits::default()).unwrap_err().code(),
            "point_count"
        );
    }
}
