//! The filtered history as CSV and JSON.
//!
//! CSV follows RFC 4180 (CRLF line ends, a header row, fields with a comma, quote or line
//! break in double quotes, quotes doubled), starts with a UTF-8 byte order mark so spreadsheet
//! programs read it as UTF-8, and puts units in the column names. A text cell that starts
//! with `=`, `+`, `-`, `@`, a tab or a carriage return is prefixed with `'`: spreadsheets
//! would run it as a formula (CSV injection through a frame or user name).

use std::fmt::Write;

use futures::{Stream, StreamExt, stream};
use serde::Serialize;

use super::fixed::push_fixed;
use super::{HistoryEntry, ReviewError, ReviewResult, all_history};
use crate::session::Step;
use crate::store::{HistoryFilter, Store};

pub const CSV_HEADER: [&str; 21] = [
    "session_id",
    "created_at_utc",
    "robot",
    "station",
    "frame_name",
    "operator",
    "method",
    "layout",
    "points",
    "outcome",
    "rms_mm",
    "rp_all_mm",
    "total_s",
    "start_s",
    "placement_s",
    "capture_s",
    "result_s",
    "frame_version_id",
    "verification_run_id",
    // `exact` (three points: rms_mm judges nothing) or `fitted`.
    "evidence",
    "verdict_level",
];

/// Entries read from the store before a chunk of the export is sent on.
const CHUNK: usize = 256;

/// Room for a chunk of CSV lines (about 150 bytes each), so it is not grown line by line.
const CSV_CHUNK_BYTES: usize = CHUNK * 192;

/// The CSV of the history, in chunks as the store reads the rows: the first (the header and
/// the first rows) leaves at once, and memory stays at one chunk.
pub async fn history_csv(
    store: &Store,
    filter: &HistoryFilter,
) -> ReviewResult<impl Stream<Item = ReviewResult<String>> + use<>> {
    let history = all_history(store, filter).await?;
    let mut header = String::from("\u{feff}");
    let mut line = Line::new(&mut header);
    for name in CSV_HEADER {
        line.text(name);
    }
    line.end();
    let lines = history.entries.ready_chunks(CHUNK).map(|chunk| {
        let mut out = String::with_capacity(CSV_CHUNK_BYTES);
        for entry in chunk {
            push_entry(&mut out, &entry?);
        }
        Ok(out)
    });
    Ok(stream::once(async { Ok(header) }).chain(lines))
}

fn push_entry(out: &mut String, e: &HistoryEntry) {
    let r = &e.row;
    let step = |step: Step| {
        e.times
            .steps
            .iter()
            .find(|s| s.step == step)
            .map_or(0.0, |s| s.seconds)
    };
    let mut line = Line::new(out);
    line.number(r.id);
    line.text(&r.created_at.to_string());
    line.text(&r.robot);
    line.text(&r.station);
    line.text(&r.frame_name);
    line.text(&r.operator);
    line.text(r.method.name());
    line.text(&r.layout);
    line.number(r.points);
    line.text(r.outcome.as_str());
    line.mm(r.rms_mm);
    line.mm(r.rp_all_mm);
    line.seconds(e.times.total_seconds);
    for s in Step::ALL {
        line.seconds(step(s));
    }
    line.id(r.frame_version_id);
    line.id(r.verification_run_id);
    line.text(e.evidence.as_str());
    line.text(e.verdict.as_ref().map_or("", |v| v.level.as_str()));
    line.end();
}

/// One CSV line written straight into the chunk: a cell at a time, commas between them.
struct Line<'a> {
    out: &'a mut String,
    first: bool,
}

impl<'a> Line<'a> {
    fn new(out: &'a mut String) -> Self {
        Self { out, first: true }
    }

    fn next_cell(&mut self) -> &mut String {
        if !std::mem::take(&mut self.first) {
            self.out.push(',');
        }
        self.out
    }

    /// Written as is: numbers are never formulas, and a minus sign must stay a minus.
    fn number(&mut self, n: impl std::fmt::Display) {
        // Writing into a String cannot fail.
        let _ = write!(self.next_cell(), "{n}");
    }

