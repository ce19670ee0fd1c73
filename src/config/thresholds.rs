//! Verdict and drift thresholds. Verdicts are relative to the robot's reference repeatability
//! (RP): a frame cannot position better than the robot repeats, so a ratio of 1.0 is the limit.

use serde::Deserialize;

use super::{ConfigError, invalid};
use crate::calib::FrameDelta;

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Thresholds {
    /// Green while the expected positioning error is at most this many times the reference RP.
    pub green_ratio: f64,
    /// Amber up to this ratio, red above it.
    pub amber_ratio: f64,
    /// Pair-distance mismatch (mm) above which a wrong marker is suspected at capture time.
    pub distance_tolerance_mm: f64,
    /// A capture farther than this (mm) from its marker's predicted position is asked about
    /// before it is stored: markers of a layout lie far more apart, a bumped cart far less.
    pub far_from_prediction_mm: f64,
    /// A new frame version that moved more than this (mm) flags a moved or bumped cobot.
    pub drift_translation_mm: f64,
    /// Likewise for rotation, degrees.
    pub drift_rotation_deg: f64,
    /// A frame older than this is due for recalibration.
    pub max_frame_age_days: u32,
}

impl Default for Thresholds {
    fn default() -> Self {
        Self {
            green_ratio: 2.0,
            amber_ratio: 4.0,
            distance_tolerance_mm: 1.0,
            far_from_prediction_mm: 25.0,
            drift_translation_mm: 0.5,
            drift_rotation_deg: 0.1,
            max_frame_age_days: 90,
        }
    }
}

impl Thresholds {
    /// Whether the change between two versions of a frame means the cobot (or the table) was
    /// moved or bumped: strictly more than a drift threshold, so a change of exactly the
    /// threshold is still normal repeatability. The result screen's comparison with the active
    /// frame and `/drift` both ask this.
    pub fn moved_or_bumped(&self, change: &FrameDelta) -> bool {
        change.translation_mm > self.drift_translation_mm
            || change.rotation_deg > self.drift_rotation_deg
    }

    pub(super) fn validate(&self) -> Result<(), ConfigError> {
        let positive = [
            ("thresholds.green_ratio", self.green_ratio),
            ("thresholds.amber_ratio", self.amber_ratio),
            (
                "thresholds.distance_tolerance_mm",
                self.distance_tolerance_mm,
            ),
            (
                "thresholds.far_from_prediction_mm",
                self.far_from_prediction_mm,
            ),
            ("thresholds.drift_translation_mm", self.drift_translation_mm),
            ("thresholds.drift_rotation_deg", self.drift_rotation_deg),
        ];
        for (key, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(invalid(
                    key,
                    format!("must be a positive number, not {value}"),
                ));
            }
        }
        if self.amber_ratio < self.green_ratio {
            return Err(invalid(
                "thresholds.amber_ratio",
                "must not be below thresholds.green_ratio",
            ));
        }
        Ok(())
    }
}
