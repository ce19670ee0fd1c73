//! Verification and reference runs (issue 6): the run as specified, its samples committed one
//! by one as the robot takes them, its lifecycle as a list of events (the newest is the
//! status), the result written once, and hold-out checks. Nothing here is ever updated.

use serde::Serialize;
use sqlx::FromRow;

use super::{Store, StoreError, StoreResult, from_json, to_json};
use crate::iso9283::{Measurement, RunKind, RunSpec, Sample};
use crate::kinds::Timestamp;

/// Where a run stands: the status of its newest event.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, sqlx::Type)]
#[serde(rename_all = "snake_case")]
#[sqlx(rename_all = "snake_case")]
pub enum RunState {
    Running,
    Paused,
    Cancelled,
    Interrupted,
    Completed,
    Discarded,
}

impl RunState {
    pub fn as_str(self) -> &'static str {
        match self {
            RunState::Running => "running",
            RunState::Paused => "paused",
            RunState::Cancelled => "cancelled",
            RunState::Interrupted => "interrupted",
            RunState::Completed => "completed",
            RunState::Discarded => "discarded",
        }
    }
}

/// A run's kind as stored (without its frame or markers, which are in the spec).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, sqlx::Type)]
#[serde(rename_all = "snake_case")]
#[sqlx(rename_all = "snake_case")]
pub enum StoredRunKind {
    Reference,
    FrameFixed,
    Reteach,
}

impl StoredRunKind {
    pub fn of(kind: &RunKind) -> Self {
        match kind {
            RunKind::Reference => StoredRunKind::Reference,
            RunKind::FrameFixed { .. } => StoredRunKind::FrameFixed,
            RunKind::ReteachPerCycle { .. } | RunKind::LandmarksPerCycle { .. } => {
                StoredRunKind::Reteach
            }
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            StoredRunKind::Reference => "reference",
            StoredRunKind::FrameFixed => "frame_fixed",
            StoredRunKind::Reteach => "reteach",
        }
    }
}

fn measurement_name(m: Measurement) -> &'static str {
    match m {
        Measurement::Probe1d => "probe_1d",
        Measurement::External3d => "external_3d",
    }
}

/// A run as stored, with its current status.
#[derive(Clone, Debug)]
pub struct VerificationRun {
    pub id: i64,
    pub kind: StoredRunKind,
    pub robot: String,
    pub frame_version_id: Option<i64>,
    pub session_id: Option<i64>,
    pub spec: RunSpec,
    pub created_by: i64,
    pub created_at: Timestamp,
    pub state: RunState,
    /// When the newest event happened.
    pub state_at: Timestamp,
}

pub struct NewVerificationRun<'a> {
    pub robot: &'a str,
    pub frame_version_id: Option<i64>,
    pub session_id: Option<i64>,
    pub spec: &'a RunSpec,
    pub created_by: i64,
}

/// The stored result of a completed run.
#[derive(Clone, Debug)]
pub struct StoredResult {
    pub run_id: i64,
    pub rp_all_mm: f64,
    pub reference_rp_all_mm: Option<f64>,
    pub ratio_to_reference: Option<f64>,
    pub result_json: String,
    pub computed_at: Timestamp,
}

pub struct NewHoldout<'a> {
    pub frame_version_id: i64,
    pub session_id: Option<i64>,
    pub marker: &'a str,
    pub user_mm: [f64; 3],
    pub robot_mm: [f64; 3],
    pub error_mm: f64,
    pub checked_by: i64,
}

#[derive(Clone, Debug, FromRow)]
pub struct Holdout {
    pub id: i64,
    pub marker: String,
    pub user_x: f64,
    pub user_y: f64,
    pub user_z: f64,
    pub error_mm: f64,
    pub checked_at: Timestamp,
}

#[derive(FromRow)]
struct RunRow {
    id: i64,
    kind: StoredRunKind,
    robot: String,
    frame_version_id: Option<i64>,
    session_id: Option<i64>,
    spec_json: String,
    created_by: i64,
    created_at: Timestamp,
    status: RunState,
    status_at: Timestamp,
}

impl TryFrom<RunRow> for VerificationRun {
    type Error = StoreError;
    fn try_from(r: RunRow) -> StoreResult<Self> {
        Ok(VerificationRun {
            spec: from_json("verification_runs.spec_json", &r.spec_json)?,
            state: r.status,
            id: r.id,
            kind: r.kind,
            robot: r.robot,
            frame_version_id: r.frame_version_id,
            session_id: r.session_id,
            created_by: r.created_by,
            created_at: r.created_at,
            state_at: r.status_at,
        })
    }
}

#[derive(FromRow)]
struct ResultRow {
    run_id: i64,
    rp_all_mm: f64,
    reference_rp_all_mm: Option<f64>,
    ratio_to_reference: Option<f64>,
    result_json: String,
    computed_at: Timestamp,
}

