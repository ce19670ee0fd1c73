use sqlx::FromRow;

use super::calib_sessions::close_session;
use super::revisions::{Change, Edit, revise};
use super::{Store, StoreResult, from_json};
use crate::calib::Method;
use crate::kinds::{ChangeKind, SessionStatus, Timestamp};

/// An immutable frame version; the newest one of (robot, station, frame_name) is active.
#[derive(Clone, Debug)]
pub struct FrameVersion {
    pub id: i64,
    pub robot: String,
    pub station: String,
    pub frame_name: String,
    pub version: i64,
    /// P_robot = M · P_user, mm; row-major 4 × 4.
    pub matrix: [[f64; 4]; 4],
    pub method: Method,
    pub points: i64,
    pub rms_mm: Option<f64>,
    pub quality_json: String,
    pub session_id: Option<i64>,
    pub accepted_by: i64,
    pub accepted_at: Timestamp,
    /// Why a supervisor accepted this version despite a red verdict; `None` when it was not red.
    pub red_override_reason: Option<String>,
    /// The verdict it was accepted on (JSON of `session::Verdict`); `None` before 0013.
    pub verdict_json: Option<String>,
}

pub struct NewFrameVersion<'a> {
    pub session_id: i64,
    pub matrix: [[f64; 4]; 4],
    pub method: Method,
    pub points: i64,
    pub rms_mm: Option<f64>,
    pub quality_json: &'a str,
    /// Who accepts, from which revision of the session.
    pub edit: Edit,
    pub red_override_reason: Option<&'a str>,
    /// The verdict it is accepted on, JSON of `session::Verdict`.
    pub verdict_json: &'a str,
}

#[derive(FromRow)]
pub(super) struct FrameRow {
    id: i64,
    robot: String,
    station: String,
    frame_name: String,
    version: i64,
    matrix_json: String,
    method: Method,
    points: i64,
    rms_mm: Option<f64>,
    quality_json: String,
    session_id: Option<i64>,
    accepted_by: i64,
    accepted_at: Timestamp,
    red_override_reason: Option<String>,
    verdict_json: Option<String>,
}

impl TryFrom<FrameRow> for FrameVersion {
    type Error = super::StoreError;
    fn try_from(r: FrameRow) -> StoreResult<Self> {
        Ok(FrameVersion {
            matrix: from_json("frame_versions.matrix_json", &r.matrix_json)?,
            id: r.id,
            robot: r.robot,
            station: r.station,
            frame_name: r.frame_name,
            version: r.version,
            method: r.method,
            points: r.points,
            rms_mm: r.rms_mm,
            quality_json: r.quality_json,
            session_id: r.session_id,
            accepted_by: r.accepted_by,
            accepted_at: r.accepted_at,
            red_override_reason: r.red_override_reason,
            verdict_json: r.verdict_json,
        })
    }
}

pub(super) const FRAME_SELECT: &str =
    "SELECT id, robot, station, frame_name, version, matrix_json, method,
        points, rms_mm, quality_json, session_id, accepted_by, accepted_at, red_override_reason,
        verdict_json
    FROM frame_versions";

impl Store {
    /// The active frame: the newest version for the robot, station and frame name.
    pub async fn active_frame(
        &self,
        robot: &str,
        station: &str,
        frame_name: &str,
    ) -> StoreResult<Option<FrameVersion>> {
        let row: Option<FrameRow> = sqlx::query_as(&format!(
            "{FRAME_SELECT} WHERE robot = ? AND station = ? AND frame_name = ?
             ORDER BY version DESC LIMIT 1"
        ))
        .bind(robot)
        .bind(station)
        .bind(frame_name)
        .fetch_optional(&self.pool)
        .await?;
        row.map(FrameVersion::try_from).transpose()
    }

    pub async fn frame_version(&self, id: i64) -> StoreResult<Option<FrameVersion>> {
        let row: Option<FrameRow> = sqlx::query_as(&format!("{FRAME_SELECT} WHERE id = ?"))
            .bind(id)
            .fetch_optional(&self.pool)
            .await?;
        row.map(FrameVersion::try_from).transpose()
    }

    /// A version and whether it is active (no newer version of its robot, station and name):
    /// from memory when this process read it already, else in one query.
    pub async fn frame_version_and_active(
        &self,
        id: i64,
    ) -> StoreResult<Option<(FrameVersion, bool)>> {
        #[derive(FromRow)]
        struct Row {
            #[sqlx(flatten)]
            frame: FrameRow,
            active: bool,
        }
        let generation = match self.frames.get(id) {
            Ok(known) => return Ok(Some(known)),
            Err(generation) => generation,
        };
        let row: Option<Row> = sqlx::query_as(&format!(
            "SELECT f.*, NOT EXISTS (
                 SELECT 1 FROM frame_versions n
                 WHERE n.robot = f.robot AND n.station = f.station
                   AND n.frame_name = f.frame_name AND n.version > f.version) AS active
             FROM ({FRAME_SELECT} WHERE id = ?) f"
        ))
        .bind(id)
        .fetch_optional(&self.pool)
        .await?;
        let Some(row) = row else {
            return Ok(None);
        };
        let found = (FrameVersion::try_from(row.frame)?, row.active);
        self.frames.remember(generation, id, &found);
        Ok(Some(found))
    }

    /// The newest accepted frame of `robot` at any station: a reference run goes to the robot
    /// coordinates above its markers.
    pub async fn newest_frame_of_robot(&self, robot: &str) -> StoreResult<Option<FrameVersion>> {
        let row: Option<FrameRow> = sqlx::query_as(&format!(
            "{FRAME_SELECT} WHERE robot = ? ORDER BY accepted_at DESC, id DESC LIMIT 1"
        ))
        .bind(robot)
        .fetch_optional(&self.pool)
        .await?;
        row.map(FrameVersion::try_from).transpose()
    }

    /// Accepts an open session: in one transaction, the next version number of its frame is
    /// inserted and the session is closed as accepted, pointing at it.
    pub async fn accept_calib_session(&self, new: NewFrameVersion<'_>) -> StoreResult<i64> {
        let at = Timestamp::now();
        let mut tx = self.pool.begin().await?;
        revise(
            &mut tx,
            new.session_id,
            new.edit,
            Change::Closed(ChangeKind::Accepted),
            at,
        )
        .await?;
        let id = sqlx::query(
            "INSERT INTO frame_versions (robot, station, frame_name, version, matrix_json, method,
                points, rms_mm, quality_json, session_id, accepted_by, accepted_at,
                red_override_reason, verdict_json)
             SELECT s.robot, s.station, s.frame_name,
                COALESCE((SELECT MAX(f.version) FROM frame_versions f
                          WHERE f.robot = s.robot AND f.station = s.station
                            AND f.frame_name = s.frame_name), 0) + 1,
                ?, ?, ?, ?, ?, s.id, ?, ?, ?, ?
             FROM calib_sessions s WHERE s.id = ? AND s.status = 'open'",
        )
        .bind(super::to_json(&new.matrix)?)
        .bind(new.method)
        .bind(new.points)
        .bind(new.rms_mm)
        .bind(new.quality_json)
        .bind(new.edit.by)
        .bind(at)
        .bind(new.red_override_reason)
        .bind(new.verdict_json)
        .bind(new.session_id)
        .execute(&mut *tx)
        .await?
        .last_insert_rowid();
        close_session(
            &mut tx,
            new.session_id,
            SessionStatus::Accepted,
            Some(id),
            at,
        )
        .await?;
        tx.commit().await?;
        self.frames.forget_all();
        Ok(id)
    }
}
