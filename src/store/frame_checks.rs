//! Frame checks (one touched marker against M · u) and the stations' check settings; both
//! append-only.

use sqlx::FromRow;

use super::{HistoryFilter, Store, StoreResult, from_json, to_json};
use crate::kinds::{CaptureSource, Timestamp};

/// A stored frame check, with the frame version it checked and who checked.
#[derive(Clone, Debug)]
pub struct FrameCheck {
    pub id: i64,
    pub frame_version_id: i64,
    pub robot: String,
    pub station: String,
    pub frame_name: String,
    pub version: i64,
    pub marker: String,
    /// The marker's user coordinates, mm.
    pub user_mm: [f64; 3],
    /// The measured robot position, mm.
    pub robot_mm: [f64; 3],
    pub source: CaptureSource,
    /// Measured minus M · u, in user axes (dx, dy, dz), mm.
    pub deviation_user_mm: [f64; 3],
    pub deviation_mm: f64,
    pub tolerance_mm: f64,
    pub passed: bool,
    pub opened_at: Option<Timestamp>,
    pub checked_by: i64,
    pub checked_by_name: String,
    pub checked_at: Timestamp,
}

impl FrameCheck {
    /// From the check screen's opening to the verdict, s; `None` over the API.
    pub fn duration_s(&self) -> Option<f64> {
        self.opened_at
            .map(|opened| (self.checked_at - opened).num_milliseconds() as f64 / 1000.0)
    }
}

pub struct NewFrameCheck<'a> {
    pub frame_version_id: i64,
    pub marker: &'a str,
    pub user_mm: [f64; 3],
    pub robot_mm: [f64; 3],
    pub source: CaptureSource,
    pub deviation_user_mm: [f64; 3],
    pub deviation_mm: f64,
    pub tolerance_mm: f64,
    pub passed: bool,
    pub opened_at: Option<Timestamp>,
    pub checked_by: i64,
}

#[derive(FromRow)]
struct CheckRow {
    id: i64,
    frame_version_id: i64,
    robot: String,
    station: String,
    frame_name: String,
    version: i64,
    marker: String,
    user_json: String,
    robot_json: String,
    source: CaptureSource,
    deviation_json: String,
    deviation_mm: f64,
    tolerance_mm: f64,
    passed: bool,
    opened_at: Option<Timestamp>,
    checked_by: i64,
    checked_by_name: String,
    checked_at: Timestamp,
}

impl TryFrom<CheckRow> for FrameCheck {
    type Error = super::StoreError;
    fn try_from(r: CheckRow) -> StoreResult<Self> {
        Ok(FrameCheck {
            user_mm: from_json("frame_checks.user_json", &r.user_json)?,
            robot_mm: from_json("frame_checks.robot_json", &r.robot_json)?,
            deviation_user_mm: from_json("frame_checks.deviation_json", &r.deviation_json)?,
            id: r.id,
            frame_version_id: r.frame_version_id,
            robot: r.robot,
            station: r.station,
            frame_name: r.frame_name,
            version: r.version,
            marker: r.marker,
            source: r.source,
            deviation_mm: r.deviation_mm,
            tolerance_mm: r.tolerance_mm,
            passed: r.passed,
            opened_at: r.opened_at,
            checked_by: r.checked_by,
            checked_by_name: r.checked_by_name,
            checked_at: r.checked_at,
        })
    }
}

const CHECK_SELECT: &str = "SELECT c.id, c.frame_version_id, f.robot, f.station, f.frame_name,
        f.version, c.marker, c.user_json, c.robot_json, c.source, c.deviation_json,
        c.deviation_mm, c.tolerance_mm, c.passed, c.opened_at, c.checked_by,
        u.name AS checked_by_name, c.checked_at
    FROM frame_checks c
    JOIN frame_versions f ON f.id = c.frame_version_id
    JOIN users u ON u.id = c.checked_by";

/// A station's check marker: a name and its user coordinates, mm.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckMarker {
    pub name: String,
    pub user_mm: [f64; 3],
}

/// What a supervisor set for a station's checks (the newest setting).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StationCheckSettings {
    pub marker: Option<CheckMarker>,
    /// `None`: 3 × the robot's reference repeatability.
    pub tolerance_mm: Option<f64>,
}

