//! The capture screen: one marker at a time, the live TCP, one big Capture button, the
//! distance check right after each capture and, from three captures on, the predicted
//! position of the next marker.

use askama::Template;
use axum::extract::{Path, Query, State};
use axum::response::{Html, IntoResponse, Redirect, Response};
use serde::Deserialize;

use super::super::drawing::{Drawing, MarkerLook};
use super::super::pages::{Chrome, StepMark, duration, mm, step_marks, typed_number};
use super::advice_note::AdviceNote;
use super::{ActionForm, MarkerForm, at_step, chrome, edit_by, refused_change, sentence};
use crate::gateway::{AppState, WebError, WebResult};
use crate::gateway::{CsrfForm, CurrentUser, HasCsrf};
use crate::session::{
    Action, FarCapture, LiveForecast, SessionError, SessionState, SessionStatus, Step, Touch,
};

/// One row of the marker list.
struct MarkerRow {
    name: String,
    user: String,
    robot: Option<String>,
    /// Where the robot should find the marker, while it has no capture.
    predicted: Option<String>,
    /// How many touches the fit uses (the robot position is their mean).
    touches: usize,
    current: bool,
}

/// The failed distance check, in words.
struct WrongMarkerNote {
    pairs: Vec<String>,
    redo: Vec<String>,
    /// The one capture that does not fit the others, when the captures tell which.
    suspect: Option<String>,
}

#[derive(Template)]
#[template(path = "capture.html")]
struct CapturePage {
    chrome: Chrome,
    steps: Vec<StepMark>,
    session_id: i64,
    robot: String,
    frame_name: String,
    drawing: Drawing,
    rows: Vec<MarkerRow>,
    /// The marker to capture now; `None` when every marker is captured.
    current: Option<CurrentMarker>,
    captured: usize,
    total: usize,
    wrong: Option<WrongMarkerNote>,
    /// From the fourth capture: what the captures so far say the calibration will give.
    expected: Option<ExpectedNow>,
    /// From the fourth touch: compute now, or the touch that helps most.
    advice: Option<AdviceNote>,
    can_move: bool,
    simulated: bool,
    error: Option<String>,
    /// The verification run that drives the robot, in words, while there is one.
    busy: Option<(i64, String)>,
    /// Offer "Capture anyway" with the refusal (a capture far from its prediction).
    confirm_far: bool,
    /// The refused capture was a touch again (kept by "Capture anyway").
    confirm_again: bool,
    approach_mm: String,
    revision: i64,
    /// What was typed into the manual entry, kept when it was refused (the entry stays open).
    typed: [String; 3],
    manual_open: bool,
}

/// The live forecast in words: RP_all (mm) and ratio once every marker is in, and the σ of a
/// capture's height (mm) the captures show, pooled with the one assumed.
struct ExpectedNow {
    captures: usize,
    rp_all: String,
    ratio: String,
    sigma: String,
    assumed_sigma: String,
    /// The station's target (mm), the worst expected RP over the table (mm), and whether
    /// the one is within the other.
    target: Option<(String, String, bool)>,
}

impl ExpectedNow {
    fn new(f: &LiveForecast, target_mm: Option<f64>) -> Self {
        Self {
            captures: f.captures,
            rp_all: mm(f.rp_all_mm),
            ratio: format!("{:.2}", f.ratio_to_reference),
            sigma: format!("{:.3}", f.noise.sigma_mm),
            assumed_sigma: format!("{:.3}", f.noise.assumed_sigma_mm),
            target: target_mm.map(|t| (mm(t), mm(f.worst_rp_mm), f.worst_rp_mm <= t)),
        }
    }
}

struct CurrentMarker {
    name: String,
    user: String,
    recapture: bool,
    /// Its touches so far.
    touches: usize,
    /// Predicted robot position, mm, as text and as numbers for the live distance in JS, and
    /// what predicts it.
    predicted: Option<(String, [f64; 3], String)>,
}

