//! The capture noise the line really has, from the captures so far: what the forecast assumed
//! before the first capture, corrected by the heights the rigid fit cannot explain.
//!
//! Along the fitted frame's z a rigid fit of points on a table has three parameters (height
//! and two tilts), so n captures leave n − 3 degrees of freedom and the residual heights r_i
//! estimate σ² as Σ r_i² / (n − 3). With four captures that is one degree of freedom, a
//! figure that scatters by a factor of several; so the assumption counts as [`PRIOR_DOF`]
//! degrees of freedom of its own and the two are pooled (the conjugate update of a normal
//! variance): σ² = (ν₀ σ₀² + Σ r_i²) / (ν₀ + n − 3). The captures take over as they come.

use serde::Serialize;

use super::{Frame, Point};

/// How many captures' worth of evidence the assumed noise counts as.
pub const PRIOR_DOF: f64 = 2.0;
/// Height parameters of a rigid fit to points on a table.
const HEIGHT_PARAMETERS: usize = 3;

/// The capture noise after some captures, σ of a capture's height, mm.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct NoiseEstimate {
    /// What the forecast assumed before the first capture.
    pub assumed_sigma_mm: f64,
    /// What the residual heights alone say.
    pub observed_sigma_mm: f64,
    /// The two pooled: what the forecast now uses.
    pub sigma_mm: f64,
    /// The residuals' degrees of freedom (captures − 3).
    pub residual_dof: usize,
}

/// The estimate from `points` fitted by `frame` (the rigid fit of those points); none below
/// four points, where the fit explains every height exactly.
pub fn estimate(assumed_sigma_mm: f64, frame: &Frame, points: &[Point]) -> Option<NoiseEstimate> {
    let residual_dof = points.len().checked_sub(HEIGHT_PARAMETERS)?;
    if residual_dof == 0 {
        return None;
    }
    let squares: f64 = points
        .iter()
        .map(|p| (frame.to_user(&p.robot).z - p.user.z).powi(2))
        .sum();
    let dof = residual_dof as f64;
    let pooled = (PRIOR_DOF * assumed_sigma_mm.powi(2) + squares) / (PRIOR_DOF + dof);
    Some(NoiseEstimate {
        assumed_sigma_mm,
        observed_sigma_mm: (squares / dof).sqrt(),
        sigma_mm: pooled.sqrt(),
        residual_dof,
    })
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;

    use super::*;

    /// The ISO five at the identity frame, with `heights` added to the robot's z.
    fn touched(heights: [f64; 5]) -> Vec<Point> {
        [
            (0.0, 0.0),
            (200.0, 0.0),
            (200.0, 150.0),
            (0.0, 150.0),
            (100.0, 75.0),
        ]
        .iter()
        .zip(heights)
        .enumerate()
        .map(|(i, (&(x, y), h))| Point {
            name: format!("P{}", i + 1),
            user: Vector3::new(x, y, 0.0),
            robot: Vector3::new(x, y, h),
        })
        .collect()
    }

    #[test]
    fn residual_heights_pull_the_assumption_toward_what_the_line_shows() {
        // Corners up, centre down: a bowl no plane fits; the identity is its plane's fit
        // (heights 0.1 at the corners and −0.4 at the centre have mean 0 and no tilt).
        let points = touched([0.1, 0.1, 0.1, 0.1, -0.4]);
        let e = estimate(0.03, &Frame::identity(), &points).unwrap();
        let squares = 4.0 * 0.01 + 0.16;
        assert_eq!(e.residual_dof, 2);
        assert!((e.observed_sigma_mm - (squares / 2.0f64).sqrt()).abs() < 1e-12);
        let pooled = ((2.0 * 0.0009 + squares) / 4.0f64).sqrt();
        assert!((e.sigma_mm - pooled).abs() < 1e-12);
        assert!(e.assumed_sigma_mm < e.sigma_mm && e.sigma_mm < e.observed_sigma_mm);
    }

    #[test]
    fn three_captures_say_nothing_about_the_noise() {
        let points = touched([0.0; 5]);
        assert!(estimate(0.03, &Frame::identity(), &points[..3]).is_none());
        let perfect = estimate(0.03, &Frame::identity(), &points[..4]).unwrap();
        // No residual at all: the pooled figure falls below the assumption.
        assert!((perfect.sigma_mm - 0.03 * (2.0f64 / 3.0).sqrt()).abs() < 1e-12);
    }
}
