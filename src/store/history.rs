//! What supervisors read: the session history (filtered, newest first, keyset pages), every
//! capture of a session with its burst, its latest fit, its verification runs, and the frame
//! versions of each frame. Read-only: nothing here writes.

use std::fmt;
use std::str::FromStr;

use chrono::NaiveDate;
use nalgebra::Matrix4;
use serde::de::IntoDeserializer;
use serde::{Deserialize, Deserializer, Serialize};
use sqlx::{FromRow, QueryBuilder, Sqlite};

use super::frames::FrameVersion;
use super::session_times::{push_step_ms_joins, step_ms_values};
use super::{RunState, Store, StoreError, StoreResult, StoredRunKind};
use crate::calib::{Frame, Method};
use crate::kinds::{CaptureSource, SessionStatus, Step, Timestamp};

/// Which sessions the history shows. Every field is optional; an empty value (a blank field
/// of the filter form) means "any". The same filter serves the pages, the exports and the API
/// (whose query parameters it documents).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, utoipa::IntoParams)]
#[serde(default)]
#[into_params(parameter_in = Query)]
pub struct HistoryFilter {
    #[serde(
        deserialize_with = "blank_is_none",
        skip_serializing_if = "Option::is_none"
    )]
    pub robot: Option<String>,
    #[serde(
        deserialize_with = "blank_is_none",
        skip_serializing_if = "Option::is_none"
    )]
    pub station: Option<String>,
    #[serde(
        deserialize_with = "blank_is_none",
        skip_serializing_if = "Option::is_none"
    )]
    pub frame_name: Option<String>,
    /// The operator's user name.
    #[serde(
        deserialize_with = "blank_is_none",
        skip_serializing_if = "Option::is_none"
    )]
    pub operator: Option<String>,
    /// A method's stored name: `three_point`, `best_fit` or `affine`.
    #[serde(
        deserialize_with = "blank_is_none",
        skip_serializing_if = "Option::is_none"
    )]
    pub method: Option<String>,
    /// `open`, `accepted` or `discarded`.
    #[serde(
        deserialize_with = "blank_is_none",
        skip_serializing_if = "Option::is_none"
    )]
    pub outcome: Option<SessionStatus>,
    /// Created at or after: a date (`2025-01-31`, from its start, UTC) or an RFC 3339 time.
    #[serde(
        deserialize_with = "blank_is_none",
        skip_serializing_if = "Option::is_none"
    )]
    #[param(schema_with = time_bound_schema)]
    pub from: Option<TimeBound>,
    /// Created before: an RFC 3339 time, or a date (that day included, UTC).
    #[serde(
        deserialize_with = "blank_is_none",
        skip_serializing_if = "Option::is_none"
    )]
    #[param(schema_with = time_bound_schema)]
    pub to: Option<TimeBound>,
}

/// A [`TimeBound`] in the OpenAPI document: a date or an RFC 3339 time.
fn time_bound_schema() -> utoipa::openapi::Schema {
    use utoipa::openapi::schema::{AnyOfBuilder, KnownFormat, ObjectBuilder, SchemaFormat, Type};
    let text = |format| {
        ObjectBuilder::new()
            .schema_type(Type::String)
            .format(Some(SchemaFormat::KnownFormat(format)))
    };
    utoipa::openapi::Schema::AnyOf(
        AnyOfBuilder::new()
            .item(text(KnownFormat::Date))
            .item(text(KnownFormat::DateTime))
            .build(),
    )
}

/// One end of the history's time range: a whole day (UTC), as the filter form's date fields
/// give it, or an instant, as a machine gives it (RFC 3339).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimeBound {
    Day(NaiveDate),
    At(Timestamp),
}

/// A time bound that is neither a date nor an RFC 3339 time.
#[derive(Debug, thiserror::Error)]
#[error("{0:?} is neither a date (2025-01-31) nor an RFC 3339 time")]
pub struct TimeBoundError(String);

