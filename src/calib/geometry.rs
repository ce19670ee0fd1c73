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