    fn id(&mut self, id: Option<i64>) {
        let cell = self.next_cell();
        if let Some(id) = id {
            let _ = write!(cell, "{id}");
        }
    }

    /// Millimetres to 4 decimals; blank when there is none.
    fn mm(&mut self, mm: Option<f64>) {
        let cell = self.next_cell();
        if let Some(mm) = mm {
            push_fixed(cell, mm, 4);
        }
    }

    /// Seconds to 1 decimal.
    fn seconds(&mut self, s: f64) {
        push_fixed(self.next_cell(), s, 1);
    }

    fn text(&mut self, text: &str) {
        push_text(self.next_cell(), text);
    }

    fn end(self) {
        self.out.push_str("\r\n");
    }
}

fn push_text(out: &mut String, text: &str) {
    let guarded = text.starts_with(['=', '+', '-', '@', '\t', '\r']);
    // The guard is a quote mark, which needs no quoting itself.
    if !text.contains([',', '"', '\n', '\r']) {
        if guarded {
            out.push('\'');
        }
        out.push_str(text);
        return;
    }
    out.push('"');
    if guarded {
        out.push('\'');
    }
    for (i, part) in text.split('"').enumerate() {
        if i > 0 {
            out.push_str("\"\"");
        }
        out.push_str(part);
    }
    out.push('"');
}

/// What the JSON export says before its sessions.
#[derive(Serialize)]
struct HistoryJsonHead<'a> {
    filter: &'a HistoryFilter,
    count: i64,
    /// Lengths in mm, times in seconds, timestamps UTC (RFC 3339).
    units: &'static str,
}

/// The JSON of the history (`{filter, count, units, sessions}`, pretty-printed), in chunks
/// as the store reads the rows, byte for byte what `serde_json::to_string_pretty` makes of
/// the whole document.
pub async fn history_json(
    store: &Store,
    filter: &HistoryFilter,
) -> ReviewResult<impl Stream<Item = ReviewResult<String>> + use<>> {
    let history = all_history(store, filter).await?;
    let head = serde_json::to_string_pretty(&HistoryJsonHead {
        filter,
        count: history.count,
        units: "lengths mm, times s, timestamps UTC",
    })
    .map_err(|e| ReviewError::Export(e.to_string()))?;
    // The head's closing "\n}" gives way to the sessions.
    let open = format!(
        "{},\n  \"sessions\": [{}",
        head.trim_end_matches('}').trim_end(),
        if history.count == 0 { "" } else { "\n    " }
    );
    let close = if history.count == 0 {
        "]\n}"
    } else {
        "\n  ]\n}"
    };
    let mut first = true;
    let sessions = history.entries.ready_chunks(CHUNK).map(move |chunk| {
        let mut out = String::new();
        for entry in chunk {
            if !std::mem::take(&mut first) {
                out.push_str(",\n    ");
            }
            let json = serde_json::to_string_pretty(&entry?)
                .map_err(|e| ReviewError::Export(e.to_string()))?;
            // One level deeper: inside `sessions`. A line break inside a string is escaped,
            // so every real one starts a line of the document.
            out.push_str(&json.replace('\n', "\n    "));
        }
        Ok(out)
    });
    Ok(stream::once(async { Ok(open) })
        .chain(sessions)
        .chain(stream::once(async move { Ok(close.to_owned()) })))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(t: &str) -> String {
        let mut out = String::new();
        push_text(&mut out, t);
        out
    }

    #[test]
    fn quoting_and_the_formula_guard() {
        assert_eq!(text("plain"), "plain");
        assert_eq!(text("a,\"b\""), "\"a,\"\"b\"\"\"");
        assert_eq!(text("=1+2"), "'=1+2");
        assert_eq!(text("-x,y"), "\"'-x,y\"");
        assert_eq!(text("@SUM(A1)"), "'@SUM(A1)");
        assert_eq!(text("line\nbreak"), "\"line\nbreak\"");
    }
}