impl Store {
    pub async fn insert_frame_check(&self, new: NewFrameCheck<'_>) -> StoreResult<i64> {
        let id = sqlx::query(
            "INSERT INTO frame_checks (frame_version_id, marker, user_json, robot_json, source,
                deviation_json, deviation_mm, tolerance_mm, passed, opened_at, checked_by,
                checked_at)
             VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
        )
        .bind(new.frame_version_id)
        .bind(new.marker)
        .bind(to_json(&new.user_mm)?)
        .bind(to_json(&new.robot_mm)?)
        .bind(new.source)
        .bind(to_json(&new.deviation_user_mm)?)
        .bind(new.deviation_mm)
        .bind(new.tolerance_mm)
        .bind(new.passed)
        .bind(new.opened_at)
        .bind(new.checked_by)
        .bind(Timestamp::now())
        .execute(&self.pool)
        .await?
        .last_insert_rowid();
        Ok(id)
    }

    pub async fn frame_check(&self, id: i64) -> StoreResult<Option<FrameCheck>> {
        let row: Option<CheckRow> = sqlx::query_as(&format!("{CHECK_SELECT} WHERE c.id = ?"))
            .bind(id)
            .fetch_optional(&self.pool)
            .await?;
        row.map(FrameCheck::try_from).transpose()
    }

    /// The checks of every version of the frame (robot, station, name), newest first.
    pub async fn frame_checks_of(
        &self,
        robot: &str,
        station: &str,
        frame_name: &str,
    ) -> StoreResult<Vec<FrameCheck>> {
        let rows: Vec<CheckRow> = sqlx::query_as(&format!(
            "{CHECK_SELECT} WHERE f.robot = ? AND f.station = ? AND f.frame_name = ?
             ORDER BY c.checked_at DESC, c.id DESC"
        ))
        .bind(robot)
        .bind(station)
        .bind(frame_name)
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(FrameCheck::try_from).collect()
    }

    /// The checks matching the history filter's robot, station, frame name, operator (who
    /// checked) and time range, newest first; at most `limit` when given. Method and outcome
    /// are a session's and do not apply to a check.
    pub async fn frame_checks_matching(
        &self,
        filter: &HistoryFilter,
        limit: Option<i64>,
    ) -> StoreResult<Vec<FrameCheck>> {
        let rows: Vec<CheckRow> = sqlx::query_as(&format!(
            "{CHECK_SELECT} WHERE (?1 IS NULL OR f.robot = ?1)
                AND (?2 IS NULL OR f.station = ?2)
                AND (?3 IS NULL OR f.frame_name = ?3)
                AND (?4 IS NULL OR u.name = ?4)
                AND (?5 IS NULL OR c.checked_at >= ?5)
                AND (?6 IS NULL OR c.checked_at < ?6)
             ORDER BY c.checked_at DESC, c.id DESC LIMIT ?7"
        ))
        .bind(filter.robot.as_deref())
        .bind(filter.station.as_deref())
        .bind(filter.frame_name.as_deref())
        .bind(filter.operator.as_deref())
        .bind(filter.from.map(|b| b.start()))
        .bind(filter.to.map(|b| b.end()))
        .bind(limit.unwrap_or(-1))
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(FrameCheck::try_from).collect()
    }

    /// Every failed check, oldest first: the "moved or bumped" events of `/drift`.
    pub async fn failed_frame_checks(&self) -> StoreResult<Vec<FrameCheck>> {
        let rows: Vec<CheckRow> = sqlx::query_as(&format!(
            "{CHECK_SELECT} WHERE c.passed = 0 ORDER BY c.checked_at, c.id"
        ))
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(FrameCheck::try_from).collect()
    }

    /// The newest check of each frame version that has one.
    pub async fn newest_check_per_version(&self) -> StoreResult<Vec<FrameCheck>> {
        let rows: Vec<CheckRow> = sqlx::query_as(&format!(
            "{CHECK_SELECT} WHERE c.id IN
                (SELECT MAX(id) FROM frame_checks GROUP BY frame_version_id)"
        ))
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(FrameCheck::try_from).collect()
    }

    /// Failed checks whose frame version has no `frame.check_failed` event yet, oldest first.
    pub async fn failed_checks_without_event(&self, limit: i64) -> StoreResult<Vec<FrameCheck>> {
        let rows: Vec<CheckRow> = sqlx::query_as(&format!(
            "{CHECK_SELECT} WHERE c.passed = 0
                AND NOT EXISTS (SELECT 1 FROM webhook_events e
                                WHERE e.kind = 'frame.check_failed'
                                  AND e.frame_version_id = c.frame_version_id)
             ORDER BY c.id LIMIT ?"
        ))
        .bind(limit)
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(FrameCheck::try_from).collect()
    }

    pub async fn station_check_settings(&self, station: &str) -> StoreResult<StationCheckSettings> {
        let row: Option<(Option<String>, Option<String>, Option<f64>)> = sqlx::query_as(
            "SELECT marker, user_json, tolerance_mm FROM station_check_settings
             WHERE station = ? ORDER BY id DESC LIMIT 1",
        )
        .bind(station)
        .fetch_optional(&self.pool)
        .await?;
        let Some((marker, user_json, tolerance_mm)) = row else {
            return Ok(StationCheckSettings::default());
        };
        let marker = match (marker, user_json) {
            (Some(name), Some(json)) => Some(CheckMarker {
                name,
                user_mm: from_json("station_check_settings.user_json", &json)?,
            }),
            _ => None,
        };
        Ok(StationCheckSettings {
            marker,
            tolerance_mm,
        })
    }

    pub async fn set_station_check_settings(
        &self,
        station: &str,
        settings: &StationCheckSettings,
        by: i64,
    ) -> StoreResult<()> {
        let user_json = settings
            .marker
            .as_ref()
            .map(|m| to_json(&m.user_mm))
            .transpose()?;
        sqlx::query(
            "INSERT INTO station_check_settings (station, marker, user_json, tolerance_mm,
                set_by, set_at)
             VALUES (?, ?, ?, ?, ?, ?)",
        )
        .bind(station)
        .bind(settings.marker.as_ref().map(|m| m.name.as_str()))
        .bind(user_json)
        .bind(settings.tolerance_mm)
        .bind(by)
        .bind(Timestamp::now())
        .execute(&self.pool)
        .await?;
        Ok(())
    }
}
