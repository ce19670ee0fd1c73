use serde::{Deserialize, Serialize};

use crate::calib::{CalibError, Formats, Frame, Vendor, frame_from_vendor};

/// `{"from": "kuka", "pose": [X, Y, Z, A, B, C]}`: values in the vendor's order and units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ConvertRequest {
    pub from: Vendor,
    /// Six values (UR, KUKA, FANUC) or seven (ABB, ROS: a quaternion), as `from` has them.
    #[schema(min_items = 6, max_items = 7)]
    pub pose: Vec<f64>,
}

/// A frame and every vendor format of it (`frame` / `formats`, as in a solve response).
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct FrameFormats {
    pub frame: Frame,
    pub formats: Formats,
}

impl From<&Frame> for FrameFormats {
    fn from(frame: &Frame) -> Self {
        FrameFormats {
            frame: *frame,
            formats: Formats::from_frame(frame),
        }
    }
}

pub fn convert(request: &ConvertRequest) -> Result<FrameFormats, CalibError> {
    frame_from_vendor(request.from, &request.pose).map(|f| FrameFormats::from(&f))
}
