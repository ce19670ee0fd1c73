//! Methods compared on the stored data, laid out like the study's Tables 4 and 5: per layout,
//! one row per method with its mean RMS residual, mean RP_all of the verified frames, number
//! of sessions and mean time, so a supervisor can choose the number of points for a station.

use std::collections::BTreeMap;

use serde::Serialize;

use super::{HistoryEntry, MethodKey, ReviewResult, Summary, all_history};
use crate::session::SessionStatus;
use crate::store::{HistoryFilter, Store};

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MethodRow {
    pub method: MethodKey,
    /// Accepted sessions.
    pub sessions: usize,
    /// Mean RMS residual of the fits, mm (three points have no residual: 0).
    pub mean_rms_mm: Option<f64>,
    /// Sessions whose frame has a completed verification run.
    pub verified: usize,
    /// Mean RP_all of those runs, mm.
    pub mean_rp_all_mm: Option<f64>,
    pub rp_all_sd_mm: Option<f64>,
    /// Mean session time, seconds.
    pub mean_time_s: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LayoutComparison {
    pub layout: String,
    pub rows: Vec<MethodRow>,
}

/// The comparison of the accepted sessions matching `filter` (its outcome is ignored).
pub async fn methods(store: &Store, filter: &HistoryFilter) -> ReviewResult<Vec<LayoutComparison>> {
    let accepted = HistoryFilter {
        outcome: Some(SessionStatus::Accepted),
        ..filter.clone()
    };
    Ok(compare_methods(&all_history(store, &accepted).await?))
}

/// Per layout (by name), per method (fewest points first).
pub fn compare_methods(entries: &[HistoryEntry]) -> Vec<LayoutComparison> {
    let mut groups: BTreeMap<String, BTreeMap<(i64, String), Vec<&HistoryEntry>>> = BTreeMap::new();
    for e in entries {
        groups
            .entry(e.row.layout.clone())
            .or_default()
            .entry((e.row.points, e.row.method.name().to_owned()))
            .or_default()
            .push(e);
    }
    groups
        .into_iter()
        .map(|(layout, methods)| LayoutComparison {
            layout,
            rows: methods.into_values().map(|group| row(&group)).collect(),
        })
        .collect()
}

fn row(group: &[&HistoryEntry]) -> MethodRow {
    let rms: Vec<f64> = group.iter().filter_map(|e| e.row.rms_mm).collect();
    let rp: Vec<f64> = group.iter().filter_map(|e| e.row.rp_all_mm).collect();
    let time: Vec<f64> = group.iter().map(|e| e.times.total_seconds).collect();
    let rp_summary = Summary::of(&rp);
    MethodRow {
        method: MethodKey::of(group[0]),
        sessions: group.len(),
        mean_rms_mm: Summary::of(&rms).map(|s| s.mean),
        verified: rp.len(),
        mean_rp_all_mm: rp_summary.map(|s| s.mean),
        rp_all_sd_mm: rp_summary.map(|s| s.sd),
        mean_time_s: Summary::of(&time).map(|s| s.mean),
    }
}
