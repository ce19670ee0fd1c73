//! Descriptive statistics for box plots (as the study's Figures 2–4).

use serde::{Deserialize, Serialize};

/// Quantile of sorted data by linear interpolation between closest ranks (Hyndman & Fan
/// type 7, the default of R and NumPy). `sorted` must be non-empty and ascending.
pub fn quantile_sorted(sorted: &[f64], q: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * q.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = h.ceil() as usize;
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// A box plot of one pose: Tukey whiskers at 1.5 IQR.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct BoxStats {
    pub median: f64,
    pub q1: f64,
    pub q3: f64,
    /// The smallest value within q1 − 1.5 IQR.
    pub whisker_low: f64,
    /// The largest value within q3 + 1.5 IQR.
    pub whisker_high: f64,
    pub mean: f64,
    /// Values beyond the whiskers.
    pub outliers: Vec<f64>,
}

impl BoxStats {
    /// Statistics of a non-empty set of finite values.
    pub fn of(values: &[f64]) -> BoxStats {
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let q1 = quantile_sorted(&sorted, 0.25);
        let q3 = quantile_sorted(&sorted, 0.75);
        let iqr = q3 - q1;
        let (low_fence, high_fence) = (q1 - 1.5 * iqr, q3 + 1.5 * iqr);
        let inside = || {
            sorted
                .iter()
                .copied()
                .filter(|v| (low_fence..=high_fence).contains(v))
        };
        BoxStats {
            median: quantile_sorted(&sorted, 0.5),
            q1,
            q3,
            whisker_low: inside().next().unwrap_or(q1),
            whisker_high: inside().next_back().unwrap_or(q3),
            mean: sorted.iter().sum::<f64>() / sorted.len() as f64,
            outliers: sorted
                .iter()
                .copied()
                .filter(|v| !(low_fence..=high_fence).contains(v))
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quartiles_match_numpy() {
        // numpy.percentile([1, 2, 3, 4, 5, 6, 7, 8], [25, 50, 75]) = 2.75, 4.5, 6.25
        let v = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
        let b = BoxStats::of(&v);
        assert_eq!((b.q1, b.median, b.q3), (2.75, 4.5, 6.25));
        assert_eq!((b.whisker_low, b.whisker_high), (1.0, 8.0));
        assert!(b.outliers.is_empty());
        assert_eq!(b.mean, 4.5);
    }

    #[test]
    fn a_far_value_is_an_outlier_and_the_whisker_stops_before_it() {
        let b = BoxStats::of(&[1.0, 2.0, 2.0, 3.0, 3.0, 4.0, 50.0]);
        // q1 = 2, q3 = 3.5, IQR = 1.5: fences −0.25 and 5.75.
        assert_eq!(b.outliers, vec![50.0]);
        assert_eq!(b.whisker_high, 4.0);
        assert_eq!(b.whisker_low, 1.0);
    }
}
