//! Supervisor review: the calibration history and what it adds up to. Functions here read the
//! store and return plain, serialisable results, so the web pages, the exports and the REST
//! API (`/api/v1/stats/times`, `/api/v1/stats/drift`) show the same numbers:
//!
//! - [`history_page`] / [`all_history`]: sessions newest first, filtered, in keyset pages or
//!   streamed;
//! - [`times`]: calibration time per method, step, operator and week (the study's Figure 7);
//! - [`methods`]: RMS and RP_all per layout and method (the study's Tables 4 and 5);
//! - [`drift`]: the change between successive frame versions, jump flags, "calibration due";
//! - [`session_detail`]: one session with its steps, captures, fit and verifications;
//! - [`history_csv`] / [`history_json`] and [`frame_file`]: exports and vendor downloads;
//!   [`surface_file`]: the surface correction beside them (grid and URScript).
//!
//! Times and methods are added up by SQLite (`Store::step_time_sums`,
//! `Store::method_figures`, from one row per session of `session_times`); drift is a pure function of the frame versions ([`drift_report`]),
//! tested without a database.

mod capture_replay;
mod detail;
mod drift;
mod export;
mod files;
mod fixed;
mod history;
mod methods;
mod summary;
mod surface_files;
mod times;

pub use capture_replay::CaptureFate;
pub use detail::{SessionDetail, StepVisit, session_detail};
pub use drift::{
    DriftChecks, DriftVersion, DueReason, FailedCheck, FrameDrift, drift, drift_report,
};
pub use export::{CSV_HEADER, history_csv, history_json};
pub use files::{FrameFile, FrameFileKind, frame_file};
pub use history::{
    DEFAULT_PAGE_SIZE, HistoryEntries, HistoryEntry, HistoryPage, MAX_PAGE_SIZE, all_history,
    frame_verdict, history_page,
};
pub use methods::{LayoutComparison, MethodRow, methods};
pub use summary::Summary;
pub use surface_files::{GRID_STEP_MM, SurfaceExport, SurfaceFileKind, SurfaceGrid, surface_file};
pub use times::{
    CheckTimes, MethodKey, MethodTimes, OperatorTimes, StepSummary, TimesReport, WeekTimes, times,
};

use crate::failure::{Failure, FailureKind};
use crate::store::StoreError;
pub use crate::store::{Cursor, HistoryFilter};

/// Why a review could not be produced.
#[derive(Debug, thiserror::Error)]
pub enum ReviewError {
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error("calibration session {0} does not exist")]
    SessionNotFound(i64),
    #[error("frame version {0} does not exist")]
    FrameNotFound(i64),
    #[error("the history export could not be written: {0}")]
    Export(String),
}

impl Failure for ReviewError {
    fn failure(&self) -> (FailureKind, &'static str) {
        match self {
            ReviewError::Store(store) => store.failure(),
            ReviewError::SessionNotFound(_) => (FailureKind::NotFound, "session_not_found"),
            ReviewError::FrameNotFound(_) => (FailureKind::NotFound, "frame_not_found"),
            ReviewError::Export(_) => (FailureKind::Internal, "internal"),
        }
    }
}

pub type ReviewResult<T> = Result<T, ReviewError>;
