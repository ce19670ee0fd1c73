//! The history: store rows with the time each session took (from `session::StepTimes`).

use futures::{Stream, StreamExt};
use serde::Serialize;

use super::ReviewResult;
use crate::calib::Evidence;
use crate::kinds::Timestamp;
use crate::session::{StepTimes, Verdict};
use crate::store::{
    Cursor, FrameVersion, HistoryFilter, HistoryRow, Store, StoreError, StoreResult,
};

/// Rows per page unless asked otherwise: a screenful on a tablet.
pub const DEFAULT_PAGE_SIZE: i64 = 50;
pub const MAX_PAGE_SIZE: i64 = 500;

#[derive(Clone, Debug, Serialize)]
pub struct HistoryEntry {
    #[serde(flatten)]
    pub row: HistoryRow,
    /// Seconds per step and in total; an open session counts up to now.
    pub times: StepTimes,
    /// What the fit's figures can judge: a three-point frame's RMS judges nothing.
    pub evidence: Evidence,
    /// The verdict of the accepted frame, else of the latest fit; none without a fit or on a
    /// session from before verdicts were stored.
    pub verdict: Option<Verdict>,
}

#[derive(Clone, Debug, Serialize)]
pub struct HistoryPage {
    pub entries: Vec<HistoryEntry>,
    /// Where the next (older) page starts; none on the last page.
    pub next: Option<Cursor>,
}

/// One page of at most `limit` sessions (clamped to 1..=[`MAX_PAGE_SIZE`]) older than `after`.
pub async fn history_page(
    store: &Store,
    filter: &HistoryFilter,
    after: Option<&Cursor>,
    limit: i64,
) -> ReviewResult<HistoryPage> {
    let limit = limit.clamp(1, MAX_PAGE_SIZE);
    // One row more than shown tells whether there is a next page, so the last page never
    // links to an empty one.
    let mut rows = store
        .history_page(filter, Timestamp::now(), after, limit + 1)
        .await?;
    let more = rows.len() as i64 > limit;
    rows.truncate(limit as usize);
    let next = more.then(|| rows.last().map(cursor_of)).flatten();
    Ok(HistoryPage {
        entries: rows.into_iter().map(entry_of).collect::<StoreResult<_>>()?,
        next,
    })
}

/// How many sessions match, and all of them, newest first, as the consumer reads them: the
/// exports stream this, so a history of any length takes the same memory.
pub struct HistoryEntries<S> {
    pub count: i64,
    pub entries: S,
}

/// Every session of the filter, newest first (one snapshot: `count` is the stream's length).
pub async fn all_history(
    store: &Store,
    filter: &HistoryFilter,
) -> ReviewResult<HistoryEntries<impl Stream<Item = ReviewResult<HistoryEntry>> + use<>>> {
    let rows = store.history_rows(filter.clone(), Timestamp::now()).await?;
    Ok(HistoryEntries {
        count: rows.count,
        entries: rows.rows.map(|row| Ok(entry_of(row?)?)),
    })
}

fn cursor_of(row: &HistoryRow) -> Cursor {
    Cursor {
        created_at: row.created_at,
        id: row.id,
    }
}

fn entry_of(row: HistoryRow) -> StoreResult<HistoryEntry> {
    let verdict = stored_verdict(row.verdict_json.as_deref(), &format!("session {}", row.id))?;
    Ok(HistoryEntry {
        evidence: Evidence::of(row.method, row.points as usize),
        times: StepTimes::of_ms(row.step_ms),
        row,
        verdict,
    })
}

/// The verdict a frame version was accepted on; none on a version from before verdicts were
/// stored.
pub fn frame_verdict(frame: &FrameVersion) -> StoreResult<Option<Verdict>> {
    stored_verdict(
        frame.verdict_json.as_deref(),
        &format!("frame version {}", frame.id),
    )
}

/// A verdict as stored (JSON of [`Verdict`]); `of` names the row when the text does not parse.
pub(super) fn stored_verdict(json: Option<&str>, of: &str) -> StoreResult<Option<Verdict>> {
    json.map(|text| {
        serde_json::from_str(text).map_err(|e| StoreError::Corrupt(format!("verdict of {of}: {e}")))
    })
    .transpose()
}
