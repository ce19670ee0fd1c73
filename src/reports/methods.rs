//! Methods compared on the stored data, laid out like the study's Tables 4 and 5: per layout,
//! one row per method with its mean RMS residual, mean RP_all of the verified frames, number
//! of sessions and mean time, so a supervisor can choose the number of points for a station.

use serde::Serialize;

use super::{MethodKey, ReviewResult, Summary};
use crate::kinds::Timestamp;
use crate::session::SessionStatus;
use crate::store::{HistoryFilter, Mean, MethodFigures, Store};

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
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

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct LayoutComparison {
    pub layout: String,
    pub rows: Vec<MethodRow>,
}

/// The comparison of the accepted sessions matching `filter` (its outcome is ignored): per
/// layout (by name), per method (fewest points first), added up by SQLite.
pub async fn methods(store: &Store, filter: &HistoryFilter) -> ReviewResult<Vec<LayoutComparison>> {
    let accepted = HistoryFilter {
        outcome: Some(SessionStatus::Accepted),
        ..filter.clone()
    };
    let groups = store.method_figures(&accepted, Timestamp::now()).await?;
    let mut layouts: Vec<LayoutComparison> = Vec::new();
    for group in &groups {
        let row = row(group);
        match layouts.last_mut() {
            Some(last) if last.layout == group.layout => last.rows.push(row),
            _ => layouts.push(LayoutComparison {
                layout: group.layout.clone(),
                rows: vec![row],
            }),
        }
    }
    Ok(layouts)
}

fn row(group: &MethodFigures) -> MethodRow {
    let rp = Summary::of_moments(group.rp_all_mm, 1.0);
    MethodRow {
        method: MethodKey {
            method: group.method.clone(),
            points: group.points,
        },
        sessions: count(group.total_ms),
        mean_rms_mm: mean(group.rms_mm),
        verified: rp.map_or(0, |s| s.n),
        mean_rp_all_mm: rp.map(|s| s.mean),
        rp_all_sd_mm: rp.map(|s| s.sd),
        mean_time_s: mean(group.total_ms).map(|ms| ms / 1000.0),
    }
}

fn count(m: Mean) -> usize {
    usize::try_from(m.n).unwrap_or(0)
}

/// The mean, none over no sessions.
fn mean(m: Mean) -> Option<f64> {
    (m.n > 0).then_some(m.mean)
}