impl TimeBound {
    /// The earliest stored time the range includes, when this bound is its start.
    pub(super) fn start(self) -> Timestamp {
        match self {
            TimeBound::Day(day) => day_start(day),
            TimeBound::At(at) => at,
        }
    }

    /// The earliest stored time past the range, when this bound is its end: a day includes
    /// itself, an instant does not.
    pub(super) fn end(self) -> Timestamp {
        match self {
            TimeBound::Day(day) => day_start(day.succ_opt().unwrap_or(day)),
            TimeBound::At(at) => at,
        }
    }
}

impl FromStr for TimeBound {
    type Err = TimeBoundError;
    fn from_str(text: &str) -> Result<Self, TimeBoundError> {
        if let Ok(day) = NaiveDate::parse_from_str(text, "%Y-%m-%d") {
            return Ok(TimeBound::Day(day));
        }
        text.parse()
            .map(TimeBound::At)
            .map_err(|_| TimeBoundError(text.to_owned()))
    }
}

/// As it was given: `2025-01-31`, or the instant in the stored form.
impl fmt::Display for TimeBound {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TimeBound::Day(day) => write!(f, "{day}"),
            TimeBound::At(at) => write!(f, "{at}"),
        }
    }
}

impl Serialize for TimeBound {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for TimeBound {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = <std::borrow::Cow<'de, str>>::deserialize(d)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

/// Reads an optional value, a blank string (an empty field of the filter form) being no
/// value; the error names the bad text and what is accepted, so the page can say what to fix.
fn blank_is_none<'de, D, T>(d: D) -> Result<Option<T>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    let text = Option::<String>::deserialize(d)?;
    match text.as_deref().map(str::trim) {
        None | Some("") => Ok(None),
        Some(t) => T::deserialize(t.to_owned().into_deserializer()).map(Some),
    }
}

/// Where a history page starts: just after (older than) this session. Keyset pagination on
/// (created_at, id) costs the same on page 1 and page 2 000, where OFFSET reads every row it
/// skips, and a session added meanwhile never shifts a page.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Cursor {
    pub created_at: Timestamp,
    pub id: i64,
}

impl Serialize for Cursor {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.encode())
    }
}

impl Cursor {
    /// As it travels in a URL: `created_at~id`.
    pub fn encode(&self) -> String {
        format!("{}~{}", self.created_at, self.id)
    }

    pub fn decode(text: &str) -> Option<Cursor> {
        let (created_at, id) = text.rsplit_once('~')?;
        Some(Cursor {
            created_at: created_at.parse().ok()?,
            id: id.parse().ok()?,
        })
    }
}

/// One line of the history.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HistoryRow {
    pub id: i64,
    pub created_at: Timestamp,
    pub robot: String,
    pub station: String,
    pub frame_name: String,
    pub operator: String,
    pub method: Method,
    pub layout: String,
    /// Markers of the session's layout.
    pub points: i64,
    pub outcome: SessionStatus,
    /// Where an open session stands.
    pub step: Step,
    pub updated_at: Timestamp,
    /// RMS residual of the accepted frame, else of the latest fit, mm.
    pub rms_mm: Option<f64>,
    /// RP_all of the latest completed verification run of the session's frame version, mm.
    pub rp_all_mm: Option<f64>,
    pub verification_run_id: Option<i64>,
    pub frame_version_id: Option<i64>,
    /// The verdict of the accepted frame, else of the latest fit (JSON of `session::Verdict`);
    /// `None` without a fit or on rows from before 0013. The history parses it.
    #[serde(skip)]
    pub verdict_json: Option<String>,
    /// Why a supervisor accepted the frame despite a red verdict.
    pub red_override_reason: Option<String>,
    /// Milliseconds per step in wizard order (`Step::ALL`), a running step up to the
    /// query's "now"; the history turns them into `session::StepTimes`.
    #[serde(skip)]
    pub step_ms: [i64; 4],
}

