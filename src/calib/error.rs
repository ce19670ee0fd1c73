//! The one error type of the calibration core. Every message is meant for the operator at the
//! line: it names the points involved, gives the measured value with its unit and says what to do.

use thiserror::Error;

#[derive(Clone, Debug, PartialEq, Error)]
pub enum CalibError {
    /// A coordinate or sample is NaN or infinite.
    #[error("{what} is not a finite number ({value}); enter a number in millimetres")]
    NotFinite { what: String, value: String },

    /// A coordinate far beyond any robot's reach: almost always a unit mistake.
    #[error(
        "{what} = {value_mm:e} mm is beyond any robot's reach (limit {limit_mm} mm); coordinates are in millimetres"
    )]
    OutOfRange {
        what: String,
        value_mm: f64,
        limit_mm: f64,
    },

    #[error("{method} needs {expected} points; {got} given")]
    PointCount {
        method: &'static str,
        expected: String,
        got: usize,
    },

    #[error("two points are both named {name}; every marker needs its own name")]
    DuplicateName { name: String },

    /// Two markers (in user or robot coordinates) nearly coincide.
    #[error(
        "{a} and {b} are {distance_mm:.1} mm apart ({space} coordinates); markers must be at least {min_mm:.0} mm apart{hint}"
    )]
    TooClose {
        a: String,
        b: String,
        space: &'static str,
        distance_mm: f64,
        min_mm: f64,
        hint: &'static str,
    },

    /// Three-point method: origin, X and XY points nearly on one line.
    #[error(
        "{origin}, {x} and {y} lie almost on one line (angle {angle_deg:.1}° at {origin}, {space} coordinates); place {y} so that the angle is between {min_deg:.0}° and {max_deg:.0}°, ideally 90°"
    )]
    NearlyCollinear {
        origin: String,
        x: String,
        y: String,
        space: &'static str,
        angle_deg: f64,
        min_deg: f64,
        max_deg: f64,
    },

    /// N-point fit: the user points are (nearly) on one line.
    #[error(
        "the {n} markers lie almost on one line (their spread across the line is {ratio_percent:.1} % of the spread along it; at least {min_percent:.0} % is needed); move markers away from that line"
    )]
    CollinearSet {
        n: usize,
        ratio_percent: f64,
        min_percent: f64,
    },

    /// The affine fit needs user points that span 3-D.
    #[error(
        "the affine fit needs at least 4 markers that do not lie in one plane; these {n} markers lie within {thickness_mm:.2} mm of one plane, so the fit is undetermined; use best_fit, which handles markers on a plane"
    )]
    CoplanarAffine { n: usize, thickness_mm: f64 },

    /// A matrix or pose that is not a proper rigid transform.
    #[error("not a valid frame: {why}")]
    InvalidFrame { why: String },

    /// A vendor pose with the wrong number of values or impossible values.
    #[error("{vendor} pose: {why}")]
    InvalidPose { vendor: &'static str, why: String },

    #[error(
        "pose {pose} has {n} sample(s); repeatability needs at least 2 per pose (ISO 9283 uses 30)"
    )]
    TooFewSamples { pose: String, n: usize },

    /// Input that is well formed JSON but not what the computation needs.
    #[error("{0}")]
    InvalidInput(String),
}

impl CalibError {
    /// A stable machine-readable code, used by the CLI's and the API's JSON errors.
    pub fn code(&self) -> &'static str {
        match self {
            CalibError::NotFinite { .. } => "not_finite",
            CalibError::OutOfRange { .. } => "out_of_range",
            CalibError::PointCount { .. } => "point_count",
            CalibError::DuplicateName { .. } => "duplicate_name",
            CalibError::TooClose { .. } => "too_close",
            CalibError::NearlyCollinear { .. } => "nearly_collinear",
            CalibError::CollinearSet { .. } => "collinear_points",
            CalibError::CoplanarAffine { .. } => "coplanar_points",
            CalibError::InvalidFrame { .. } => "invalid_frame",
            CalibError::InvalidPose { .. } => "invalid_pose",
            CalibError::TooFewSamples { .. } => "too_few_samples",
            CalibError::InvalidInput(_) => "invalid_input",
        }
    }
}

/// Invalid geometry or numbers: the caller can fix the input.
impl crate::failure::Failure for CalibError {
    fn failure(&self) -> (crate::failure::FailureKind, &'static str) {
        (crate::failure::FailureKind::Unprocessable, self.code())
    }
}
