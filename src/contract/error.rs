use serde::{Deserialize, Serialize};

use crate::calib::CalibError;

/// `{"error": {"code": "...", "message": "..."}}`: what the CLI prints for bad input.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorBody {
    pub error: ErrorDetail,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorDetail {
    pub code: String,
    pub message: String,
}

impl ErrorBody {
    pub fn new(code: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            error: ErrorDetail {
                code: code.into(),
                message: message.into(),
            },
        }
    }

    /// A document that is not valid JSON, or not the expected shape.
    pub fn invalid_json(e: &serde_json::Error) -> Self {
        Self::new(
            "invalid_json",
            format!("the input is not a valid document: {e}"),
        )
    }
}

impl From<&CalibError> for ErrorBody {
    fn from(e: &CalibError) -> Self {
        Self::new(e.code(), e.to_string())
    }
}