/// One session of the history as the query writes it: a JSON array of its values in the
/// order of [`HistoryFields`], the real numbers as text of 21 significant digits (JSON
/// itself would round them to 15), so each one reads back as the exact stored value.
fn history_fields() -> String {
    format!(
        "json_array(s.id, s.created_at, s.robot, s.station, s.frame_name, u.name, s.method,
            s.layout_name, json_array_length(s.layout_markers_json), s.status, s.step,
            s.updated_at, vres.run_id, s.frame_version_id,
            CASE WHEN f.id IS NOT NULL THEN f.verdict_json
                ELSE (SELECT so.verdict_json FROM solutions so WHERE so.session_id = s.id
                      ORDER BY so.id DESC LIMIT 1) END,
            f.red_override_reason, {steps}, {rms}, {rp_all})",
        steps = step_ms_values(),
        rms = exact_real(RMS_MM),
        rp_all = exact_real("vres.rp_all_mm"),
    )
}

/// The real `value` as text that reads back bit for bit, NULL staying NULL: SQLite's
/// `%!.20e` writes 21 significant digits, more than a double needs (20 million random ones
/// round-tripped when this was written; `history_rows`'s test reads awkward ones back).
fn exact_real(value: &str) -> String {
    format!("CASE WHEN {value} IS NULL THEN NULL ELSE printf('%!.20e', {value}) END")
}

/// Sessions of the history in the query's order, at most `limit`, from just after `after`:
/// one query that SQLite answers with a single text, the sessions' arrays joined. sqlx hands
/// every value of every row from its worker thread to the reader, a wake-up and an
/// allocation each; a chunk of rows as one value is what streams 100 000 sessions in well
/// under a second.
pub(super) async fn history_chunk<'c>(
    db: impl sqlx::Executor<'c, Database = Sqlite>,
    filter: &HistoryFilter,
    now: Timestamp,
    after: Option<&Cursor>,
    limit: i64,
) -> StoreResult<Vec<HistoryRow>> {
    let mut q = history_query(
        "SELECT group_concat(fields, ',' ORDER BY created_at DESC, id DESC) FROM (",
        filter,
        now,
        after,
        limit,
    );
    q.push(")");
    let joined: Option<String> = q.build_query_scalar().fetch_one(db).await?;
    let Some(joined) = joined else {
        return Ok(Vec::new());
    };
    let rows: Vec<HistoryFields> = serde_json::from_str(&format!("[{joined}]"))
        .map_err(|e| StoreError::Corrupt(format!("a history row: {e}")))?;
    Ok(rows.into_iter().map(HistoryRow::from).collect())
}

/// The values of [`history_fields`], in its order.
#[derive(Deserialize)]
struct HistoryFields {
    id: i64,
    created_at: Timestamp,
    robot: String,
    station: String,
    frame_name: String,
    operator: String,
    method: Method,
    layout: String,
    points: i64,
    status: SessionStatus,
    step: Step,
    updated_at: Timestamp,
    verification_run_id: Option<i64>,
    frame_version_id: Option<i64>,
    verdict_json: Option<String>,
    red_override_reason: Option<String>,
    start_ms: i64,
    placement_ms: i64,
    capture_ms: i64,
    result_ms: i64,
    #[serde(deserialize_with = "real_text")]
    rms_mm: Option<f64>,
    #[serde(deserialize_with = "real_text")]
    rp_all_mm: Option<f64>,
}

/// A real number written by `exact_real`.
fn real_text<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    Option::<std::borrow::Cow<'de, str>>::deserialize(d)?
        .map(|text| text.parse().map_err(serde::de::Error::custom))
        .transpose()
}

impl From<HistoryFields> for HistoryRow {
    fn from(f: HistoryFields) -> Self {
        HistoryRow {
            id: f.id,
            created_at: f.created_at,
            robot: f.robot,
            station: f.station,
            frame_name: f.frame_name,
            operator: f.operator,
            method: f.method,
            layout: f.layout,
            points: f.points,
            outcome: f.status,
            step: f.step,
            updated_at: f.updated_at,
            rms_mm: f.rms_mm,
            rp_all_mm: f.rp_all_mm,
            verification_run_id: f.verification_run_id,
            frame_version_id: f.frame_version_id,
            verdict_json: f.verdict_json,
            red_override_reason: f.red_override_reason,
            step_ms: [f.start_ms, f.placement_ms, f.capture_ms, f.result_ms],
        }
    }
}

