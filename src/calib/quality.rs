//! How good a fit is, in the terms the operator sees: residuals, leave-one-out errors, the
//! pairwise distance check, the shape of the point set and a flagged outlier.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::{Evidence, Limits, Method, Point, geometry};

/// One pair of the distance check: a rigid frame keeps distances, so a pair whose user and
/// robot distances differ by more than the tolerance was touched on the wrong marker or typed
/// wrong.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct PairDistance {
    pub a: String,
    pub b: String,
    pub user_mm: f64,
    pub robot_mm: f64,
    /// | |u_a − u_b| − |r_a − r_b| |, mm.
    pub error_mm: f64,
    /// Whether the error is within the tolerance.
    pub ok: bool,
}

/// Checks every pair of points (run from the second capture on, before any fit).
pub fn distance_check(points: &[Point], tolerance_mm: f64) -> Vec<PairDistance> {
    let mut pairs = Vec::with_capacity(points.len() * points.len().saturating_sub(1) / 2);
    for (i, a) in points.iter().enumerate() {
        for b in &points[i + 1..] {
            let user_mm = (a.user - b.user).norm();
            let robot_mm = (a.robot - b.robot).norm();
            let error_mm = (user_mm - robot_mm).abs();
            pairs.push(PairDistance {
                a: a.name.clone(),
                b: b.name.clone(),
                user_mm,
                robot_mm,
                error_mm,
                ok: error_mm <= tolerance_mm,
            });
        }
    }
    pairs
}

/// The point that most likely spoils the fit.
///
/// Rule: the candidate is the point whose removal lowers the RMS the most; it is flagged when
/// its leave-one-out error is at least `Limits::outlier_ratio` times the median leave-one-out
/// error of the other points and at least `Limits::outlier_min_mm` (so noise alone never flags).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Outlier {
    pub name: String,
    pub index: usize,
    pub loo_mm: f64,
    /// RMS of the fit without this point, mm.
    pub rms_without_mm: f64,
    /// Median leave-one-out error of the other points, mm.
    pub others_median_loo_mm: f64,
}

/// The quality report of a fit, stored with the frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Quality {
    /// |M u_i − r_i| per point, mm, in input order.
    pub residuals_mm: Vec<f64>,
    pub rms_mm: f64,
    pub max_mm: f64,
    /// Leave-one-out error per point (N ≥ 4), mm; an entry is null when the other points
    /// cannot define a frame on their own.
    pub loo_mm: Option<Vec<Option<f64>>>,
    pub distance_check: Vec<PairDistance>,
    /// Largest distance of the captured robot points from their best-fit plane, mm.
    pub flatness_mm: f64,
    /// Singular values of the centred user points, mm (spread; a small second one means
    /// nearly collinear markers).
    pub singular_values: [f64; 3],
    pub outlier: Option<Outlier>,
    /// Plain-language remarks, e.g. that three points define the frame exactly ([`Evidence`]).
    pub notes: Vec<String>,
    /// A landmark frame only: per landmark, the angle between its placed orientation carried
    /// by the frame and its detected one, degrees, in input order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_residuals_deg: Option<Vec<f64>>,
}

/// A fitted map from user to robot coordinates, as quality needs it: its predictions, and how
/// to refit it on a subset (for leave-one-out).
pub(crate) trait Fitted {
    fn predict(&self, user: &Vector3<f64>) -> Vector3<f64>;
}

