//! All SQL of uframe lives in this module: parameterised queries on a SQLite pool (WAL,
//! foreign keys, busy timeout), migrations from `migrations/` applied at open.
//!
//! Calibrated data is append-only: frame versions are only ever inserted; a session's
//! captures are only inserted too (a redo adds a newer row for the marker).

mod api_tokens;
mod backup;
mod calib_sessions;
mod captures;
mod figures;
mod frame_checks;
mod frame_lists;
mod frame_memo;
mod frames;
mod history;
mod history_rows;
mod idempotency;
mod landmark_captures;
mod layouts;
mod logins;
mod method_column;
mod open;
mod revisions;
mod session_times;
mod sim_bumps;
mod station_targets;
mod step_time_sums;
mod storage;
mod totals;
#[cfg(test)]
mod typed_rows_tests;
mod users;
mod verifications;
mod webhooks;

use std::path::Path;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions};

use crate::failure::{Failure, FailureKind};

pub use api_tokens::{ApiToken, TokenOwner};
pub use calib_sessions::{CalibSession, NewCalibSession, StepTime};
pub use captures::{CaptureRow, NewCapture};
pub use figures::{Mean, MethodFigures, Moments};
pub use frame_checks::{CheckMarker, FrameCheck, NewFrameCheck, StationCheckSettings};
pub use frame_lists::FrameFilter;
pub use frames::{FrameVersion, NewFrameVersion};
pub use history::{
    CaptureRecord, Cursor, FrameVersionCount, HistoryFilter, HistoryRow, SolutionRecord, TimeBound,
    VerificationSummary,
};
pub use history_rows::HistoryRows;
pub use idempotency::{IdempotencyClaim, StoredResponse};
pub use landmark_captures::{LandmarkCaptureRow, LandmarkDetection};
pub use logins::Login;
pub use open::Integrity;
pub use revisions::{Edit, SessionChange};
pub use sim_bumps::SimBumpRow;
pub use station_targets::StationTarget;
pub use step_time_sums::StepTimeSums;
pub use totals::Totals;
pub use users::User;
pub use verifications::{
    Holdout, NewHoldout, NewVerificationRun, RunState, StoredResult, StoredRunKind, VerificationRun,
};
pub use webhooks::{
    AttemptOutcome, AttemptRow, DeliveryRow, DeliveryStatus, DueDelivery, EventKind,
};

#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("database: {0}")]
    Sql(sqlx::Error),
    /// SQLite could not write: the disk is full or fails. Its transaction was rolled back.
    #[error(
        "the disk holding the database is full or cannot be written ({0}): nothing was \
         stored; free space on that disk (/healthz names the file), then try again"
    )]
    StorageFull(sqlx::Error),
    #[error("database migration: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
    #[error("stored data is unreadable: {0}")]
    Corrupt(String),
    #[error("{0}")]
    Conflict(String),
    /// A change stated the revision its screen showed, and the session has changed since.
    #[error(
        "session {session} changed on another screen (revision {now}, this screen showed \
         {seen}): nothing was changed; reload to see it as it is now"
    )]
    Stale { session: i64, seen: i64, now: i64 },
    /// The file cannot be opened where it is (no such directory, a read-only one).
    #[error("{0}")]
    Unopenable(String),
    #[error(
        "the file is damaged (SQLite's integrity check found: {0}); stop uframe and restore \
         the last backup"
    )]
    Damaged(String),
}

/// A full disk is told apart from every other fault of SQLite.
impl From<sqlx::Error> for StoreError {
    fn from(error: sqlx::Error) -> Self {
        if storage::is_storage_fault(&error) {
            storage::note_fault();
            StoreError::StorageFull(error)
        } else {
            StoreError::Sql(error)
        }
    }
}

