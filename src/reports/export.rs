//! The filtered history as CSV and JSON.
//!
//! CSV follows RFC 4180 (CRLF line ends, a header row, fields with a comma, quote or line
//! break in double quotes, quotes doubled), starts with a UTF-8 byte order mark so spreadsheet
//! programs read it as UTF-8, and puts units in the column names. A text cell that starts
//! with `=`, `+`, `-`, `@`, a tab or a carriage return is prefixed with `'`: spreadsheets
//! would run it as a formula (CSV injection through a frame or user name).

use futures::{Stream, StreamExt, stream};
use serde::Serialize;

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

enum Cell<'a> {
    Text(&'a str),
    /// Written as is: numbers are never formulas, and a minus sign must stay a minus.
    Number(String),
}

/// Entries read from the store before a chunk of the export is sent on.
const CHUNK: usize = 256;

/// The CSV of the history, in chunks as the store reads the rows: the first (the header and
/// the first rows) leaves at once, and memory stays at one chunk.
pub async fn history_csv(
    store: &Store,
    filter: &HistoryFilter,
) -> ReviewResult<impl Stream<Item = ReviewResult<String>> + use<>> {
    let history = all_history(store, filter).await?;
    let mut header = String::from("\u{feff}");
    push_line(&mut header, CSV_HEADER.iter().map(|h| Cell::Text(h)));
    let lines = history.entries.ready_chunks(CHUNK).map(|chunk| {
        let mut out = String::new();
        for entry in chunk {
            push_entry(&mut out, &entry?);
        }
        Ok(out)
    });
    Ok(stream::once(async { Ok(header) }).chain(lines))
}

fn push_entry(out: &mut String, e: &HistoryEntry) {
    let r = &e.row;
    let created_at = r.created_at.to_string();
    let step = |step: Step| {
        e.times
            .steps
            .iter()
            .find(|s| s.step == step)
            .map_or(0.0, |s| s.seconds)
    };
    let optional = |v: Option<f64>, decimals: usize| {
        Cell::Number(v.map_or(String::new(), |v| format!("{v:.decimals$}")))
    };
    let id = |v: Option<i64>| Cell::Number(v.map_or(String::new(), |v| v.to_string()));
    push_line(
        out,
        [
            Cell::Number(r.id.to_string()),
            Cell::Text(&created_at),
            Cell::Text(&r.robot),
            Cell::Text(&r.station),
            Cell::Text(&r.frame_name),
            Cell::Text(&r.operator),
            Cell::Text(r.method.name()),
            Cell::Text(&r.layout),
            Cell::Number(r.points.to_string()),
            Cell::Text(r.outcome.as_str()),
            optional(r.rms_mm, 4),
            optional(r.rp_all_mm, 4),
            Cell::Number(format!("{:.1}", e.times.total_seconds)),
            Cell::Number(format!("{:.1}", step(Step::Start))),
            Cell::Number(format!("{:.1}", step(Step::Placement))),
            Cell::Number(format!("{:.1}", step(Step::Capture))),
            Cell::Number(format!("{:.1}", step(Step::Result))),
            id(r.frame_version_id),
            id(r.verification_run_id),
            Cell::Text(e.evidence.as_str()),
            Cell::Text(e.verdict.as_ref().map_or("", |v| v.level.as_str())),
        ]
        .into_iter(),
    );
}

fn push_line<'a>(out: &mut String, cells: impl Iterator<Item = Cell<'a>>) {
    for (i, cell) in cells.enumerate() {
        if i > 0 {
            out.push(',');
        }
        match cell {
            Cell::Number(text) => out.push_str(&text),
            Cell::Text(text) => push_text(out, text),
        }
    }
    out.push_str("\r\n");
}

fn push_text(out: &mut String, text: &str) {
    let guarded = if text.starts_with(['=', '+', '-', '@', '\t', '\r']) {
        format!("'{text}")
    } else {
        text.to_owned()
    };
    if guarded.contains([',', '"', '\n', '\r']) {
        out.push('"');
        out.push_str(&guarded.replace('"', "\"\""));
        out.push('"');
    } else {
        out.push_str(&guarded);
    }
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
