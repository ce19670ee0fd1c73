//! The error before the first capture: how the capture noise of a layout's markers propagates,
//! to first order, into the height of the fitted frame at any user point, and from there into
//! the positioning repeatability of a frame re-taught every cycle (the study's procedure).
//!
//! Why only the height: markers lie on a table (user z ≈ 0), and the repeatability the study
//! and the simulator measure is read by a probe along z. To first order a capture's height
//! error moves the fitted frame's height and tilt only, and a sideways error its position and
//! turn in the plane only, so the height at a point u is a weighted sum of the capture height
//! errors e_i: h(u) = Σ w_i(u) e_i, with
//! - best fit (and the affine fit, whose z row is the same least-squares plane) the plane fit:
//!   w_i(u) = 1/n + [x', y'] (AᵀA)⁻¹ [x_i', y_i']ᵀ, primes relative to the markers' centroid;
//! - three points (origin, +X, XY) the plane through them: the barycentric coordinates of u
//!   in their triangle (−1, 1, 1 at the corner opposite the origin: three captures' variance).
//!
//! The variance of the height is then Σ w_i² σ_i², and a check pose's scatter is the robot's
//! own scatter there plus that: σ²(u) = σ_robot²(u) + σ_probe² + Σ w_i(u)² σ_i². RP of a 1-D
//! normal scatter is proportional to its σ (≈ 2.61 σ), so RP_all (the RMS over the poses)
//! divided by the reference's is sqrt(Σ σ²(u_p) / Σ σ_ref²(u_p)).

use nalgebra::{Matrix2, Vector2, Vector3};
use serde::Serialize;

use super::{CalibError, Method};

/// RP of a 1-D normal scatter over its σ: mean |x − x̄| + 3 S = (√(2/π) + 3 √(1 − 2/π)) σ.
pub const RP_PER_SIGMA: f64 = 2.607_289;

/// A marker of the layout: where it is (user frame, mm) and the σ of its captured height, mm.
#[derive(Clone, Copy, Debug)]
pub struct NoisyMarker {
    pub user: Vector3<f64>,
    pub sigma_mm: f64,
}

/// A check pose: where it is (user frame, mm) and the robot's own σ there, mm.
#[derive(Clone, Copy, Debug)]
pub struct CheckPose {
    pub user: Vector3<f64>,
    pub robot_sigma_mm: f64,
}

/// What a re-taught frame is expected to give at one check pose.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PoseForecast {
    /// σ of the fitted frame's height at the pose, mm.
    pub frame_sigma_mm: f64,
    /// Expected RP at the pose, mm (robot, probe and frame together).
    pub rp_mm: f64,
    /// Expected RP of the robot alone there, mm (the reference).
    pub reference_rp_mm: f64,
}

/// The forecast of an ISO 9283 run of a frame re-taught every cycle.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Forecast {
    pub poses: Vec<PoseForecast>,
    pub rp_all_mm: f64,
    pub reference_rp_all_mm: f64,
    /// `rp_all_mm / reference_rp_all_mm`: 1.0 is the robot's own repeatability.
    pub ratio_to_reference: f64,
}

/// The weights w_i(u) of each marker's height error in the fitted frame's height at `at`.
pub fn height_weights(
    method: Method,
    markers: &[Vector3<f64>],
    at: &Vector3<f64>,
) -> Result<Vec<f64>, CalibError> {
    match method {
        Method::ThreePoint => barycentric(markers, at),
        Method::BestFit | Method::Affine => plane_fit_weights(markers, at),
        Method::SingleLandmark | Method::MultiLandmark => Err(CalibError::InvalidInput(format!(
            "the forecast models touched markers; {} sees landmarks, whose errors are tilts, \
             not heights (uframe simulate measures them)",
            method.name()
        ))),
    }
}

/// σ of the fitted frame's height at `at`, mm.
pub fn frame_sigma_at(
    method: Method,
    markers: &[NoisyMarker],
    at: &Vector3<f64>,
) -> Result<f64, CalibError> {
    let users: Vec<Vector3<f64>> = markers.iter().map(|m| m.user).collect();
    let weights = height_weights(method, &users, at)?;
    Ok(weights
        .iter()
        .zip(markers)
        .map(|(w, m)| (w * m.sigma_mm).powi(2))
        .sum::<f64>()
        .sqrt())
}

/// The expected RP per check pose and RP_all of a frame re-taught every cycle with `method`
/// over `markers`, measured with a probe of σ `probe_sigma_mm`.
pub fn forecast(
    method: Method,
    markers: &[NoisyMarker],
    checks: &[CheckPose],
    probe_sigma_mm: f64,
) -> Result<Forecast, CalibError> {
    let mut poses = Vec::with_capacity(checks.len());
    for check in checks {
        let frame_sigma_mm = frame_sigma_at(method, markers, &check.user)?;
        let reference = check.robot_sigma_mm.powi(2) + probe_sigma_mm.powi(2);
        poses.push(PoseForecast {
            frame_sigma_mm,
            rp_mm: RP_PER_SIGMA * (reference + frame_sigma_mm.powi(2)).sqrt(),
            reference_rp_mm: RP_PER_SIGMA * reference.sqrt(),
        });
    }
    let rms = |values: Vec<f64>| {
        (values.iter().map(|v| v * v).sum::<f64>() / values.len().max(1) as f64).sqrt()
    };
    let rp_all_mm = rms(poses.iter().map(|p| p.rp_mm).collect());
    let reference_rp_all_mm = rms(poses.iter().map(|p| p.reference_rp_mm).collect());
    Ok(Forecast {
        poses,
        rp_all_mm,
        reference_rp_all_mm,
        ratio_to_reference: rp_all_mm / reference_rp_all_mm,
    })
}

