//! `/history` (filtered, keyset pages), its CSV and JSON exports, and `/history/{id}`.

use askama::Template;
use axum::body::Body;
use axum::extract::{Path, RawQuery, State};
use axum::http::header;
use axum::response::{Html, IntoResponse, Response};
use futures::Stream;
use serde::Deserialize;

use super::super::pages::{Chrome, duration, mm};
use super::frames::CheckLine;
use super::verdict::VerdictView;
use super::{encode, mm_or_dash, query};
use crate::calib::Evidence;
use crate::gateway::{AppState, WebError, WebResult};
use crate::gateway::{SignedIn, Supervisor};
use crate::reports::{self, Cursor, DEFAULT_PAGE_SIZE, HistoryEntry, HistoryFilter, ReviewError};
use crate::store::RunState;

#[derive(Deserialize, Default)]
#[serde(default)]
struct PageQuery {
    cursor: Option<String>,
    limit: Option<i64>,
}

/// The filter form's current values (blank for "any").
pub(super) struct FilterView {
    pub robot: String,
    pub station: String,
    pub frame_name: String,
    pub operator: String,
    pub method: String,
    pub outcome: String,
    pub from: String,
    pub to: String,
    pub robots: Vec<String>,
    pub stations: Vec<String>,
    pub methods: [&'static str; 3],
    pub outcomes: [&'static str; 3],
}

impl FilterView {
    pub fn new(state: &AppState, f: &HistoryFilter) -> Self {
        let text = |v: &Option<String>| v.clone().unwrap_or_default();
        let date =
            |d: Option<crate::store::TimeBound>| d.map(|d| d.to_string()).unwrap_or_default();
        Self {
            robot: text(&f.robot),
            station: text(&f.station),
            frame_name: text(&f.frame_name),
            operator: text(&f.operator),
            method: text(&f.method),
            outcome: f.outcome.map(|o| o.as_str().to_owned()).unwrap_or_default(),
            from: date(f.from),
            to: date(f.to),
            robots: state
                .settings
                .robots
                .iter()
                .map(|r| r.name.clone())
                .collect(),
            stations: state
                .settings
                .stations
                .iter()
                .map(|s| s.name.clone())
                .collect(),
            methods: ["three_point", "best_fit", "affine"],
            outcomes: ["open", "accepted", "discarded"],
        }
    }
}

struct HistoryLine {
    id: i64,
    when: String,
    operator: String,
    robot: String,
    station: String,
    frame_name: String,
    method: String,
    points: i64,
    /// The fit's summary figure, by [`Evidence`] (no RMS for a frame exact by construction).
    summary: String,
    verdict: VerdictView,
    red_override_reason: Option<String>,
    rp_all: String,
    run_id: Option<i64>,
    total: String,
    outcome: &'static str,
}

impl From<&HistoryEntry> for HistoryLine {
    fn from(e: &HistoryEntry) -> Self {
        let r = &e.row;
        Self {
            id: r.id,
            when: r.created_at.date_time().to_string(),
            operator: r.operator.clone(),
            robot: r.robot.clone(),
            station: r.station.clone(),
            frame_name: r.frame_name.clone(),
            method: r.method.name().to_owned(),
            points: r.points,
            summary: e.evidence.summary(r.points, r.rms_mm),
            verdict: VerdictView::of(e.verdict.as_ref(), r.rms_mm.is_some()),
            red_override_reason: r.red_override_reason.clone(),
            rp_all: mm_or_dash(r.rp_all_mm),
            run_id: r.verification_run_id,
            total: duration(e.times.total_seconds),
            outcome: r.outcome.as_str(),
        }
    }
}

#[derive(Template)]
#[template(path = "history.html")]
struct HistoryPage {
    chrome: Chrome,
    filter: FilterView,
    show_outcome: bool,
    lines: Vec<HistoryLine>,
    /// The filter as a query string, for the export links.
    query: String,
    next: Option<String>,
    paged: bool,
    /// The newest frame checks matching the filter (first page only).
    checks: Vec<CheckLine>,
}

/// How many checks the history's first page lists.
const CHECKS_SHOWN: i64 = 50;

pub async fn page(
    State(state): State<AppState>,
    SignedIn { user, .. }: SignedIn<Supervisor>,
    RawQuery(raw): RawQuery,
) -> WebResult<Html<String>> {
    let filter: HistoryFilter = query(raw.as_deref())?;
    let paging: PageQuery = query(raw.as_deref())?;
    let cursor = paging
        .cursor
        .as_deref()
        .map(|c| {
            Cursor::decode(c).ok_or_else(|| {
                WebError::bad_request(format!("the page position {c:?} is not valid"))
            })
        })
        .transpose()?;
    let limit = paging.limit.unwrap_or(DEFAULT_PAGE_SIZE);
    let page = reports::history_page(&state.store, &filter, cursor.as_ref(), limit).await?;
    let checks = match cursor {
        Some(_) => Vec::new(),
        None => state
            .store
            .frame_checks_matching(&filter, Some(CHECKS_SHOWN))
            .await?
            .iter()
            .map(CheckLine::from)
            .collect(),
    };
    let query = encode(&filter)?;
    let next = page
        .next
        .map(|c| {
            let link = [("cursor", c.encode()), ("limit", limit.to_string())];
            Ok::<_, WebError>(format!("/history?{}&{}", query, encode(&link)?))
        })
        .transpose()?;
    Ok(Html(
        HistoryPage {
            chrome: Chrome::from(&user),
            filter: FilterView::new(&state, &filter),
            show_outcome: true,
            lines: page.entries.iter().map(HistoryLine::from).collect(),
            query,
            next,
            paged: cursor.is_some(),
            checks,
        }
        .render()?,
    ))
}

/// `attachment` with a file name, so the browser saves the export; the body streams as the
/// store reads the rows (a fault midway cuts the download, which the browser shows failed).
fn download<S>(mime: &'static str, file_name: &str, body: S) -> Response
where
    S: Stream<Item = Result<String, ReviewError>> + Send + 'static,
{
    (
        [
            (header::CONTENT_TYPE, mime.to_owned()),
            (
                header::CONTENT_DISPOSITION,
                format!("attachment; filename=\"{file_name}\""),
            ),
        ],
        Body::from_stream(body),
    )
        .into_response()
}

pub async fn csv(
    State(state): State<AppState>,
    SignedIn { .. }: SignedIn<Supervisor>,
    RawQuery(raw): RawQuery,
) -> WebResult<Response> {
    let filter: HistoryFilter = query(raw.as_deref())?;
    Ok(download(
        "text/csv; charset=utf-8",
        "uframe-history.csv",
        reports::history_csv(&state.store, &filter).await?,
    ))
}

pub async fn json(
    State(state): State<AppState>,
    SignedIn { .. }: SignedIn<Supervisor>,
    RawQuery(raw): RawQuery,
) -> WebResult<Response> {
    let filter: HistoryFilter = query(raw.as_deref())?;
    Ok(download(
        "application/json",
        "uframe-history.json",
        reports::history_json(&state.store, &filter).await?,
    ))
}

struct VisitLine {
    step: &'static str,
    started: String,
    ended: String,
    time: String,
}

struct CaptureLine {
    id: i64,
    marker: String,
    robot_mm: [String; 3],
    spread: String,
    source: &'static str,
    by: String,
    at: String,
    burst: Option<String>,
    readings: usize,
    /// "used", or which later capture superseded it.
    fate: String,
    superseded: bool,
    /// The distance check failed right after this capture: the failing pairs, in words.
    check_failed: Option<String>,
}

struct RunLine {
    id: i64,
    kind: String,
    at: String,
    status: String,
    rp_all: String,
    ratio: String,
}

struct QualityView {
    /// The fit's summary figure, by [`Evidence`].
    summary: String,
    residual_heading: &'static str,
    /// More points than the method needs: max and leave-one-out judge the fit.
    fitted: bool,
    max: String,
    flatness: String,
    points: Vec<(String, String, String)>,
    notes: Vec<String>,
    json: String,
}

#[derive(Template)]
#[template(path = "history_detail.html")]
struct DetailPage {
    chrome: Chrome,
    id: i64,
    robot: String,
    station: String,
    frame_name: String,
    layout: String,
    method: String,
    operator: String,
    created: String,
    outcome: &'static str,
    visits: Vec<VisitLine>,
    total: String,
    captures: Vec<CaptureLine>,
    quality: Option<QualityView>,
    verdict: VerdictView,
    runs: Vec<RunLine>,
    frame: Option<(i64, i64)>,
    /// Why a supervisor accepted the frame despite a red verdict.
    red_override_reason: Option<String>,
}

pub async fn detail(
    State(state): State<AppState>,
    SignedIn { user, .. }: SignedIn<Supervisor>,
    Path(id): Path<i64>,
) -> WebResult<Html<String>> {
    let tolerance_mm = state.settings.thresholds.distance_tolerance_mm;
    let d = reports::session_detail(&state.store, id, tolerance_mm).await?;
    let evidence = Evidence::of(d.session.method, d.session.markers.len());
    let quality = d.quality.as_ref().map(|q| QualityView {
        summary: evidence.summary(d.session.markers.len() as i64, Some(q.rms_mm)),
        residual_heading: evidence.residual_heading(),
        fitted: evidence == Evidence::Fitted,
        max: mm(q.max_mm),
        flatness: mm(q.flatness_mm),
        points: d
            .session
            .markers
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let loo = q.loo_mm.as_ref().and_then(|l| l.get(i).copied().flatten());
                (
                    m.name.clone(),
                    q.residuals_mm.get(i).map_or("—".into(), |v| mm(*v)),
                    loo.map_or("—".into(), mm),
                )
            })
            .collect(),
        notes: q.notes.clone(),
        json: d
            .solution
            .as_ref()
            .map(|s| pretty(&s.result_json))
            .unwrap_or_default(),
    });
    let page = DetailPage {
        chrome: Chrome::from(&user),
        id,
        robot: d.session.robot.clone(),
        station: d.session.station.clone(),
        frame_name: d.session.frame_name.clone(),
        layout: d.session.layout_name.clone(),
        method: d.session.method.name().to_owned(),
        operator: d.session.operator_name.clone(),
        created: d.session.created_at.date_time().to_string(),
        outcome: d.session.status.as_str(),
        visits: d
            .visits
            .iter()
            .map(|v| VisitLine {
                step: v.step.title(),
                started: v.started_at.date_time().to_string(),
                ended: v
                    .ended_at
                    .map_or("running".into(), |at| at.date_time().to_string()),
                time: duration(v.seconds),
            })
            .collect(),
        total: duration(d.times.total_seconds),
        verdict: VerdictView::of(d.verdict.as_ref(), d.solution.is_some()),
        captures: d
            .captures
            .iter()
            .zip(&d.fates)
            .map(|(c, fate)| CaptureLine {
                fate: fate.superseded_by.map_or("used".into(), |(_, at)| {
                    format!(
                        "superseded by a later capture of {} at {}",
                        c.marker,
                        at.as_utc().format("%H:%M")
                    )
                }),
                superseded: fate.superseded_by.is_some(),
                check_failed: (!fate.failing.is_empty()).then(|| {
                    fate.failing
                        .iter()
                        .map(|p| format!("{}–{} off by {} mm", p.a, p.b, mm(p.error_mm)))
                        .collect::<Vec<_>>()
                        .join(", ")
                        + &format!(" (tolerance {} mm)", mm(tolerance_mm))
                }),
                id: c.id,
                marker: c.marker.clone(),
                robot_mm: c.robot_mm.map(mm),
                spread: mm_or_dash(c.spread_mm),
                source: c.source.as_str(),
                by: c.captured_by.clone(),
                at: c.captured_at.date_time().to_string(),
                readings: c
                    .burst_json
                    .as_deref()
                    .and_then(|b| serde_json::from_str::<Vec<serde_json::Value>>(b).ok())
                    .map_or(0, |r| r.len()),
                burst: c.burst_json.as_deref().map(pretty),
            })
            .collect(),
        quality,
        runs: d
            .verifications
            .iter()
            .map(|r| RunLine {
                id: r.run_id,
                kind: r.kind.as_str().to_owned(),
                at: r.created_at.date_time().to_string(),
                status: r.status.map_or("created", RunState::as_str).to_owned(),
                rp_all: mm_or_dash(r.rp_all_mm),
                ratio: r
                    .ratio_to_reference
                    .map_or("—".into(), |v| format!("{v:.2} × reference")),
            })
            .collect(),
        frame: d.frame.as_ref().map(|f| (f.id, f.version)),
        red_override_reason: d.frame.as_ref().and_then(|f| f.red_override_reason.clone()),
    };
    Ok(Html(page.render()?))
}

/// Stored JSON indented for reading; as stored when it does not parse.
fn pretty(json: &str) -> String {
    serde_json::from_str::<serde_json::Value>(json)
        .ok()
        .and_then(|v| serde_json::to_string_pretty(&v).ok())
        .unwrap_or_else(|| json.to_owned())
}