#[derive(Deserialize)]
pub struct MarkerQuery {
    marker: Option<String>,
    /// The revision of a refused stale screen (see [`super::ChangedQuery`]).
    changed: Option<i64>,
}

/// Why the screen is shown again after an action, and what the operator had typed.
#[derive(Default)]
struct Refusal {
    reason: Option<String>,
    typed: [String; 3],
    /// The capture was far from its prediction: offer to store it anyway.
    far: bool,
    /// The refused capture was a touch again.
    again: bool,
}

async fn build(
    chrome: Chrome,
    state: &AppState,
    s: &SessionState,
    chosen: Option<&str>,
    refusal: Refusal,
) -> WebResult<CapturePage> {
    let session = &s.session;
    let current_name = match chosen {
        Some(name) => Some(s.marker(name)?.name.clone()),
        None => s.next_marker().map(|m| m.name.clone()),
    };
    let suspects: Vec<String> = s
        .analysis
        .wrong
        .as_ref()
        .map(|w| match &w.suspect {
            Some(one) => vec![one.clone()],
            None => w
                .failing
                .iter()
                .flat_map(|p| [p.a.clone(), p.b.clone()])
                .collect(),
        })
        .unwrap_or_default();
    let drawing = Drawing::new(
        &session.markers,
        |m| {
            if Some(&m.name) == current_name.as_ref() {
                MarkerLook::Current
            } else if suspects.contains(&m.name) {
                MarkerLook::Suspect
            } else if s.capture_of(&m.name).is_some() {
                MarkerLook::Captured
            } else {
                MarkerLook::Todo
            }
        },
        |_| None,
    );
    let rows = session
        .markers
        .iter()
        .map(|m| MarkerRow {
            name: m.name.clone(),
            user: format!("{}, {}, {}", mm(m.x), mm(m.y), mm(m.z)),
            robot: s.capture_of(&m.name).map(|c| {
                let [x, y, z] = c.robot_mm;
                format!("{}, {}, {}", mm(x), mm(y), mm(z))
            }),
            predicted: s.analysis.prediction(&m.name).map(|p| {
                let r = p.robot_mm;
                format!("{}, {}, {}", mm(r.x), mm(r.y), mm(r.z))
            }),
            touches: s.touch_count(&m.name),
            current: Some(&m.name) == current_name.as_ref(),
        })
        .collect();
    let current = current_name
        .as_deref()
        .map(|name| -> WebResult<CurrentMarker> {
            let marker = s.marker(name)?;
            let predicted = s.analysis.prediction(name).map(|p| {
                let r = p.robot_mm;
                (
                    format!("X {} · Y {} · Z {} mm", mm(r.x), mm(r.y), mm(r.z)),
                    [r.x, r.y, r.z],
                    p.by.to_string(),
                )
            });
            Ok(CurrentMarker {
                name: name.to_owned(),
                user: format!("X {} · Y {} mm", mm(marker.x), mm(marker.y)),
                recapture: s.capture_of(name).is_some(),
                touches: s.touch_count(name),
                predicted,
            })
        })
        .transpose()?;
    let wrong = s.analysis.wrong.as_ref().map(|w| WrongMarkerNote {
        pairs: w
            .failing
            .iter()
            .map(|p| {
                format!(
                    "{}–{}: {} mm on the table, {} mm at the robot ({} mm off)",
                    p.a,
                    p.b,
                    mm(p.user_mm),
                    mm(p.robot_mm),
                    mm(p.error_mm)
                )
            })
            .collect(),
        redo: suspects.clone(),
        suspect: w.suspect.clone(),
    });
    let robot = state.sessions().robot(&session.robot)?;
    let capabilities = robot.backend.capabilities();
    let busy = busy_note(state, &session.robot).await?;
    let expected = match &s.expected {
        Some(f) => {
            let target = state.sessions().station_target(&session.station).await?;
            Some(ExpectedNow::new(f, target.and_then(|t| t.accuracy_mm)))
        }
        None => None,
    };
    Ok(CapturePage {
        busy,
        chrome,
        steps: step_marks(Step::Capture),
        session_id: session.id,
        robot: session.robot.clone(),
        frame_name: session.frame_name.clone(),
        drawing,
        rows,
        current,
        captured: s.captures.len(),
        total: session.markers.len(),
        wrong,
        expected,
        advice: s.advice.as_ref().map(AdviceNote::new),
        can_move: capabilities.can_move,
        simulated: capabilities.simulated && robot.backend.sim().is_some(),
        error: refusal.reason,
        confirm_far: refusal.far,
        confirm_again: refusal.again,
        approach_mm: mm(robot.settings.approach_height_mm),
        revision: session.revision,
        manual_open: refusal.typed.iter().any(|t| !t.trim().is_empty()),
        typed: refusal.typed,
    })
}

