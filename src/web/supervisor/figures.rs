//! `/times`, `/methods` and `/drift`: the figures of `review` as tables and SVG charts.

use crate::kinds::Timestamp;
use askama::Template;
use axum::extract::{RawQuery, State};
use axum::response::Html;

use super::super::pages::{Chrome, duration, mm};
use super::history::FilterView;
use super::{mm_or_dash, query};
use crate::charts::{Bar, BarChart, ChartError, LineChart, LineSeries, Threshold, ValueAxis};
use crate::gateway::{AppState, WebError, WebResult};
use crate::gateway::{SignedIn, Supervisor};
use crate::reports::{self, HistoryFilter, Summary};

/// A chart that cannot be drawn from stored figures is a server fault.
fn chart_failed(e: ChartError) -> WebError {
    WebError::internal(e.to_string())
}

/// `m:ss ± m:ss (n = 4)`.
fn spread(s: &Summary) -> String {
    format!("{} ± {} (n = {})", duration(s.mean), duration(s.sd), s.n)
}

struct StepRow {
    method: String,
    cells: Vec<String>,
    total: String,
}

#[derive(Template)]
#[template(path = "times.html")]
struct TimesPage {
    chrome: Chrome,
    filter: FilterView,
    show_outcome: bool,
    chart: Option<String>,
    step_titles: Vec<&'static str>,
    steps: Vec<StepRow>,
    operators: Vec<(String, String, String)>,
    trend: Option<String>,
    weeks: Vec<(String, String)>,
    /// Frame checks beside the calibrations: count, failed, time per check.
    checks: (usize, usize, String),
}

pub async fn times(
    State(state): State<AppState>,
    SignedIn { user, .. }: SignedIn<Supervisor>,
    RawQuery(raw): RawQuery,
) -> WebResult<Html<String>> {
    let filter: HistoryFilter = query(raw.as_deref())?;
    let report = reports::times(&state.store, &filter).await?;
    let chart = (!report.by_method.is_empty())
        .then(|| {
            BarChart {
                title: "Calibration time per method (mean ± sd)".into(),
                x_label: "method".into(),
                y_label: "calibration time (m:ss)".into(),
                bars: report
                    .by_method
                    .iter()
                    .map(|m| Bar {
                        label: m.method.label(),
                        mean: m.total_s.mean,
                        sd: m.total_s.sd,
                    })
                    .collect(),
            }
            .svg_on(ValueAxis::Seconds(duration))
        })
        .transpose()
        .map_err(chart_failed)?;
    let trend = (!report.by_week.is_empty())
        .then(|| {
            LineChart {
                title: "Mean calibration time per week".into(),
                x_label: "week (from Monday, UTC)".into(),
                y_label: "calibration time (m:ss)".into(),
                x_labels: report
                    .by_week
                    .iter()
                    .map(|w| w.week_start.format("%m-%d").to_string())
                    .collect(),
                series: vec![LineSeries {
                    name: "mean time".into(),
                    values: report.by_week.iter().map(|w| w.total_s.mean).collect(),
                }],
                threshold: None,
            }
            .svg_on(ValueAxis::Seconds(duration))
        })
        .transpose()
        .map_err(chart_failed)?;
    let step_titles = crate::session::Step::ALL
        .iter()
        .map(|s| s.title())
        .collect();
    let page = TimesPage {
        chrome: Chrome::from(&user),
        filter: FilterView::new(&state, &filter),
        show_outcome: false,
        chart,
        step_titles,
        steps: report
            .by_method
            .iter()
            .map(|m| StepRow {
                method: m.method.label(),
                cells: m.steps.iter().map(|s| spread(&s.seconds)).collect(),
                total: spread(&m.total_s),
            })
            .collect(),
        operators: report
            .by_operator
            .iter()
            .map(|o| (o.operator.clone(), o.method.label(), spread(&o.total_s)))
            .collect(),
        trend,
        weeks: report
            .by_week
            .iter()
            .map(|w| (w.week_start.to_string(), spread(&w.total_s)))
            .collect(),
        checks: (
            report.checks.count,
            report.checks.failed,
            report.checks.duration_s.as_ref().map_or("—".into(), spread),
        ),
    };
    Ok(Html(page.render()?))
}

struct MethodLine {
    method: String,
    sessions: usize,
    rms: String,
    rp_all: String,
    verified: usize,
    time: String,
}

#[derive(Template)]
#[template(path = "methods.html")]
struct MethodsPage {
    chrome: Chrome,
    filter: FilterView,
    show_outcome: bool,
    layouts: Vec<(String, Vec<MethodLine>)>,
}

pub async fn methods(
    State(state): State<AppState>,
    SignedIn { user, .. }: SignedIn<Supervisor>,
    RawQuery(raw): RawQuery,
) -> WebResult<Html<String>> {
    let filter: HistoryFilter = query(raw.as_deref())?;
    let comparison = reports::methods(&state.store, &filter).await?;
    let page = MethodsPage {
        chrome: Chrome::from(&user),
        filter: FilterView::new(&state, &filter),
        show_outcome: false,
        layouts: comparison
            .into_iter()
            .map(|l| {
                let lines = l
                    .rows
                    .iter()
                    .map(|r| MethodLine {
                        method: r.method.label(),
                        sessions: r.sessions,
                        rms: mm_or_dash(r.mean_rms_mm),
                        rp_all: match (r.mean_rp_all_mm, r.rp_all_sd_mm) {
                            (Some(mean), Some(sd)) => format!("{} ± {} mm", mm(mean), mm(sd)),
                            _ => "—".into(),
                        },
                        verified: r.verified,
                        time: r.mean_time_s.map_or("—".into(), duration),
                    })
                    .collect();
                (l.layout, lines)
            })
            .collect(),
    };
    Ok(Html(page.render()?))
}

