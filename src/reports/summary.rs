//! Mean, spread and count of a set of values, the figures every review table shows.

use serde::Serialize;

use crate::store::Moments;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Summary {
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation (n − 1); 0 for a single value, which has no spread to show.
    pub sd: f64,
}

impl Summary {
    /// None for no values: a mean of nothing is not zero.
    pub fn of(values: &[f64]) -> Option<Summary> {
        let n = values.len();
        if n == 0 {
            return None;
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let sd = if n > 1 {
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        Some(Summary { n, mean, sd })
    }

    /// From a group's moments as the store computes them (`Store::method_figures`), each value
    /// divided by `scale` (1000: ms to s); none for a group without values.
    pub fn of_moments(m: Moments, scale: f64) -> Option<Summary> {
        let n = usize::try_from(m.n).ok().filter(|&n| n > 0)?;
        let sd = if n > 1 {
            (m.squared_deviations.max(0.0) / (n - 1) as f64).sqrt() / scale
        } else {
            0.0
        };
        Some(Summary {
            n,
            mean: m.mean / scale,
            sd,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_standard_deviation() {
        let s = Summary::of(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]).unwrap();
        assert_eq!((s.n, s.mean), (8, 5.0));
        assert!((s.sd - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
        assert_eq!(Summary::of(&[3.0]).unwrap().sd, 0.0);
        assert_eq!(Summary::of(&[]), None);
    }
}
