//! Markers touched more than once (docs/calibration-math.md, "Repeated touches"). Every touch
//! is an observation: the best fit minimises Σ over every touch j of every marker m of
//! |R u_m + t − r_mj|², which equals Σ_m k_m |R u_m + t − r̄_m|² plus a constant (the touches'
//! spread about their mean r̄_m). So the fit is that of each marker's mean touch weighted by its
//! count k_m, and quality stays per marker: the residual of its mean, and leave-one-out with all
//! its touches left out together.

use nalgebra::Vector3;

use super::prediction::NoisyMarker;
use super::{CalibError, Limits, Method, Point, Solution};

/// A marker with the mean of its touches (robot frame, mm) and how many there are.
#[derive(Clone, Debug, PartialEq)]
pub struct TouchedMarker {
    pub point: Point,
    pub touches: usize,
}

/// The touches grouped by marker name, in the order each marker first appears; the user
/// position is the first touch's (every touch of a marker names the same one).
pub fn group(touches: &[Point]) -> Vec<TouchedMarker> {
    let mut markers: Vec<(Point, Vector3<f64>, usize)> = Vec::new();
    for touch in touches {
        match markers.iter_mut().find(|(p, ..)| p.name == touch.name) {
            Some((_, sum, count)) => {
                *sum += touch.robot;
                *count += 1;
            }
            None => markers.push((touch.clone(), touch.robot, 1)),
        }
    }
    markers
        .into_iter()
        .map(|(mut point, sum, touches)| {
            point.robot = sum / touches as f64;
            TouchedMarker { point, touches }
        })
        .collect()
}

/// Fits `method` to every touch of every marker: the best fit weighs each marker's mean by its
/// touch count; three points are exact through the three means. The quality report lists
/// the markers in the order they first appear in `touches`. (The affine fit, which no session
/// uses, fits the means unweighted.)
pub fn solve_touched(
    method: Method,
    touches: &[Point],
    limits: &Limits,
) -> Result<Solution, CalibError> {
    let markers = group(touches);
    let means: Vec<Point> = markers.iter().map(|m| m.point.clone()).collect();
    if method != Method::BestFit {
        return super::solve(method, &means, limits);
    }
    let count = |p: &Point| {
        markers
            .iter()
            .find(|m| m.point.name == p.name)
            .map_or(1.0, |m| m.touches as f64)
    };
    super::best_fit_solution(&means, count, limits)
}

