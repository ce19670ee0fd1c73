//! Verification and reference runs (ISO 9283, docs/calibration-math.md §7): the
//! robot returns `cycles` times to each pose, approaching from the same direction, and the
//! probe (1-D) or an external sensor (3-D) measures where it arrived. One procedure for the
//! wizard, the REST API, the frame page and `uframe simulate`.
//!
//! - [`RunSpec`] says what to run: the reference (robot coordinates, no frame), a frame as
//!   accepted, or the study's re-teach per cycle.
//! - [`check`] / [`offer`] say up front what a robot can do, so the UI offers only that.
//! - [`run`] drives the robot, hands every [`Sample`] to a [`SampleSink`] as it is taken (the
//!   server commits each one), reports [`Progress`], obeys [`RunControl`] and resumes from the
//!   samples already taken.
//! - [`RunResult::compute`] turns samples into RP per pose, RP_all, AP, the ratio to the
//!   reference and box statistics, with the calibration core's formulas.
//!
//! The hold-out check needs no helper here: its target error is
//! `(solution.to_robot(&marker_user) - captured).norm()` with [`crate::calib::Solution`].

mod capability;
mod error;
mod measure;
mod result;
mod runner;
mod spec;

pub use capability::{Offer, check, offer};
pub use error::VerifyError;
pub use measure::{teach, teach_landmarks};
pub use result::{PoseResult, RunResult};
pub use runner::{Progress, RunControl, RunOutcome, RunStatus, SampleSink, SinkError, run};
pub use spec::{Marker, Measurement, Pose, Reading, RunKind, RunSpec, Sample, Target};

/// Height of the probe above the marker top at a check pose, mm: the middle of its 0.2–2.2 mm
/// range, so frame errors of several tenths still read. The expected 1-D reading (for AP).
pub const PROBE_STANDOFF_MM: f64 = 1.2;
/// ISO 9283's number of cycles per pose.
pub const ISO_CYCLES: usize = 30;
