//! The advice's fast forecast for the plane fits (best fit, affine): the expected RP over the
//! work area of a plan of touches, and of that plan with one touch more, without a heat map per
//! candidate. Each touch of height σ is one observation of the least-squares plane, so the
//! variance of the fitted height at u is σ² (1/K + dᵀ S⁻¹ d) with K the touches, d = u − c
//! from their centroid c and S = Σ kᵢ dᵢ dᵢᵀ their spread ([`super::prediction`]'s weights,
//! summed in closed form). One more touch at p is a rank-one update: K + 1, c + (p − c)/(K + 1),
//! S + K/(K + 1) (p − c)(p − c)ᵀ; each candidate then costs one pass over the cells.

use nalgebra::{Matrix2, Vector2, Vector3};

use super::advice::ExpectedRp;
use super::prediction::RP_PER_SIGMA;

/// The touches of a plan reduced to what the plane fit's variance depends on.
#[derive(Clone, Copy, Debug)]
pub struct PlaneTouches {
    touches: f64,
    centroid: Vector2<f64>,
    spread: Matrix2<f64>,
}

impl PlaneTouches {
    /// The plan's touches (user position, touch count; a count of 0 is left out).
    pub fn of(plan: &[(Vector3<f64>, usize)]) -> Self {
        plan.iter()
            .filter(|&&(_, k)| k > 0)
            .fold(Self::none(), |acc, &(user, k)| acc.with(user.xy(), k))
    }

    fn none() -> Self {
        Self {
            touches: 0.0,
            centroid: Vector2::zeros(),
            spread: Matrix2::zeros(),
        }
    }

    /// These touches and `k` more at `at` (user x, y, mm).
    pub fn with(&self, at: Vector2<f64>, k: usize) -> Self {
        let (n, k) = (self.touches, k as f64);
        let d = at - self.centroid;
        Self {
            touches: n + k,
            centroid: self.centroid + d * (k / (n + k)),
            spread: self.spread + d * d.transpose() * (n * k / (n + k)),
        }
    }

    /// The expected RP over `cells` (user x, y, mm) with each touch's height σ `sigma_mm` on a
    /// robot of σ `robot_sigma_mm`; none while the touches cannot define a plane (fewer than
    /// three, or all on one line).
    pub fn expected_rp(
        &self,
        cells: &[Vector2<f64>],
        sigma_mm: f64,
        robot_sigma_mm: f64,
    ) -> Option<ExpectedRp> {
        if self.touches < 3.0 {
            return None;
        }
        let inverse = self.spread.try_inverse()?;
        let (robot, sigma) = (robot_sigma_mm.powi(2), sigma_mm.powi(2));
        let (mut worst, mut sum) = (f64::NEG_INFINITY, 0.0);
        for at in cells {
            let d = at - self.centroid;
            let variance = sigma * (1.0 / self.touches + d.dot(&(inverse * d)));
            let rp = RP_PER_SIGMA * (robot + variance).sqrt();
            worst = worst.max(rp);
            sum += rp;
        }
        Some(ExpectedRp {
            worst_mm: worst,
            mean_mm: sum / cells.len().max(1) as f64,
        })
    }
}