/// A uniqueness conflict is the caller's (409), a full disk is unavailable storage (503, worth
/// a retry once space is freed); anything else is a fault of the server.
impl Failure for StoreError {
    fn failure(&self) -> (FailureKind, &'static str) {
        match self {
            StoreError::Conflict(_) => (FailureKind::Conflict, "conflict"),
            StoreError::Stale { .. } => (FailureKind::Conflict, "stale_screen"),
            StoreError::StorageFull(_) => (FailureKind::Unavailable, "storage_full"),
            StoreError::Sql(_)
            | StoreError::Migrate(_)
            | StoreError::Corrupt(_)
            | StoreError::Unopenable(_)
            | StoreError::Damaged(_) => (FailureKind::Internal, "internal"),
        }
    }
}

pub type StoreResult<T> = Result<T, StoreError>;

/// A handle on the database; cheap to clone (the pool is shared).
#[derive(Clone, Debug)]
pub struct Store {
    pool: SqlitePool,
    /// The file, as the settings name it.
    path: std::path::PathBuf,
    /// How the file was opened, for checks on a connection of their own.
    options: SqliteConnectOptions,
    /// What the last integrity check found (the one at open, then [`Store::check_integrity`]).
    integrity: Arc<Mutex<Integrity>>,
    /// Frame versions read already (see `frame_memo.rs`).
    frames: std::sync::Arc<frame_memo::FrameMemo>,
    /// The last good probe of the disk's room (see `storage.rs`).
    room: Arc<storage::RoomProbe>,
}

impl Store {
    /// Opens (creating it if missing) the SQLite file, refuses it if SQLite's quick check
    /// finds it damaged, and applies pending migrations. A missing or read-only directory
    /// and a damaged file are said in those words.
    pub async fn open(path: &Path) -> StoreResult<Self> {
        open::check_directory(path)?;
        let options = SqliteConnectOptions::new()
            .filename(path)
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            .foreign_keys(true)
            .busy_timeout(Duration::from_secs(5));
        let pool = SqlitePoolOptions::new()
            .max_connections(4)
            .after_release(|connection, _| Box::pin(storage::clean_after_release(connection)))
            .connect_with(options.clone())
            .await
            .map_err(|e| open::explain_open_failure(path, e))?;
        if let Integrity::Damaged(problems) = open::quick_check(&pool).await? {
            pool.close().await;
            return Err(StoreError::Damaged(problems));
        }
        sqlx::migrate!().run(&pool).await?;
        Ok(Self {
            pool,
            path: path.to_owned(),
            options,
            integrity: Arc::new(Mutex::new(Integrity::Ok)),
            frames: Default::default(),
            room: Default::default(),
        })
    }

    /// Runs SQLite's quick check of the whole file again (on a connection of its own: tens
    /// of milliseconds on a line's database) and keeps what it found for
    /// [`Store::last_integrity`].
    pub async fn check_integrity(&self) -> StoreResult<Integrity> {
        let found = open::quick_check_file(&self.options).await?;
        *self
            .integrity
            .lock()
            .unwrap_or_else(PoisonError::into_inner) = found.clone();
        Ok(found)
    }

    /// What the last integrity check found; cheap enough for every `/healthz`.
    pub fn last_integrity(&self) -> Integrity {
        self.integrity
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }

    /// Whether the disk holding the file has room for a write: the reason when it has not.
    /// A small file written and removed beside it, at most every few seconds while it
    /// succeeds and no write has met a full disk, so cheap enough for every `/healthz`.
    pub fn room_for_writes(&self) -> Result<(), String> {
        self.room.room_beside(&self.path)
    }

    /// Waits for open connections to finish, so the WAL is checkpointed on shutdown.
    pub async fn close(&self) {
        self.pool.close().await;
    }
}

fn from_json<T: serde::de::DeserializeOwned>(column: &str, text: &str) -> StoreResult<T> {
    serde_json::from_str(text).map_err(|e| StoreError::Corrupt(format!("{column}: {e}")))
}

fn to_json<T: serde::Serialize>(value: &T) -> StoreResult<String> {
    serde_json::to_string(value).map_err(|e| StoreError::Corrupt(e.to_string()))
}