/// The latest completed (it has a result) verification run of the session's frame version.
const LATEST_RUN: &str = "SELECT vr.id FROM verification_runs vr
    JOIN verification_results res ON res.run_id = vr.id
    WHERE vr.frame_version_id = s.frame_version_id ORDER BY vr.id DESC LIMIT 1";

/// RMS residual of `s`: of its accepted frame, else of its latest fit (needs `f`).
pub(super) const RMS_MM: &str = "COALESCE(f.rms_mm, (SELECT json_extract(so.result_json,
    '$.quality.rms_mm') FROM solutions so WHERE so.session_id = s.id ORDER BY so.id DESC LIMIT 1))";

/// The history query of `filter` as of `now` (a running step counts up to it), from `after`
/// on, at most `limit` rows, each its `fields` ([`history_fields`]) and its keyset
/// (`created_at`, `id`); `prefix` is put in front ([`history_chunk`] aggregates it, tests
/// prefix `EXPLAIN QUERY PLAN`).
pub(super) fn history_query<'a>(
    prefix: &str,
    filter: &'a HistoryFilter,
    now: Timestamp,
    after: Option<&'a Cursor>,
    limit: i64,
) -> QueryBuilder<'a, Sqlite> {
    // The run is looked up once per row (`vres`), for its id and its RP_all.
    let mut q = QueryBuilder::new(format!(
        "{prefix}SELECT {fields} AS fields, s.created_at, s.id
         FROM calib_sessions s
         JOIN users u ON u.id = s.operator_id
         LEFT JOIN frame_versions f ON f.id = s.frame_version_id
         LEFT JOIN verification_results vres ON vres.run_id = ({LATEST_RUN})",
        fields = history_fields(),
    ));
    push_step_ms_joins(&mut q, now);
    q.push(" WHERE 1 = 1");
    push_filter(&mut q, filter);
    if let Some(c) = after {
        q.push(" AND (s.created_at, s.id) < (")
            .push_bind(c.created_at)
            .push(", ")
            .push_bind(c.id)
            .push(")");
    }
    q.push(" ORDER BY s.created_at DESC, s.id DESC LIMIT ")
        .push_bind(limit);
    q
}

/// The conditions of `filter` on `calib_sessions s`, after a `WHERE`.
pub(super) fn push_filter<'a>(q: &mut QueryBuilder<'a, Sqlite>, filter: &'a HistoryFilter) {
    let mut equal = |column: &str, value: &'a Option<String>| {
        if let Some(v) = value {
            q.push(format!(" AND {column} = ")).push_bind(v.as_str());
        }
    };
    equal("s.robot", &filter.robot);
    equal("s.station", &filter.station);
    equal("s.frame_name", &filter.frame_name);
    equal("s.method", &filter.method);
    if let Some(name) = &filter.operator {
        // By id, so the (operator_id, created_at) index applies.
        q.push(" AND s.operator_id = (SELECT id FROM users WHERE name = ")
            .push_bind(name.as_str())
            .push(")");
    }
    if let Some(outcome) = filter.outcome {
        q.push(" AND s.status = ").push_bind(outcome);
    }
    if let Some(from) = filter.from {
        q.push(" AND s.created_at >= ").push_bind(from.start());
    }
    if let Some(to) = filter.to {
        q.push(" AND s.created_at < ").push_bind(to.end());
    }
}

/// Midnight UTC of `day`.
fn day_start(day: NaiveDate) -> Timestamp {
    Timestamp::from(day.and_time(chrono::NaiveTime::MIN).and_utc())
}