/// "Robot sim-1 is busy with verification run #4, started by anna at 10:02 UTC, about 3:20
/// left": what the operator reads instead of a bare "Moving".
async fn busy_note(state: &AppState, robot: &str) -> WebResult<Option<(i64, String)>> {
    let Some(run) = state.store.live_verification_run_of_robot(robot).await? else {
        return Ok(None);
    };
    let by = state
        .store
        .user_by_id(run.created_by)
        .await?
        .map_or_else(|| format!("user {}", run.created_by), |u| u.name);
    let left = state
        .verifier
        .live(run.id)
        .and_then(|live| live.borrow().progress.as_ref()?.time_left_s)
        .map(|s| format!(", about {} left", duration(s)))
        .unwrap_or_default();
    Ok(Some((
        run.id,
        format!(
            "Robot {robot} is busy with verification run #{}, started by {by} at {}{left}: \
             wait until it ends before you capture.",
            run.id,
            run.created_at.time()
        ),
    )))
}

pub async fn page(
    State(state): State<AppState>,
    user: CurrentUser,
    Path(id): Path<i64>,
    Query(query): Query<MarkerQuery>,
) -> WebResult<Response> {
    if let Err(redirect) = at_step(&state, id, Step::Capture).await? {
        return Ok(redirect.into_response());
    }
    let s = state.sessions().state(id).await?;
    if s.session.method.landmark().is_some() {
        let marker = query.marker.as_deref();
        return Ok(super::landmarks::screen(id, marker).into_response());
    }
    let chrome = chrome(&state, &user, id, query.changed).await?;
    let page = build(
        chrome,
        &state,
        &s,
        query.marker.as_deref(),
        Refusal::default(),
    )
    .await?;
    Ok(Html(page.render()?).into_response())
}

/// Renders the capture screen with the reason an action was refused, and the error's status:
/// the operator stays where they are and reads what to do.
pub(super) async fn refused(
    state: &AppState,
    user: &CurrentUser,
    id: i64,
    marker: Option<&str>,
    error: WebError,
    typed: [String; 3],
    (far, again): (bool, bool),
) -> WebResult<Response> {
    let s = state.sessions().state(id).await?;
    if s.session.status != crate::session::SessionStatus::Open || s.session.step != Step::Capture {
        // The session moved on: this screen is not the one to show the reason on.
        return Err(error);
    }
    let known = marker.filter(|m| s.marker(m).is_ok());
    let refusal = Refusal {
        reason: Some(sentence(&error.reason())),
        typed,
        far,
        again,
    };
    let page = build(Chrome::from(user), state, &s, known, refusal).await?;
    Ok((error.status(), Html(page.render()?)).into_response())
}

/// Refuses a stale screen's change (to the current screen), or shows the reason on this one.
pub(super) async fn refused_session(
    state: &AppState,
    user: &CurrentUser,
    id: i64,
    (seen, marker): (Option<i64>, Option<&str>),
    error: SessionError,
    (typed, touch): ([String; 3], Touch),
) -> WebResult<Response> {
    let far = matches!(error, SessionError::FarFromPrediction { .. });
    let again = touch == Touch::Again;
    match refused_change(state, id, seen, error).await {
        Err(error) => refused(state, user, id, marker, error, typed, (far, again)).await,
        redirect => redirect,
    }
}

