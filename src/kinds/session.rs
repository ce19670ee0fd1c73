//! The states a calibration session moves through, as stored.

use std::fmt;

use serde::{Deserialize, Serialize};

/// Wizard steps, in order. Accept and discard end the session; they are outcomes, not steps.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, sqlx::Type, utoipa::ToSchema,
)]
#[serde(rename_all = "snake_case")]
#[sqlx(rename_all = "snake_case")]
pub enum Step {
    Start,
    Placement,
    Capture,
    Result,
}

impl Step {
    pub const ALL: [Step; 4] = [Step::Start, Step::Placement, Step::Capture, Step::Result];

    pub fn as_str(self) -> &'static str {
        match self {
            Step::Start => "start",
            Step::Placement => "placement",
            Step::Capture => "capture",
            Step::Result => "result",
        }
    }

    /// The heading the step indicator shows.
    pub fn title(self) -> &'static str {
        match self {
            Step::Start => "Start",
            Step::Placement => "Placement",
            Step::Capture => "Capture",
            Step::Result => "Result",
        }
    }
}

impl fmt::Display for Step {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Read from query strings too (the history's `outcome`), by its stored name.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, sqlx::Type, utoipa::ToSchema,
)]
#[serde(rename_all = "snake_case")]
#[sqlx(rename_all = "snake_case")]
pub enum SessionStatus {
    Open,
    Accepted,
    Discarded,
}

impl SessionStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            SessionStatus::Open => "open",
            SessionStatus::Accepted => "accepted",
            SessionStatus::Discarded => "discarded",
        }
    }
}

/// Where a captured robot position came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, sqlx::Type, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
#[sqlx(rename_all = "snake_case")]
pub enum CaptureSource {
    /// A burst read from the robot backend.
    Backend,
    /// Typed in or submitted by an external measurement.
    Manual,
}

impl CaptureSource {
    pub fn as_str(self) -> &'static str {
        match self {
            CaptureSource::Backend => "backend",
            CaptureSource::Manual => "manual",
        }
    }
}

/// What a change of a session's revision was.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, sqlx::Type)]
#[serde(rename_all = "snake_case")]
#[sqlx(rename_all = "snake_case")]
pub enum ChangeKind {
    Captured,
    Step,
    Accepted,
    Discarded,
    /// A marker the layout does not have was added to the session.
    MarkerAdded,
}