/// Every capture of a session, redone ones too, with its raw burst.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CaptureRecord {
    pub id: i64,
    pub marker: String,
    pub robot_mm: [f64; 3],
    pub spread_mm: Option<f64>,
    /// The burst's readings as stored (JSON), when it came from the robot.
    pub burst_json: Option<String>,
    pub source: CaptureSource,
    pub captured_by: String,
    pub captured_at: Timestamp,
    /// One more touch of its marker (migration 0019); otherwise it replaced the earlier ones.
    pub adds: bool,
}

#[derive(FromRow)]
struct CaptureRecordRow {
    id: i64,
    marker: String,
    x: f64,
    y: f64,
    z: f64,
    spread_mm: Option<f64>,
    burst_json: Option<String>,
    source: CaptureSource,
    captured_by: String,
    captured_at: Timestamp,
    adds: bool,
}

/// A stored fit of a session.
#[derive(Clone, Debug, PartialEq, FromRow)]
pub struct SolutionRecord {
    pub id: i64,
    pub method: Method,
    /// `{"method", "frame", "quality"}` as the session stored it.
    pub result_json: String,
    /// The verdict computed with the fit (JSON of `session::Verdict`); `None` before 0013.
    pub verdict_json: Option<String>,
    pub created_at: Timestamp,
}

/// A verification run of a session or its frame version, with its latest status and result.
#[derive(Clone, Debug, PartialEq, Serialize, FromRow)]
pub struct VerificationSummary {
    pub run_id: i64,
    pub kind: StoredRunKind,
    pub created_at: Timestamp,
    /// The newest event's status (`running`, `completed`, …); none before the first event.
    pub status: Option<RunState>,
    pub rp_all_mm: Option<f64>,
    pub ratio_to_reference: Option<f64>,
}

impl FrameVersion {
    /// The stored matrix as a frame; a matrix that is not a rigid frame is corrupt data.
    pub fn frame(&self) -> StoreResult<Frame> {
        let m = Matrix4::from_fn(|r, c| self.matrix[r][c]);
        Frame::from_matrix(&m).map_err(|e| {
            StoreError::Corrupt(format!("frame_versions.matrix_json of {}: {e}", self.id))
        })
    }
}

impl Store {
    /// A page of the history, newest first, as of `now`.
    pub async fn history_page(
        &self,
        filter: &HistoryFilter,
        now: Timestamp,
        after: Option<&Cursor>,
        limit: i64,
    ) -> StoreResult<Vec<HistoryRow>> {
        history_chunk(&self.pool, filter, now, after, limit).await
    }

    /// Every capture of the session in the order taken, redone ones included.
    pub async fn capture_records(&self, session_id: i64) -> StoreResult<Vec<CaptureRecord>> {
        let rows: Vec<CaptureRecordRow> = sqlx::query_as(
            "SELECT c.id, c.marker, c.x, c.y, c.z, c.spread_mm, c.burst_json, c.source,
                    u.name AS captured_by, c.captured_at, c.touch = 'adds' AS adds
             FROM captures c JOIN users u ON u.id = c.captured_by
             WHERE c.session_id = ? ORDER BY c.id",
        )
        .bind(session_id)
        .fetch_all(&self.pool)
        .await?;
        Ok(rows
            .into_iter()
            .map(|r| CaptureRecord {
                source: r.source,
                id: r.id,
                marker: r.marker,
                robot_mm: [r.x, r.y, r.z],
                spread_mm: r.spread_mm,
                burst_json: r.burst_json,
                captured_by: r.captured_by,
                captured_at: r.captured_at,
                adds: r.adds,
            })
            .collect())
    }

    /// The session's newest fit (the one its result screen showed).
    pub async fn latest_solution(&self, session_id: i64) -> StoreResult<Option<SolutionRecord>> {
        Ok(sqlx::query_as(
            "SELECT id, method, result_json, verdict_json, created_at FROM solutions
             WHERE session_id = ? ORDER BY id DESC LIMIT 1",
        )
        .bind(session_id)
        .fetch_optional(&self.pool)
        .await?)
    }