/// Done: back to the screen, on the next marker (or the one given).
pub(super) fn back_to(id: i64, marker: Option<&str>) -> Redirect {
    match marker {
        Some(m) => Redirect::to(&format!("/wizard/{id}/capture?marker={}", urlencode(m))),
        None => Redirect::to(&format!("/wizard/{id}/capture")),
    }
}

/// Marker names are user-defined; keep only what is safe in a query string.
pub(super) fn urlencode(text: &str) -> String {
    text.bytes()
        .map(|b| match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'_' | b'.' => (b as char).to_string(),
            other => format!("%{other:02X}"),
        })
        .collect()
}

#[derive(Deserialize)]
pub struct CaptureForm {
    csrf: String,
    marker: String,
    revision: Option<i64>,
    /// Present when the operator confirmed a capture far from the marker's prediction.
    #[serde(default)]
    confirm_far: Option<String>,
    /// `again`: one more touch of the marker; otherwise the capture replaces its touches.
    #[serde(default)]
    touch: Option<String>,
    /// A position measured elsewhere, mm (all three, or none for a capture from the robot).
    #[serde(default)]
    x: String,
    #[serde(default)]
    y: String,
    #[serde(default)]
    z: String,
}

impl HasCsrf for CaptureForm {
    fn csrf(&self) -> &str {
        &self.csrf
    }
}

impl CaptureForm {
    fn manual(&self) -> Result<Option<[f64; 3]>, WebError> {
        let fields = [&self.x, &self.y, &self.z];
        if fields.iter().all(|f| f.trim().is_empty()) {
            return Ok(None);
        }
        let mut values = [0.0; 3];
        for ((value, text), axis) in values.iter_mut().zip(fields).zip(["X", "Y", "Z"]) {
            *value = parse_mm(axis, text)?;
        }
        Ok(Some(values))
    }

    fn far(&self) -> FarCapture {
        match self.confirm_far {
            Some(_) => FarCapture::Confirmed,
            None => FarCapture::Ask,
        }
    }

    fn touch(&self) -> Touch {
        match self.touch.as_deref() {
            Some("again") => Touch::Again,
            _ => Touch::Replace,
        }
    }

    fn typed(&self) -> [String; 3] {
        [self.x.clone(), self.y.clone(), self.z.clone()]
    }
}

/// A typed coordinate, mm, read as every typed number is ([`typed_number`]: a decimal comma
/// is a decimal point, as tablets in a European locale type "499,4").
pub(super) fn parse_mm(axis: &str, text: &str) -> Result<f64, WebError> {
    let refuse = |why: &str| {
        WebError::bad_request(format!(
            "{axis} = {:?} is not a number of mm{why}: type it like 499.4 (or 499,4)",
            text.trim()
        ))
    };
    match typed_number(text) {
        Ok(Some(mm)) => Ok(mm),
        Ok(None) => Err(refuse(
            ": it is empty, and all three coordinates are needed",
        )),
        Err(_) => Err(refuse("")),
    }
}

pub async fn capture(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    CsrfForm { user, form, .. }: CsrfForm<CaptureForm>,
) -> WebResult<Response> {
    let sessions = state.sessions();
    let edit = edit_by(&user, form.revision);
    let marker = (form.marker.as_str(), form.touch());
    let outcome = match form.manual() {
        Err(e) => {
            return refused(
                &state,
                &user,
                id,
                Some(&form.marker),
                e,
                form.typed(),
                (false, form.touch() == Touch::Again),
            )
            .await;
        }
        Ok(Some(robot_mm)) => {
            sessions
                .capture_manual(edit, id, marker, robot_mm, form.far())
                .await
        }
        Ok(None) => {
            sessions
                .capture_from_robot(edit, id, marker, form.far())
                .await
        }
    };
    match outcome {
        // A failed distance check keeps the screen on the capture just taken, with the pair named.
        Ok(s) if s.analysis.wrong.is_some() => Ok(back_to(id, Some(&form.marker)).into_response()),
        // After a touch again the screen shows the new advice: compute, or touch more.
        Ok(_) if form.touch() == Touch::Again => Ok(back_to(id, None).into_response()),
        // The last marker: compute at once (one tap less). The result screen recaptures any
        // point, so nothing is lost by not stopping on "every marker is captured". Unless the
        // station's target is not reached yet: then the screen shows which touch to add.
        Ok(s) if s.next_marker().is_none() && !target_missed(&s) => {
            compute(&state, &user, id, Some(s.session.revision)).await
        }
        Ok(_) => approach_next(&state, &user, id).await,
        Err(e) => {
            let marker = Some(form.marker.as_str());
            let typed = (form.typed(), form.touch());
            refused_session(&state, &user, id, (form.revision, marker), e, typed).await
        }
    }
}