/// The first-order model's markers for a plan of touches (user position, touch count), each
/// touch with height σ `sigma_mm`: for the (weighted) best fit one marker per touch, which is
/// exactly its weighted plane fit; for three points each mean, whose σ is σ / √k. Landmark
/// methods are modelled as three points (one place each), and [`super::prediction`] refuses them.
pub fn noisy_touches(
    method: Method,
    plan: &[(Vector3<f64>, usize)],
    sigma_mm: f64,
) -> Vec<NoisyMarker> {
    match method {
        Method::ThreePoint | Method::SingleLandmark | Method::MultiLandmark => plan
            .iter()
            .map(|&(user, k)| NoisyMarker {
                user,
                sigma_mm: sigma_mm / (k.max(1) as f64).sqrt(),
            })
            .collect(),
        Method::BestFit | Method::Affine => plan
            .iter()
            .flat_map(|&(user, k)| std::iter::repeat_n(NoisyMarker { user, sigma_mm }, k.max(1)))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::Rotation3;

    use super::*;
    use crate::calib::{Frame, prediction};

    fn truth() -> Frame {
        Frame::new(
            Rotation3::from_euler_angles(0.01, -0.02, 0.7).into_inner(),
            Vector3::new(450.0, -150.0, 20.0),
        )
        .unwrap()
    }

    const FIVE: [(f64, f64); 5] = [
        (0.0, 0.0),
        (200.0, 0.0),
        (200.0, 150.0),
        (0.0, 150.0),
        (100.0, 75.0),
    ];

    /// Marker `i` of the five touched with height error `dz`, mm.
    fn touch(i: usize, dz: f64) -> Point {
        let (x, y) = FIVE[i];
        let user = Vector3::new(x, y, 0.0);
        Point {
            name: format!("P{}", i + 1),
            user,
            robot: truth().to_robot(&user) + Vector3::new(0.0, 0.0, dz),
        }
    }

    #[test]
    fn a_marker_touched_twice_counts_twice_in_the_fit() {
        let limits = Limits::default();
        // P1 touched twice (+0.1 and +0.3 mm): the fit over the mean with weight 2 is the
        // least-squares fit over all six touches.
        let mut touches: Vec<Point> = (0..5).map(|i| touch(i, 0.0)).collect();
        touches[0] = touch(0, 0.1);
        touches.push(touch(0, 0.3));
        let fit = solve_touched(Method::BestFit, &touches, &limits).unwrap();
        let objective = |f: &Frame| -> f64 {
            touches
                .iter()
                .map(|p| (f.to_robot(&p.user) - p.robot).norm_squared())
                .sum()
        };
        // Any small change of the frame raises the sum over every touch.
        let best = objective(&fit.frame);
        for (axis, step) in [(0, 1e-5), (1, -1e-5), (2, 1e-5)] {
            let mut turned = fit.frame;
            let mut angles = [0.0; 3];
            angles[axis] = step;
            turned.rotation = Rotation3::from_euler_angles(angles[0], angles[1], angles[2])
                .into_inner()
                * turned.rotation;
            assert!(objective(&turned) > best);
            let mut moved = fit.frame;
            moved.translation[axis] += step;
            assert!(objective(&moved) > best);
        }
        // The unweighted fit of the five means is another frame.
        let means: Vec<Point> = group(&touches).into_iter().map(|m| m.point).collect();
        assert!((means[0].robot.z - truth().to_robot(&means[0].user).z - 0.2).abs() < 1e-12);
        let plain = crate::calib::solve(Method::BestFit, &means, &limits).unwrap();
        assert!((plain.frame.translation - fit.frame.translation).norm() > 1e-4);
        // One entry per marker, leave-one-out included.
        assert_eq!(fit.quality.residuals_mm.len(), 5);
        assert_eq!(fit.quality.loo_mm.as_ref().map(Vec::len), Some(5));
    }

    #[test]
    fn leave_one_out_leaves_every_touch_of_the_marker_out() {
        let limits = Limits::default();
        // P5 touched three times, all 0.5 mm high: left out as a whole, the other four
        // (exact) predict it 0.5 mm off; left out one touch at a time it would hide itself.
        let mut touches: Vec<Point> = (0..4).map(|i| touch(i, 0.0)).collect();
        touches.extend((0..3).map(|_| touch(4, 0.5)));
        let fit = solve_touched(Method::BestFit, &touches, &limits).unwrap();
        let loo = fit.quality.loo_mm.unwrap();
        let p5 = loo[4].unwrap();
        assert!((p5 - 0.5).abs() < 1e-9, "{p5}");
    }

    #[test]
    fn one_touch_each_is_the_plain_fit() {
        let limits = Limits::default();
        let touches: Vec<Point> = (0..5).map(|i| touch(i, 0.01 * i as f64)).collect();
        let a = solve_touched(Method::BestFit, &touches, &limits).unwrap();
        let b = crate::calib::solve(Method::BestFit, &touches, &limits).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn a_second_touch_halves_that_markers_variance_in_the_forecast() {
        let users: Vec<Vector3<f64>> = FIVE.iter().map(|&(x, y)| Vector3::new(x, y, 0.0)).collect();
        let once: Vec<(Vector3<f64>, usize)> = users.iter().map(|&u| (u, 1)).collect();
        let mut twice = once.clone();
        twice[0].1 = 2;
        let at = users[0];
        let sigma = |plan: &[(Vector3<f64>, usize)], method| {
            prediction::frame_sigma_at(method, &noisy_touches(method, plan, 0.04), &at).unwrap()
        };
        assert!(sigma(&twice, Method::BestFit) < sigma(&once, Method::BestFit));
        let three = [once[0], once[1], once[3]];
        let mut three_twice = three;
        three_twice[0].1 = 2;
        // At the origin the three-point frame is the origin's touch: its σ / √2.
        let ratio = sigma(&three_twice, Method::ThreePoint) / sigma(&three, Method::ThreePoint);
        assert!((ratio - 0.5f64.sqrt()).abs() < 1e-12, "{ratio}");
    }
}
