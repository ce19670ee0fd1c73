//! `/frames/{id}`: a frame version's matrix, every vendor format with a copy button, its
//! other versions, and the vendor files to download with the surface correction beside them.

use askama::Template;
use axum::extract::{Path, State};
use axum::http::header;
use axum::response::{Html, IntoResponse, Response};

use super::super::pages::{Chrome, mm};
use super::verdict::VerdictView;
use crate::calib::{Evidence, Formats, Vendor};
use crate::gateway::{AppState, WebError, WebResult};
use crate::gateway::{SignedIn, Supervisor};
use crate::reports::{self, FrameFile, FrameFileKind, ReviewError, SurfaceFileKind};
use crate::store::{FrameCheck, FrameVersion};

struct VendorBlock {
    name: String,
    line: String,
    fields: Vec<(&'static str, String)>,
}

#[derive(Template)]
#[template(path = "frame.html")]
struct FramePage {
    chrome: Chrome,
    id: i64,
    robot: String,
    station: String,
    frame_name: String,
    version: i64,
    accepted: String,
    method: String,
    /// The fit's summary figure, by [`Evidence`] (no RMS for an exact three-point frame).
    summary: String,
    /// The verdict the version was accepted on.
    verdict: VerdictView,
    session_id: Option<i64>,
    matrix: Vec<Vec<String>>,
    vendors: Vec<VendorBlock>,
    downloads: Vec<(&'static str, &'static str)>,
    versions: Vec<(i64, i64, String, bool)>,
    /// The newest completed verification: run id, RP_all (mm), ratio to the reference, date.
    verified: Option<(i64, String, String, String)>,
    /// Why a supervisor accepted this version despite a red verdict.
    red_override_reason: Option<String>,
    /// The checks of every version of this frame, newest first.
    checks: Vec<CheckLine>,
}

/// One check in the frame page's and the history's table.
pub(super) struct CheckLine {
    pub id: i64,
    pub at: String,
    pub by: String,
    /// "frame · robot · station".
    pub frame: String,
    pub frame_id: i64,
    pub version: i64,
    pub marker: String,
    /// dx, dy, dz in the user axes, mm.
    pub axes: String,
    pub deviation: String,
    pub tolerance: String,
    pub passed: bool,
}

impl From<&FrameCheck> for CheckLine {
    fn from(c: &FrameCheck) -> Self {
        let [dx, dy, dz] = c.deviation_user_mm;
        Self {
            id: c.id,
            at: c.checked_at.date_time().to_string(),
            by: c.checked_by_name.clone(),
            frame: format!("{} · {} · {}", c.frame_name, c.robot, c.station),
            frame_id: c.frame_version_id,
            version: c.version,
            marker: c.marker.clone(),
            axes: format!("{dx:+.2}, {dy:+.2}, {dz:+.2}"),
            deviation: mm(c.deviation_mm),
            tolerance: mm(c.tolerance_mm),
            passed: c.passed,
        }
    }
}

async fn frame_version(state: &AppState, id: i64) -> WebResult<FrameVersion> {
    Ok(state
        .store
        .frame_version(id)
        .await?
        .ok_or(ReviewError::FrameNotFound(id))?)
}

pub async fn page(
    State(state): State<AppState>,
    SignedIn { user, .. }: SignedIn<Supervisor>,
    Path(id): Path<i64>,
) -> WebResult<Html<String>> {
    let f = frame_version(&state, id).await?;
    let frame = f.frame()?;
    let formats = Formats::from_frame(&frame);
    let versions = state
        .store
        .frame_versions_of(&f.robot, &f.station, &f.frame_name)
        .await?;
    let checks = state
        .store
        .frame_checks_of(&f.robot, &f.station, &f.frame_name)
        .await?;
    let page = FramePage {
        chrome: Chrome::from(&user),
        checks: checks.iter().map(CheckLine::from).collect(),
        id,
        robot: f.robot.clone(),
        station: f.station.clone(),
        frame_name: f.frame_name.clone(),
        version: f.version,
        accepted: f.accepted_at.date_time().to_string(),
        red_override_reason: f.red_override_reason.clone(),
        verified: state.store.latest_frame_verification(id).await?.map(|v| {
            let ratio = v
                .ratio_to_reference
                .map_or("—".into(), |r| format!("{r:.2}"));
            (
                v.run_id,
                format!("{:.2}", v.rp_all_mm),
                ratio,
                v.computed_at.date_time().to_string(),
            )
        }),
        method: format!("{} · {} points", f.method.name(), f.points),
        summary: Evidence::of(f.method, f.points as usize).summary(f.points, f.rms_mm),
        verdict: VerdictView::of(reports::frame_verdict(&f)?.as_ref(), true),
        session_id: f.session_id,
        matrix: frame
            .rows()
            .iter()
            .map(|row| row.iter().map(|v| format!("{v:.6}")).collect())
            .collect(),
        vendors: Vendor::ALL
            .into_iter()
            .map(|v| VendorBlock {
                name: v.name().to_uppercase(),
                line: formats.vendor_line(v),
                fields: v
                    .fields()
                    .iter()
                    .zip(formats.values(v))
                    .map(|(field, value)| (*field, super::super::pages::vendor_value(field, value)))
                    .collect(),
            })
            .collect(),
        downloads: FrameFileKind::ALL
            .into_iter()
            .map(|k| (k.name(), k.title()))
            .chain(
                SurfaceFileKind::ALL
                    .into_iter()
                    .map(|k| (k.name(), k.title())),
            )
            .collect(),
        versions: versions
            .iter()
            .map(|v| {
                (
                    v.id,
                    v.version,
                    v.accepted_at.date_time().to_string(),
                    v.id == id,
                )
            })
            .collect(),
    };
    Ok(Html(page.render()?))
}

pub async fn download(
    State(state): State<AppState>,
    SignedIn { .. }: SignedIn<Supervisor>,
    Path((id, file)): Path<(i64, String)>,
) -> WebResult<Response> {
    let f = frame_version(&state, id).await?;
    let out = match (
        FrameFileKind::from_name(&file),
        SurfaceFileKind::from_name(&file),
    ) {
        (Some(kind), _) => reports::frame_file(kind, &f)?,
        (None, Some(kind)) => surface_download(&state, kind, &f).await?,
        (None, None) => {
            return Err(WebError::not_found(format!(
                "there is no download {file:?}; use one of {}, {}",
                FrameFileKind::ALL.map(|k| k.name()).join(", "),
                SurfaceFileKind::ALL.map(|k| k.name()).join(", ")
            )));
        }
    };
    Ok((
        [
            (header::CONTENT_TYPE, "text/plain; charset=utf-8".to_owned()),
            (
                header::CONTENT_DISPOSITION,
                format!("attachment; filename=\"{}\"", out.file_name),
            ),
        ],
        out.body,
    )
        .into_response())
}

/// The surface correction file of `frame`: fitted again from its session's captures, or the
/// reason it has none, which the file says.
async fn surface_download(
    state: &AppState,
    kind: SurfaceFileKind,
    frame: &FrameVersion,
) -> WebResult<FrameFile> {
    let surface = state.sessions().surface_or_why(frame.id).await?;
    Ok(reports::surface_file(
        kind,
        frame,
        surface.as_ref().map_err(String::as_str),
    ))
}