struct VersionLine {
    id: i64,
    version: i64,
    accepted: String,
    method: String,
    /// The version's summary figure, by `Evidence` (no RMS for an exact three-point frame).
    summary: String,
    moved: String,
    turned: String,
    jump: bool,
    red_override_reason: Option<String>,
}

struct FrameBlock {
    robot: String,
    station: String,
    frame_name: String,
    /// The active version: its row id (for the link) and its version number (what is shown).
    active: Option<(i64, i64)>,
    age: String,
    due: Vec<String>,
    versions: Vec<VersionLine>,
    /// Versions older than those shown.
    older_versions: i64,
    /// Failed checks: (check id, what it found), each a "moved or bumped" event.
    failed_checks: Vec<(i64, String)>,
    charts: Vec<String>,
}

#[derive(Template)]
#[template(path = "drift.html")]
struct DriftPage {
    chrome: Chrome,
    translation_mm: String,
    rotation_deg: String,
    max_age_days: u32,
    frames: Vec<FrameBlock>,
}

pub async fn drift(
    State(state): State<AppState>,
    SignedIn { user, .. }: SignedIn<Supervisor>,
) -> WebResult<Html<String>> {
    let t = &state.settings.thresholds;
    let report = reports::drift(&state.store, t, Timestamp::now()).await?;
    let mut frames = Vec::with_capacity(report.len());
    for f in report {
        let changed: Vec<_> = f
            .versions
            .iter()
            .filter_map(|v| v.change.map(|c| (v, c)))
            .collect();
        let mut charts = Vec::new();
        if !changed.is_empty() {
            let x_labels: Vec<String> = changed
                .iter()
                .map(|(v, _)| format!("v{} {}", v.version, v.accepted_at.date()))
                .collect();
            let chart = |title: &str, unit: &str, values: Vec<f64>, limit: f64| LineChart {
                title: format!("{} · {}: {title}", f.robot, f.frame_name),
                x_label: "version".into(),
                y_label: format!("change from previous version ({unit})"),
                x_labels: x_labels.clone(),
                series: vec![LineSeries {
                    name: format!("{title} ({unit})"),
                    values,
                }],
                threshold: Some(Threshold {
                    value: limit,
                    label: format!("moved or bumped above {limit} {unit}"),
                }),
            };
            charts.push(
                chart(
                    "translation",
                    "mm",
                    changed.iter().map(|(_, c)| c.translation_mm).collect(),
                    t.drift_translation_mm,
                )
                .svg()
                .map_err(chart_failed)?,
            );
            charts.push(
                chart(
                    "rotation",
                    "°",
                    changed.iter().map(|(_, c)| c.rotation_deg).collect(),
                    t.drift_rotation_deg,
                )
                .svg()
                .map_err(chart_failed)?,
            );
        }
        frames.push(FrameBlock {
            active: f.versions.last().map(|v| (v.frame_version_id, v.version)),
            age: format!("{:.0} days", f.active_age_days.floor()),
            due: f.due.iter().map(|d| d.text()).collect(),
            failed_checks: f
                .failed_checks
                .iter()
                .map(|c| {
                    let [dx, dy, dz] = c.deviation_user_mm;
                    (
                        c.check_id,
                        format!(
                            "{}: v{} checked at {}, {} mm off (dx {dx:+.2}, dy {dy:+.2}, \
                             dz {dz:+.2} mm; tolerance {} mm)",
                            c.checked_at.date_time(),
                            c.version,
                            c.marker,
                            mm(c.deviation_mm),
                            mm(c.tolerance_mm)
                        ),
                    )
                })
                .collect(),
            versions: f
                .versions
                .iter()
                .map(|v| VersionLine {
                    id: v.frame_version_id,
                    version: v.version,
                    accepted: v.accepted_at.date_time().to_string(),
                    method: format!("{} · {} points", v.method.name(), v.points),
                    summary: v.summary.clone(),
                    red_override_reason: v.red_override_reason.clone(),
                    moved: v
                        .change
                        .map_or("—".into(), |c| format!("{} mm", mm(c.translation_mm))),
                    turned: v
                        .change
                        .map_or("—".into(), |c| format!("{:.3}°", c.rotation_deg)),
                    jump: v.jump,
                })
                .collect(),
            older_versions: f.older_versions,
            robot: f.robot,
            station: f.station,
            frame_name: f.frame_name,
            charts,
        });
    }
    let page = DriftPage {
        chrome: Chrome::from(&user),
        translation_mm: mm(t.drift_translation_mm),
        rotation_deg: format!("{:.3}", t.drift_rotation_deg),
        max_age_days: t.max_frame_age_days,
        frames,
    };
    Ok(Html(page.render()?))
}