/// Barycentric coordinates of `at` (x, y) in the triangle of the three markers.
fn barycentric(markers: &[Vector3<f64>], at: &Vector3<f64>) -> Result<Vec<f64>, CalibError> {
    let [a, b, c] = markers else {
        return Err(CalibError::PointCount {
            method: Method::ThreePoint.name(),
            expected: "exactly 3".into(),
            got: markers.len(),
        });
    };
    let m = Matrix2::new(b.x - a.x, c.x - a.x, b.y - a.y, c.y - a.y);
    let inverse = m.try_inverse().ok_or_else(|| on_one_line(3))?;
    let [l1, l2] = (inverse * Vector2::new(at.x - a.x, at.y - a.y)).into();
    Ok(vec![1.0 - l1 - l2, l1, l2])
}

/// The least-squares plane's weights: the height at `at` of a plane fitted to unit heights.
fn plane_fit_weights(markers: &[Vector3<f64>], at: &Vector3<f64>) -> Result<Vec<f64>, CalibError> {
    let n = markers.len() as f64;
    if markers.len() < 3 {
        return Err(CalibError::PointCount {
            method: Method::BestFit.name(),
            expected: "at least 3".into(),
            got: markers.len(),
        });
    }
    let centroid = markers.iter().map(|m| m.xy()).sum::<Vector2<f64>>() / n;
    let spread = markers
        .iter()
        .map(|m| {
            let d = m.xy() - centroid;
            d * d.transpose()
        })
        .sum::<Matrix2<f64>>();
    let inverse = spread
        .try_inverse()
        .ok_or_else(|| on_one_line(markers.len()))?;
    let from_centre = inverse * (at.xy() - centroid);
    Ok(markers
        .iter()
        .map(|m| 1.0 / n + from_centre.dot(&(m.xy() - centroid)))
        .collect())
}

/// Markers with no spread across a line: no plane, no forecast.
fn on_one_line(n: usize) -> CalibError {
    CalibError::CollinearSet {
        n,
        ratio_percent: 0.0,
        min_percent: super::Limits::default().collinear_ratio * 100.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rectangle() -> Vec<Vector3<f64>> {
        [
            (0.0, 0.0),
            (200.0, 0.0),
            (200.0, 150.0),
            (0.0, 150.0),
            (100.0, 75.0),
        ]
        .iter()
        .map(|&(x, y)| Vector3::new(x, y, 0.0))
        .collect()
    }

    #[test]
    fn the_plane_fit_of_five_iso_points_weighs_a_corner_0_7_and_the_centre_0_2() {
        let five = rectangle();
        let sum_sq = |at: &Vector3<f64>| -> f64 {
            height_weights(Method::BestFit, &five, at)
                .unwrap()
                .iter()
                .map(|w| w * w)
                .sum()
        };
        assert!((sum_sq(&five[0]) - 0.7).abs() < 1e-12);
        assert!((sum_sq(&five[4]) - 0.2).abs() < 1e-12);
        // Weights reproduce a plane exactly: they sum to one.
        let w = height_weights(Method::BestFit, &five, &Vector3::new(37.0, 12.0, 0.0)).unwrap();
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn three_points_give_three_captures_of_variance_opposite_the_origin() {
        let r = rectangle();
        let three = [r[0], r[1], r[3]];
        let w = height_weights(Method::ThreePoint, &three, &r[2]).unwrap();
        for (got, want) in w.iter().zip([-1.0, 1.0, 1.0]) {
            assert!((got - want).abs() < 1e-12, "{w:?}");
        }
        let markers: Vec<NoisyMarker> = three
            .iter()
            .map(|&user| NoisyMarker {
                user,
                sigma_mm: 0.04,
            })
            .collect();
        let sigma = frame_sigma_at(Method::ThreePoint, &markers, &r[2]).unwrap();
        assert!((sigma - 0.04 * 3f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn a_frame_that_adds_no_scatter_forecasts_the_reference() {
        let five = rectangle();
        let markers: Vec<NoisyMarker> = five
            .iter()
            .map(|&user| NoisyMarker {
                user,
                sigma_mm: 0.0,
            })
            .collect();
        let checks: Vec<CheckPose> = five
            .iter()
            .map(|&user| CheckPose {
                user,
                robot_sigma_mm: 0.03,
            })
            .collect();
        let f = forecast(Method::BestFit, &markers, &checks, 0.0).unwrap();
        assert!((f.ratio_to_reference - 1.0).abs() < 1e-12);
        assert!((f.reference_rp_all_mm - RP_PER_SIGMA * 0.03).abs() < 1e-12);
    }

    #[test]
    fn markers_on_one_line_cannot_be_forecast() {
        let line: Vec<Vector3<f64>> = (0..4)
            .map(|i| Vector3::new(f64::from(i) * 50.0, 0.0, 0.0))
            .collect();
        assert!(height_weights(Method::BestFit, &line, &Vector3::zeros()).is_err());
        assert!(height_weights(Method::ThreePoint, &line[..3], &Vector3::zeros()).is_err());
    }
}