/// Builds the report. `refit` fits the same method on a subset (None when the subset cannot
/// define a frame).
pub(crate) fn assess<F: Fitted>(
    method: Method,
    points: &[Point],
    fit: &F,
    limits: &Limits,
    refit: impl Fn(&[Point]) -> Option<F>,
) -> Quality {
    let residuals_mm: Vec<f64> = residuals(points, fit);
    let rms_mm = rms(&residuals_mm);
    let max_mm = residuals_mm.iter().copied().fold(0.0, f64::max);
    let users: Vec<Vector3<f64>> = points.iter().map(|p| p.user).collect();
    let robots: Vec<Vector3<f64>> = points.iter().map(|p| p.robot).collect();

    let mut loo_mm = None;
    let mut outlier = None;
    if points.len() >= 4 {
        let mut subset = Vec::with_capacity(points.len() - 1);
        let without: Vec<Option<(f64, f64)>> = (0..points.len())
            .map(|i| {
                subset.clear();
                subset.extend(
                    points
                        .iter()
                        .enumerate()
                        .filter(|(j, _)| *j != i)
                        .map(|(_, p)| p.clone()),
                );
                refit(&subset).map(|f| {
                    let loo = (f.predict(&points[i].user) - points[i].robot).norm();
                    (loo, rms(&residuals(&subset, &f)))
                })
            })
            .collect();
        outlier = find_outlier(points, &without, limits);
        loo_mm = Some(without.iter().map(|w| w.map(|(loo, _)| loo)).collect());
    }

    let mut notes = Vec::new();
    if method.landmark().is_none() {
        notes.extend(Evidence::of(method, points.len()).note(points.len()));
    }
    if method == Method::Affine {
        notes.push(
            "The affine fit absorbs noise into scale and shear; it is offered for comparison \
             with the study, use best fit for production."
                .to_string(),
        );
    }
    Quality {
        residuals_mm,
        rms_mm,
        max_mm,
        loo_mm,
        distance_check: distance_check(points, limits.distance_tolerance_mm),
        flatness_mm: geometry::flatness(&robots),
        singular_values: geometry::spread(&users).singular_values,
        outlier,
        notes,
        rotation_residuals_deg: None,
    }
}

fn residuals<F: Fitted>(points: &[Point], fit: &F) -> Vec<f64> {
    points
        .iter()
        .map(|p| (fit.predict(&p.user) - p.robot).norm())
        .collect()
}

/// Root mean square of a list (0 for an empty one).
pub fn rms(values: &[f64]) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt()
}

/// Applies the rule documented on [`Outlier`]; `without[i]` = (LOO error, RMS without i).
fn find_outlier(
    points: &[Point],
    without: &[Option<(f64, f64)>],
    limits: &Limits,
) -> Option<Outlier> {
    let (index, (loo_mm, rms_without_mm)) = without
        .iter()
        .enumerate()
        .filter_map(|(i, w)| w.map(|w| (i, w)))
        .min_by(|a, b| a.1.1.total_cmp(&b.1.1))?;
    let mut others: Vec<f64> = without
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != index)
        .filter_map(|(_, w)| w.map(|(loo, _)| loo))
        .collect();
    if others.is_empty() {
        return None;
    }
    others.sort_by(f64::total_cmp);
    let others_median_loo_mm = super::box_stats::quantile_sorted(&others, 0.5);
    let flagged =
        loo_mm >= limits.outlier_min_mm && loo_mm >= limits.outlier_ratio * others_median_loo_mm;
    flagged.then(|| Outlier {
        name: points[index].name.clone(),
        index,
        loo_mm,
        rms_without_mm,
        others_median_loo_mm,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_check_names_the_wrong_pair() {
        let points = vec![
            Point::new("P1", [0.0, 0.0, 0.0], [500.0, 0.0, 0.0]),
            Point::new("P2", [200.0, 0.0, 0.0], [700.0, 0.0, 0.0]),
            // P3 was touched on P2's marker's neighbour: 50 mm off.
            Point::new("P3", [200.0, 150.0, 0.0], [700.0, 100.0, 0.0]),
        ];
        let pairs = distance_check(&points, 1.0);
        assert_eq!(pairs.len(), 3);
        assert!(pairs[0].ok, "P1-P2 matches");
        let p2p3 = pairs.iter().find(|p| p.a == "P2" && p.b == "P3").unwrap();
        assert!(!p2p3.ok);
        assert!((p2p3.error_mm - 50.0).abs() < 1e-12);
    }

    #[test]
    fn rms_by_hand() {
        assert!((rms(&[3.0, 4.0]) - (12.5f64).sqrt()).abs() < 1e-15);
        assert_eq!(rms(&[]), 0.0);
    }
}
