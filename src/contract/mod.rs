//! The public JSON shapes of uframe's computations. The CLI (`solve`, `convert`,
//! `repeatability`) and the REST API speak exactly these documents, so a file that works on
//! the command line works against the server. The frame document is what the API answers
//! for a frame version and what the webhooks send.

mod check;
mod convert;
mod error;
mod frame;
mod landmarks;
mod repeatability;
pub mod schema;
mod solve;

pub use check::CheckView;
pub use convert::{ConvertRequest, FrameFormats, convert};
pub use error::{ErrorBody, ErrorDetail};
pub use frame::{CONVENTION, FrameView, frame_document};
pub use landmarks::{
    DetectionInput, LandmarkInput, LandmarkSolveRequest, LandmarkSolveResponse, landmarks,
};
pub use repeatability::{
    Kind, PoseInput, PoseResult, RepeatabilityRequest, RepeatabilityResponse, Sample, repeatability,
};
pub use solve::{AffineReport, PointInput, SolveRequest, SolveResponse, solve};