    /// Verification runs made in the session or of the frame version it produced, newest first.
    pub async fn verifications_of(
        &self,
        session_id: i64,
        frame_version_id: Option<i64>,
    ) -> StoreResult<Vec<VerificationSummary>> {
        let rows = sqlx::query_as(
            "SELECT vr.id AS run_id, vr.kind, vr.created_at,
                (SELECT e.status FROM verification_events e WHERE e.run_id = vr.id
                 ORDER BY e.id DESC LIMIT 1) AS status,
                res.rp_all_mm, res.ratio_to_reference
             FROM verification_runs vr
             LEFT JOIN verification_results res ON res.run_id = vr.id
             WHERE vr.session_id = ? OR vr.frame_version_id = ?
             ORDER BY vr.id DESC",
        )
        .bind(session_id)
        .bind(frame_version_id)
        .fetch_all(&self.pool)
        .await?;
        Ok(rows)
    }

    /// Every version of one frame, oldest first.
    pub async fn frame_versions_of(
        &self,
        robot: &str,
        station: &str,
        frame_name: &str,
    ) -> StoreResult<Vec<FrameVersion>> {
        self.frame_versions_where(Some((robot, station, frame_name)))
            .await
    }

    /// The newest `newest` versions of every frame, by robot, station, frame name and version,
    /// with how many versions each frame has in all: drift's input. SQLite ranks them (a window
    /// per frame), so a frame with thousands of versions costs what its newest ones cost.
    pub async fn newest_frame_versions(
        &self,
        newest: u32,
    ) -> StoreResult<(Vec<FrameVersion>, Vec<FrameVersionCount>)> {
        let rows: Vec<super::frames::FrameRow> = sqlx::query_as(&format!(
            "{} WHERE id IN (
                SELECT id FROM (
                    SELECT id, ROW_NUMBER() OVER (
                        PARTITION BY robot, station, frame_name ORDER BY version DESC) AS newest
                    FROM frame_versions)
                WHERE newest <= ?)
             ORDER BY robot, station, frame_name, version",
            super::frames::FRAME_SELECT
        ))
        .bind(i64::from(newest))
        .fetch_all(&self.pool)
        .await?;
        let counts = sqlx::query_as(
            "SELECT robot, station, frame_name, COUNT(*) AS versions FROM frame_versions
             GROUP BY robot, station, frame_name ORDER BY robot, station, frame_name",
        )
        .fetch_all(&self.pool)
        .await?;
        let versions = rows
            .into_iter()
            .map(FrameVersion::try_from)
            .collect::<StoreResult<_>>()?;
        Ok((versions, counts))
    }

    async fn frame_versions_where(
        &self,
        frame: Option<(&str, &str, &str)>,
    ) -> StoreResult<Vec<FrameVersion>> {
        let mut q =
            QueryBuilder::<Sqlite>::new(format!("{} WHERE 1 = 1", super::frames::FRAME_SELECT));
        if let Some((robot, station, frame_name)) = frame {
            q.push(" AND robot = ")
                .push_bind(robot)
                .push(" AND station = ")
                .push_bind(station)
                .push(" AND frame_name = ")
                .push_bind(frame_name);
        }
        q.push(" ORDER BY robot, station, frame_name, version");
        let rows: Vec<super::frames::FrameRow> = q.build_query_as().fetch_all(&self.pool).await?;
        rows.into_iter().map(FrameVersion::try_from).collect()
    }
}

/// How many versions a frame has.
#[derive(Clone, Debug, PartialEq, sqlx::FromRow)]
pub struct FrameVersionCount {
    pub robot: String,
    pub station: String,
    pub frame_name: String,
    pub versions: i64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cursor_round_trips_and_junk_is_refused() {
        let c = Cursor {
            created_at: "2025-01-31T09:15:02.123Z".parse().unwrap(),
            id: 42,
        };
        assert_eq!(c.encode(), "2025-01-31T09:15:02.123Z~42");
        assert_eq!(Cursor::decode(&c.encode()), Some(c));
        assert_eq!(Cursor::decode("yesterday~3"), None);
        assert_eq!(Cursor::decode("2025-01-31T09:15:02.123Z~x"), None);
    }