impl From<ResultRow> for StoredResult {
    fn from(r: ResultRow) -> Self {
        StoredResult {
            run_id: r.run_id,
            rp_all_mm: r.rp_all_mm,
            reference_rp_all_mm: r.reference_rp_all_mm,
            ratio_to_reference: r.ratio_to_reference,
            result_json: r.result_json,
            computed_at: r.computed_at,
        }
    }
}

/// Every run with the status and time of its newest event.
const RUN_SELECT: &str = "SELECT r.id, r.kind, r.robot, r.frame_version_id, r.session_id,
        r.spec_json, r.created_by, r.created_at, e.status, e.at AS status_at
    FROM verification_runs r
    JOIN verification_events e ON e.id =
        (SELECT MAX(id) FROM verification_events WHERE run_id = r.id)";

const RESULT_SELECT: &str = "SELECT run_id, rp_all_mm, reference_rp_all_mm, ratio_to_reference,
        result_json, computed_at FROM verification_results";

impl Store {
    /// Creates a run and its first event, `running`, in one transaction.
    pub async fn create_verification_run(&self, new: NewVerificationRun<'_>) -> StoreResult<i64> {
        let at = Timestamp::now();
        let mut tx = self.pool.begin().await?;
        let id = sqlx::query(
            "INSERT INTO verification_runs (kind, robot, frame_version_id, session_id,
                measurement, cycles, spec_json, created_by, created_at)
             VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
        )
        .bind(StoredRunKind::of(&new.spec.kind))
        .bind(new.robot)
        .bind(new.frame_version_id)
        .bind(new.session_id)
        .bind(measurement_name(new.spec.measurement))
        .bind(new.spec.cycles as i64)
        .bind(to_json(new.spec)?)
        .bind(new.created_by)
        .bind(at)
        .execute(&mut *tx)
        .await?
        .last_insert_rowid();
        sqlx::query(
            "INSERT INTO verification_events (run_id, status, by_user, at)
             VALUES (?, 'running', ?, ?)",
        )
        .bind(id)
        .bind(new.created_by)
        .bind(at)
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(id)
    }

    /// Commits one sample; `seq` is its slot in the run, so a sample is never stored twice.
    pub async fn append_verification_sample(
        &self,
        run_id: i64,
        seq: usize,
        sample: &Sample,
    ) -> StoreResult<()> {
        sqlx::query(
            "INSERT INTO verification_samples (run_id, seq, cycle, pose, sample_json, taken_at)
             VALUES (?, ?, ?, ?, ?, ?)",
        )
        .bind(run_id)
        .bind(seq as i64)
        .bind(sample.cycle as i64)
        .bind(&sample.pose)
        .bind(to_json(sample)?)
        .bind(Timestamp::now())
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    /// A run's samples in the order they were taken.
    pub async fn verification_samples(&self, run_id: i64) -> StoreResult<Vec<Sample>> {
        let rows: Vec<(String,)> = sqlx::query_as(
            "SELECT sample_json FROM verification_samples WHERE run_id = ? ORDER BY seq",
        )
        .bind(run_id)
        .fetch_all(&self.pool)
        .await?;
        rows.iter()
            .map(|(json,)| from_json("verification_samples.sample_json", json))
            .collect()
    }

    /// Appends a lifecycle event; the newest one is the run's status.
    pub async fn append_verification_event(
        &self,
        run_id: i64,
        state: RunState,
        by_user: Option<i64>,
    ) -> StoreResult<()> {
        sqlx::query(
            "INSERT INTO verification_events (run_id, status, by_user, at) VALUES (?, ?, ?, ?)",
        )
        .bind(run_id)
        .bind(state)
        .bind(by_user)
        .bind(Timestamp::now())
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    pub async fn verification_run(&self, id: i64) -> StoreResult<Option<VerificationRun>> {
        let row: Option<RunRow> = sqlx::query_as(&format!("{RUN_SELECT} WHERE r.id = ?"))
            .bind(id)
            .fetch_optional(&self.pool)
            .await?;
        row.map(VerificationRun::try_from).transpose()
    }

    /// The robot's run that is `running` or `paused`, if any: it holds the robot.
    pub async fn live_verification_run_of_robot(
        &self,
        robot: &str,
    ) -> StoreResult<Option<VerificationRun>> {
        let row: Option<RunRow> = sqlx::query_as(&format!(
            "{RUN_SELECT} WHERE r.robot = ? AND e.status IN ('running', 'paused')
             ORDER BY r.id DESC LIMIT 1"
        ))
        .bind(robot)
        .fetch_optional(&self.pool)
        .await?;
        row.map(VerificationRun::try_from).transpose()
    }

    /// Runs whose status is `running` or `paused`: after a restart, none of them has a task.
    pub async fn unfinished_verification_runs(&self) -> StoreResult<Vec<VerificationRun>> {
        let rows: Vec<RunRow> = sqlx::query_as(&format!(
            "{RUN_SELECT} WHERE e.status IN ('running', 'paused') ORDER BY r.id"
        ))
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(VerificationRun::try_from).collect()
    }

    /// Writes a completed run's result; a second write for the same run is refused.
    pub async fn write_verification_result(
        &self,
        run_id: i64,
        rp_all_mm: f64,
        reference_rp_all_mm: Option<f64>,
        ratio_to_reference: Option<f64>,
        result_json: &str,
    ) -> StoreResult<()> {
        let at = Timestamp::now();
        let mut tx = self.pool.begin().await?;
        let written = sqlx::query(
            "INSERT OR IGNORE INTO verification_results (run_id, rp_all_mm, reference_rp_all_mm,
                ratio_to_reference, result_json, computed_at)
             VALUES (?, ?, ?, ?, ?, ?)",
        )
        .bind(run_id)
        .bind(rp_all_mm)
        .bind(reference_rp_all_mm)
        .bind(ratio_to_reference)
        .bind(result_json)
        .bind(at)
        .execute(&mut *tx)
        .await?
        .rows_affected();
        if written == 0 {
            return Err(StoreError::Conflict(format!(
                "verification run {run_id} already has its result"
            )));
        }
        sqlx::query(
            "INSERT INTO verification_events (run_id, status, by_user, at)
             VALUES (?, 'completed', NULL, ?)",
        )
        .bind(run_id)
        .bind(at)
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(())
    }

    pub async fn verification_result(&self, run_id: i64) -> StoreResult<Option<StoredResult>> {
        let row: Option<ResultRow> = sqlx::query_as(&format!("{RESULT_SELECT} WHERE run_id = ?"))
            .bind(run_id)
            .fetch_optional(&self.pool)
            .await?;
        Ok(row.map(StoredResult::from))
    }

    /// The newest completed reference run of `robot` with its result (its date is
    /// `computed_at`).
    pub async fn latest_reference_run(
        &self,
        robot: &str,
    ) -> StoreResult<Option<(VerificationRun, StoredResult)>> {
        let run: Option<RunRow> = sqlx::query_as(&format!(
            "{RUN_SELECT} JOIN verification_results v ON v.run_id = r.id
             WHERE r.robot = ? AND r.kind = 'reference' ORDER BY v.computed_at DESC, r.id DESC
             LIMIT 1"
        ))
        .bind(robot)
        .fetch_optional(&self.pool)
        .await?;
        let Some(run) = run.map(VerificationRun::try_from).transpose()? else {
            return Ok(None);
        };
        let result = self.verification_result(run.id).await?.ok_or_else(|| {
            StoreError::Corrupt(format!("reference run {} lost its result", run.id))
        })?;
        Ok(Some((run, result)))
    }

    /// Every run of a frame version, newest first.
    pub async fn frame_verification_runs(
        &self,
        frame_version_id: i64,
    ) -> StoreResult<Vec<VerificationRun>> {
        let rows: Vec<RunRow> = sqlx::query_as(&format!(
            "{RUN_SELECT} WHERE r.frame_version_id = ? ORDER BY r.id DESC"
        ))
        .bind(frame_version_id)
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(VerificationRun::try_from).collect()
    }

    /// The newest completed verification of a frame version, with its result.
    pub async fn latest_frame_verification(
        &self,
        frame_version_id: i64,
    ) -> StoreResult<Option<StoredResult>> {
        let row: Option<ResultRow> = sqlx::query_as(
            "SELECT v.run_id, v.rp_all_mm, v.reference_rp_all_mm, v.ratio_to_reference,
                v.result_json, v.computed_at
             FROM verification_results v JOIN verification_runs r ON r.id = v.run_id
             WHERE r.frame_version_id = ? ORDER BY v.computed_at DESC, v.run_id DESC LIMIT 1",
        )
        .bind(frame_version_id)
        .fetch_optional(&self.pool)
        .await?;
        Ok(row.map(StoredResult::from))
    }

    pub async fn insert_holdout_check(&self, new: NewHoldout<'_>) -> StoreResult<i64> {
        let [ux, uy, uz] = new.user_mm;
        let [rx, ry, rz] = new.robot_mm;
        let id = sqlx::query(
            "INSERT INTO holdout_checks (frame_version_id, session_id, marker, user_x, user_y,
                user_z, robot_x, robot_y, robot_z, error_mm, checked_by, checked_at)
             VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
        )
        .bind(new.frame_version_id)
        .bind(new.session_id)
        .bind(new.marker)
        .bind(ux)
        .bind(uy)
        .bind(uz)
        .bind(rx)
        .bind(ry)
        .bind(rz)
        .bind(new.error_mm)
        .bind(new.checked_by)
        .bind(Timestamp::now())
        .execute(&self.pool)
        .await?
        .last_insert_rowid();
        Ok(id)
    }

    /// A frame version's hold-out checks, newest first.
    pub async fn holdout_checks(&self, frame_version_id: i64) -> StoreResult<Vec<Holdout>> {
        Ok(sqlx::query_as(
            "SELECT id, marker, user_x, user_y, user_z, error_mm, checked_at
             FROM holdout_checks WHERE frame_version_id = ? ORDER BY id DESC",
        )
        .bind(frame_version_id)
        .fetch_all(&self.pool)
        .await?)
    }
}
