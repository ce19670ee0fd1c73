//! Shape of a point set: spread (singular values of the centred points) and flatness
//! (distance from the best-fit plane).

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use super::point::centroid;

/// Principal axes of a point set: singular values of the centred points (descending, mm)
/// and the matching unit directions (columns).
pub struct Spread {
    pub singular_values: [f64; 3],
    pub axes: Matrix3<f64>,
    pub centroid: Vector3<f64>,
}

pub fn spread(points: &[Vector3<f64>]) -> Spread {
    let c = centroid(points.iter());
    let scatter = points.iter().fold(Matrix3::zeros(), |acc, p| {
        let d = p - c;
        acc + d * d.transpose()
    });
    let eig = SymmetricEigen::new(scatter);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let singular_values = order.map(|i| eig.eigenvalues[i].max(0.0).sqrt());
    let axes = Matrix3::from_columns(&order.map(|i| eig.eigenvectors.column(i).into_owned()));
    Spread {
        singular_values,
        axes,
        centroid: c,
    }
}

/// Singular values of the centred points (descending, mm), from the closed-form eigenvalues
/// of their 3 × 3 scatter matrix: the numbers of [`spread`] without an iterative decomposition,
/// for the collinearity test every fit runs. Near-repeated values lose precision (about ε^¼
/// relative), so reports use [`spread`].
pub fn singular_values<'a>(
    points: impl ExactSizeIterator<Item = &'a Vector3<f64>> + Clone,
) -> [f64; 3] {
    let c = centroid(points.clone());
    let a = points.fold(Matrix3::zeros(), |acc, p| {
        let d = p - c;
        acc + d * d.transpose()
    });
    let off = a[(0, 1)].powi(2) + a[(0, 2)].powi(2) + a[(1, 2)].powi(2);
    let q = a.trace() / 3.0;
    let p2 =
        (a[(0, 0)] - q).powi(2) + (a[(1, 1)] - q).powi(2) + (a[(2, 2)] - q).powi(2) + 2.0 * off;
    let p = (p2 / 6.0).sqrt();
    let eig = if p <= f64::EPSILON * q.abs().max(f64::MIN_POSITIVE) {
        [q, q, q]
    } else {
        // Smith (1961): eigenvalues of a symmetric 3 × 3 matrix by the trigonometric method.
        let b = (a - Matrix3::identity() * q) / p;
        let phi = (b.determinant() / 2.0).clamp(-1.0, 1.0).acos() / 3.0;
        let e1 = q + 2.0 * p * phi.cos();
        let e3 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
        [e1, 3.0 * q - e1 - e3, e3]
    };
    eig.map(|e| e.max(0.0).sqrt())
}

/// Largest distance of a point from the best-fit plane through the set, mm (0 for < 4 points).
pub fn flatness(points: &[Vector3<f64>]) -> f64 {
    if points.len() < 4 {
        return 0.0;
    }
    let s = spread(points);
    let normal = s.axes.column(2);
    points
        .iter()
        .map(|p| (p - s.centroid).dot(&normal).abs())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_of_a_rectangle_is_its_sides() {
        // Corners of 200 × 100 mm: singular values sqrt(4 · 100²) and sqrt(4 · 50²).
        let pts = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(200.0, 0.0, 0.0),
            Vector3::new(200.0, 100.0, 0.0),
            Vector3::new(0.0, 100.0, 0.0),
        ];
        let s = spread(&pts);
        assert!((s.singular_values[0] - 200.0).abs() < 1e-9);
        assert!((s.singular_values[1] - 100.0).abs() < 1e-9);
        assert!(s.singular_values[2].abs() < 1e-9);
    }

    #[test]
    fn closed_form_singular_values_match_the_decomposition() {
        let pts: Vec<Vector3<f64>> = (0..9)
            .map(|i| {
                let f = i as f64;
                Vector3::new(f * 37.0 % 200.0, (f * 53.0) % 150.0, (f * 0.7).sin() * 3.0)
            })
            .collect();
        let fast = singular_values(pts.iter());
        let slow = spread(&pts).singular_values;
        for (a, b) in fast.iter().zip(slow) {
            assert!((a - b).abs() < 1e-6 * slow[0], "{fast:?} vs {slow:?}");
        }
        let line = [
            Vector3::zeros(),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(2.0, 0.0, 0.0),
        ];
        // A repeated eigenvalue costs the trigonometric method precision (about ε^¼ relative
        // on the singular values): ample for a 5 % collinearity test, not for a report.
        let sv = singular_values(line.iter());
        assert!(sv[1] < 1e-3 * sv[0], "{sv:?}");
        assert_eq!(singular_values([Vector3::zeros(); 3].iter()), [0.0; 3]);
    }

    #[test]
    fn flatness_finds_the_raised_corner() {
        // One corner raised by 0.4 mm: the best plane splits it, ±0.1 mm at each corner.
        let pts = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(200.0, 0.0, 0.0),
            Vector3::new(200.0, 200.0, 0.4),
            Vector3::new(0.0, 200.0, 0.0),
        ];
        assert!((flatness(&pts) - 0.1).abs() < 1e-6);
    }
}