    #[test]
    fn a_day_bound_covers_the_day_and_an_instant_bound_is_exact() {
        let day: TimeBound = "2025-01-31".parse().unwrap();
        assert_eq!(day.start().to_string(), "2025-01-31T00:00:00.000Z");
        assert_eq!(day.end().to_string(), "2025-02-01T00:00:00.000Z");
        let at: TimeBound = "2025-01-31T10:15:00+01:00".parse().unwrap();
        assert_eq!(at.start().to_string(), "2025-01-31T09:15:00.000Z");
        assert_eq!(at.end(), at.start());
        assert_eq!(at.to_string(), "2025-01-31T09:15:00.000Z");
        assert_eq!(day.to_string(), "2025-01-31");
        assert!("yesterday".parse::<TimeBound>().is_err());
    }

    #[test]
    fn a_bad_filter_value_says_what_is_accepted() {
        let read = |q: &str| serde_urlencoded::from_str::<HistoryFilter>(q);
        let outcome = read("outcome=maybe").unwrap_err().to_string();
        assert!(
            outcome.contains("maybe") && outcome.contains("accepted"),
            "{outcome}"
        );
        let from = read("from=yesterday").unwrap_err().to_string();
        assert!(
            from.contains("yesterday") && from.contains("RFC 3339"),
            "{from}"
        );
        let blank = read("outcome=&from=&to=2025-01-31").unwrap();
        assert_eq!(blank.outcome, None);
        assert_eq!(
            blank.to,
            Some(TimeBound::Day(
                NaiveDate::from_ymd_opt(2025, 1, 31).unwrap()
            ))
        );
    }

    /// The plan of a history page for each single filter: read off an index, no sort, no scan
    /// of the whole table (at 100 000 sessions a sort or a scan is what makes a page slow).
    #[tokio::test]
    async fn every_filter_reads_an_index_in_order() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::open(&dir.path().join("plan.db")).await.unwrap();
        let text = |s: &str| Some(s.to_owned());
        let day = NaiveDate::from_ymd_opt(2025, 1, 31).map(TimeBound::Day);
        let filters = [
            HistoryFilter::default(),
            HistoryFilter {
                robot: text("r"),
                ..Default::default()
            },
            HistoryFilter {
                station: text("s"),
                ..Default::default()
            },
            HistoryFilter {
                frame_name: text("f"),
                ..Default::default()
            },
            HistoryFilter {
                robot: text("r"),
                station: text("s"),
                frame_name: text("f"),
                ..Default::default()
            },
            HistoryFilter {
                operator: text("o"),
                ..Default::default()
            },
            HistoryFilter {
                method: text("best_fit"),
                ..Default::default()
            },
            HistoryFilter {
                outcome: Some(SessionStatus::Accepted),
                ..Default::default()
            },
            HistoryFilter {
                from: day,
                to: day,
                ..Default::default()
            },
        ];
        let cursor = Cursor {
            created_at: "2025-01-31T09:15:02.123Z".parse().unwrap(),
            id: 42,
        };
        for filter in &filters {
            let rows: Vec<(i64, i64, i64, String)> = history_query(
                "EXPLAIN QUERY PLAN ",
                filter,
                Timestamp::now(),
                Some(&cursor),
                50,
            )
            .build_query_as()
            .fetch_all(&store.pool)
            .await
            .unwrap();
            let plan: Vec<&str> = rows.iter().map(|r| r.3.as_str()).collect();
            let joined = plan.join("\n");
            assert!(!joined.contains("TEMP B-TREE"), "{filter:?}\n{joined}");
            assert!(
                plan.iter()
                    .any(|p| p.starts_with("SEARCH s USING") || p.starts_with("SCAN s USING")),
                "{filter:?}\n{joined}"
            );
            assert!(!plan.contains(&"SCAN s"), "{filter:?}\n{joined}");
        }
    }
}