/// The advice says the station's target is not reached yet (more touches would reach it).
fn target_missed(s: &SessionState) -> bool {
    s.advice
        .as_ref()
        .is_some_and(|a| a.target_mm.is_some() && a.action != Action::Compute)
}

/// After a capture (or placement) of a re-teach: the robot approaches the next marker by itself,
/// then the capture screen; a stopped approach is shown on it, with what to do.
pub(super) async fn approach_next(
    state: &AppState,
    user: &CurrentUser,
    id: i64,
) -> WebResult<Response> {
    match state.sessions().approach_next(id).await {
        Ok(_) => Ok(back_to(id, None).into_response()),
        Err(e) => {
            refused_session(
                state,
                user,
                id,
                (None, None),
                e,
                (Default::default(), Touch::Replace),
            )
            .await
        }
    }
}

pub async fn guide(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    CsrfForm { user, form, .. }: CsrfForm<MarkerForm>,
) -> WebResult<Response> {
    let moved = state.sessions().guide_to_marker(id, &form.marker).await;
    after_move(&state, &user, id, &form, moved).await
}

pub async fn move_near(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    CsrfForm { user, form, .. }: CsrfForm<MarkerForm>,
) -> WebResult<Response> {
    let moved = state.sessions().move_near_marker(id, &form.marker).await;
    after_move(&state, &user, id, &form, moved).await
}

/// Back to the capture screen after a move to a marker, or the screen that says why not.
async fn after_move(
    state: &AppState,
    user: &CurrentUser,
    id: i64,
    form: &MarkerForm,
    moved: Result<(), SessionError>,
) -> WebResult<Response> {
    match moved {
        Ok(()) => Ok(back_to(id, Some(&form.marker)).into_response()),
        Err(e) => {
            let at = (form.revision, Some(form.marker.as_str()));
            let typed = (Default::default(), Touch::Replace);
            refused_session(state, user, id, at, e, typed).await
        }
    }
}

/// "Compute the frame" on the capture screen. When the frame was computed already (after the
/// last capture, or from another tablet), the result is what the operator asked for.
pub async fn finish(
    State(state): State<AppState>,
    Path(id): Path<i64>,
    CsrfForm { user, form, .. }: CsrfForm<ActionForm>,
) -> WebResult<Response> {
    let session = state.sessions().session(id).await?;
    if session.status == SessionStatus::Open && session.step == Step::Result {
        return Ok(Redirect::to(&format!("/wizard/{id}/result")).into_response());
    }
    compute(&state, &user, id, form.revision).await
}

/// Fits the frame from the captures a screen at revision `seen` showed, then its result.
pub(super) async fn compute(
    state: &AppState,
    user: &CurrentUser,
    id: i64,
    seen: Option<i64>,
) -> WebResult<Response> {
    match state
        .sessions()
        .finish_capture(edit_by(user, seen), id)
        .await
    {
        Ok(()) => Ok(Redirect::to(&format!("/wizard/{id}/result")).into_response()),
        Err(e) => {
            refused_session(
                state,
                user,
                id,
                (seen, None),
                e,
                (Default::default(), Touch::Replace),
            )
            .await
        }
    }
}
