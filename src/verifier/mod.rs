//! Verification runs as the server runs them, for the web pages and the REST API alike: start
//! a reference run for a robot or a verification of an accepted frame version, drive it in a
//! background task with every sample committed as it is taken, pause / resume / cancel it,
//! resume or discard one that a cancel or a restart stopped, write its result once, and the
//! hold-out check. The procedure and the figures are [`crate::iso9283`]'s; this module only
//! connects them to the store, the fleet and the tasks. No HTTP here.

mod error;
mod report;

use std::collections::HashMap;
use std::sync::atomic::{AtomicI64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use async_trait::async_trait;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use tokio::sync::watch;

pub use error::VerificationError;
pub use report::{Reference, RunReport, RunVerdict, RunView};

use crate::calib::Limits;
use crate::calib::landmark::PlacedLandmark;
use crate::fleet::{Fleet, FleetRobot};
use crate::iso9283::{
    self, Marker, Measurement, Offer, PROBE_STANDOFF_MM, Pose, Progress, RunControl, RunKind,
    RunResult, RunSpec, RunStatus, Sample, SampleSink, SinkError, Target,
};
use crate::robot::{BurstSpec, RobotBackend};
use crate::session;
use crate::store::{
    FrameVersion, NewHoldout, NewVerificationRun, RunState, Store, StoreError, VerificationRun,
};

/// How a frame version is verified.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// The frame as accepted: M · u commanded every cycle.
    FrameFixed,
    /// The study's procedure: the markers re-captured and the frame re-fitted every cycle.
    Reteach,
}

/// What a page shows of a run while its task lives, sent on a `watch` channel.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Live {
    /// Before the pose about to be measured; `None` until the first one.
    pub progress: Option<Progress>,
    /// The task has ended (completed, cancelled or stopped by an error).
    pub finished: bool,
    /// Why the run stopped, when an error stopped it.
    pub error: Option<String>,
}

/// A run whose task is alive.
struct LiveRun {
    robot: String,
    control: watch::Sender<RunControl>,
    live: watch::Receiver<Live>,
    /// Held while a status event is written: an operator's pause or resume and the task's
    /// final event never cross, so the newest event is always the true status.
    events: Arc<tokio::sync::Mutex<()>>,
    /// Who cancelled, for the task's `cancelled` event; 0 while nobody has.
    cancelled_by: Arc<AtomicI64>,
}

/// The server's runs: the store, the robots, and the registry of tasks by run id. Cheap to
/// clone; every clone shares the registry.
#[derive(Clone)]
pub struct Verifier {
    store: Store,
    fleet: Arc<Fleet>,
    runs: Arc<Mutex<HashMap<i64, LiveRun>>>,
    /// Why a run's task last stopped on an error, until it is resumed; only the log keeps it
    /// past a restart.
    errors: Arc<Mutex<HashMap<i64, String>>>,
}

/// A hold-out check's outcome.
#[derive(Clone, Debug, Serialize)]
pub struct HoldoutOutcome {
    pub id: i64,
    pub marker: String,
    /// |M · u − captured|, mm.
    pub error_mm: f64,
}

/// More cycles than this would keep a robot busy for a shift.
pub const MAX_CYCLES: usize = 1000;

type Result<T> = std::result::Result<T, VerificationError>;

impl Verifier {
    pub fn new(store: Store, fleet: Arc<Fleet>) -> Self {
        Self {
            store,
            fleet,
            runs: Arc::default(),
            errors: Arc::default(),
        }
    }

    /// At server start: no task survived the last process, so every run left `running` or
    /// `paused` is marked `interrupted`; each can then be resumed or discarded.
    pub async fn mark_interrupted(&self) -> std::result::Result<usize, StoreError> {
        let stale = self.store.unfinished_verification_runs().await?;
        for run in &stale {
            self.store
                .append_verification_event(run.id, RunState::Interrupted, None)
                .await?;
            tracing::warn!(run = run.id, "verification run interrupted by a restart");
        }
        Ok(stale.len())
    }

    pub fn robot(&self, name: &str) -> Result<&FleetRobot> {
        self.fleet
            .get(name)
            .ok_or_else(|| VerificationError::UnknownRobot(name.into()))
    }

    /// What `robot` can run, for the screens.
    pub fn offer(&self, robot: &str) -> Result<Offer> {
        Ok(iso9283::offer(self.robot(robot)?.backend.as_ref()))
    }

    /// The repeatability every verdict of `robot` compares with: its newest reference run, or
    /// the configured value while there is none.
    pub async fn reference(&self, robot: &str) -> Result<Reference> {
        let configured_mm = self.robot(robot)?.settings.reference_rp_mm;
        Ok(match self.store.latest_reference_run(robot).await? {
            Some((run, result)) => Reference::Measured {
                run_id: run.id,
                rp_all_mm: result.rp_all_mm,
                measured_at: result.computed_at,
            },
            None => Reference::Configured {
                rp_all_mm: configured_mm,
            },
        })
    }

    /// Starts a reference run of `robot`: the robot coordinates at the probe standoff above
    /// the markers of its newest accepted frame, computed once and then commanded straight
    /// every cycle, so no frame enters the measurement.
    pub async fn start_reference(&self, user_id: i64, robot: &str, cycles: usize) -> Result<i64> {
        let backend = self.robot(robot)?.backend.clone();
        let frame_version = self
            .newest_frame(robot)
            .await?
            .ok_or_else(|| VerificationError::NoFrame(robot.into()))?;
        let frame = frame_version.frame()?;
        let markers = self.markers_of(&frame_version).await?;
        restore_sim_markers(backend.as_ref(), &markers);
        let poses = markers
            .iter()
            .map(|m| Pose {
                name: m.name.clone(),
                target: Target::RobotMm(
                    frame.to_robot(&(m.user + Vector3::new(0.0, 0.0, PROBE_STANDOFF_MM))),
                ),
            })
            .collect();
        let spec = RunSpec {
            kind: RunKind::Reference,
            poses,
            cycles,
            measurement: measurement_for(backend.as_ref()),
        };
        self.start(user_id, robot, None, None, spec, backend).await
    }

    /// Starts a verification of an accepted frame version over its session's markers.
    pub async fn start_frame(
        &self,
        user_id: i64,
        frame_version_id: i64,
        mode: Mode,
        cycles: usize,
    ) -> Result<i64> {
        let frame_version = self.frame_version(frame_version_id).await?;
        let backend = self.robot(&frame_version.robot)?.backend.clone();
        let markers = self.markers_of(&frame_version).await?;
        restore_sim_markers(backend.as_ref(), &markers);
        let kind = match mode {
            Mode::FrameFixed => RunKind::FrameFixed {
                frame: frame_version.frame()?,
            },
            // A landmark frame is re-taught the way it was taught: by the camera.
            Mode::Reteach => match frame_version.method.landmark() {
                Some(method) => RunKind::LandmarksPerCycle {
                    method,
                    landmarks: markers
                        .iter()
                        .map(|m| PlacedLandmark::along_x(&m.name, m.user))
                        .collect(),
                    limits: Limits::default(),
                },
                None => RunKind::ReteachPerCycle {
                    method: frame_version.method,
                    markers: markers.clone(),
                    limits: Limits::default(),
                },
            },
        };
        let spec = RunSpec {
            kind,
            poses: markers
                .iter()
                .map(|m| Pose {
                    name: m.name.clone(),
                    target: Target::UserMm(m.user),
                })
                .collect(),
            cycles,
            measurement: measurement_for(backend.as_ref()),
        };
        let robot = frame_version.robot.clone();
        self.start(
            user_id,
            &robot,
            Some(frame_version.id),
            frame_version.session_id,
            spec,
            backend,
        )
        .await
    }

    /// Checks that the robot can do it before anything is stored, then stores and spawns.
    async fn start(
        &self,
        user_id: i64,
        robot: &str,
        frame_version_id: Option<i64>,
        session_id: Option<i64>,
        spec: RunSpec,
        backend: Arc<dyn RobotBackend>,
    ) -> Result<i64> {
        if spec.cycles > MAX_CYCLES {
            return Err(VerificationError::BadInput(format!(
                "{} cycles requested; at most {MAX_CYCLES} (ISO 9283 uses 30)",
                spec.cycles
            )));
        }
        iso9283::check(backend.as_ref(), &spec)?;
        // The checks and the start are one step: held until the run is stored.
        let _claim = self.fleet.claim(robot).await;
        self.check_idle(robot)?;
        session::check_robot_free(&self.store, robot).await?;
        let id = self
            .store
            .create_verification_run(NewVerificationRun {
                robot,
                frame_version_id,
                session_id,
                spec: &spec,
                created_by: user_id,
            })
            .await?;
        tracing::info!(
            run = id,
            robot,
            cycles = spec.cycles,
            "verification run started"
        );
        self.spawn(id, robot, spec, Vec::new(), backend);
        Ok(id)
    }

    /// Refuses a second run on a robot that a live run drives.
    fn check_idle(&self, robot: &str) -> Result<()> {
        let busy = self.runs.lock().ok().and_then(|runs| {
            runs.iter()
                .find(|(_, run)| run.robot == robot)
                .map(|(id, _)| *id)
        });
        match busy {
            Some(run) => Err(VerificationError::RobotBusy {
                robot: robot.to_owned(),
                run,
            }),
            None => Ok(()),
        }
    }

    /// The run's task: drives the robot, commits each sample, and at the end writes its final
    /// event: the result (completed), `cancelled` (an operator's cancel) or `interrupted` (an
    /// error, or the server going away). Returns the run's event lock, held, so the caller
    /// writes its own event before the task can write the final one; `None` when the run has
    /// a task already.
    fn spawn(
        &self,
        id: i64,
        robot: &str,
        spec: RunSpec,
        taken: Vec<Sample>,
        backend: Arc<dyn RobotBackend>,
    ) -> Option<tokio::sync::OwnedMutexGuard<()>> {
        let (control, control_rx) = watch::channel(RunControl::Run);
        let (live_tx, live_rx) = watch::channel(Live::default());
        let events = Arc::new(tokio::sync::Mutex::new(()));
        let guard = events.clone().try_lock_owned().ok()?;
        if let Ok(mut errors) = self.errors.lock() {
            errors.remove(&id);
        }
        let cancelled_by = Arc::new(AtomicI64::new(0));
        {
            let mut runs = self.runs.lock().ok()?;
            if runs.contains_key(&id) {
                return None;
            }
            runs.insert(
                id,
                LiveRun {
                    robot: robot.to_owned(),
                    control,
                    live: live_rx,
                    events: events.clone(),
                    cancelled_by: cancelled_by.clone(),
                },
            );
        }
        let verifier = self.clone();
        let robot = robot.to_owned();
        tokio::spawn(async move {
            let sink = StoreSink {
                store: verifier.store.clone(),
                run_id: id,
                next_seq: AtomicUsize::new(taken.len()),
                live: live_tx,
            };
            let outcome = iso9283::run(backend.as_ref(), &spec, taken, &sink, control_rx).await;
            let _events = events.lock().await;
            let cancelled_by = Some(cancelled_by.load(Ordering::SeqCst)).filter(|u| *u != 0);
            let error = match outcome {
                Ok(o) if o.status == RunStatus::Completed => verifier
                    .complete(id, &robot, &spec, &o.samples)
                    .await
                    .err()
                    .map(|e| e.to_string()),
                Ok(_) => {
                    // No cancel by anyone: the controller went away with the server.
                    let state = match cancelled_by {
                        Some(_) => RunState::Cancelled,
                        None => RunState::Interrupted,
                    };
                    verifier.final_event(id, state, cancelled_by).await;
                    None
                }
                Err(e) => {
                    verifier.final_event(id, RunState::Interrupted, None).await;
                    Some(e.to_string())
                }
            };
            if let Some(e) = &error {
                tracing::error!(run = id, error = %e, "verification run stopped");
                if let Ok(mut errors) = verifier.errors.lock() {
                    errors.insert(id, e.clone());
                }
            }
            // Out of the registry before `finished` is seen, so a resume after a cancel
            // never finds the old task.
            if let Ok(mut runs) = verifier.runs.lock() {
                runs.remove(&id);
            }
            sink.live.send_modify(|live| {
                live.finished = true;
                live.error = error;
            });
        });
        Some(guard)
    }

    /// The task's last event; the task has no one to report a failure to but the log.
    async fn final_event(&self, id: i64, state: RunState, by_user: Option<i64>) {
        if let Err(e) = self
            .store
            .append_verification_event(id, state, by_user)
            .await
        {
            tracing::error!(run = id, error = %e, "cannot record how the run ended");
        }
    }

    /// Writes the result of a completed run, with the ratio to the robot's reference.
    async fn complete(
        &self,
        id: i64,
        robot: &str,
        spec: &RunSpec,
        samples: &[Sample],
    ) -> Result<()> {
        let reference = match spec.kind {
            RunKind::Reference => None,
            _ => Some(self.reference(robot).await?),
        };
        let result =
            RunResult::compute(spec, samples, reference.as_ref().map(Reference::rp_all_mm))?;
        let json = serde_json::to_string(&StoredJson {
            result: &result,
            reference: reference.as_ref(),
        })
        .map_err(|e| StoreError::Corrupt(e.to_string()))?;
        self.store
            .write_verification_result(
                id,
                result.rp_all_mm,
                result.reference_rp_all_mm,
                result.ratio_to_reference,
                &json,
            )
            .await?;
        tracing::info!(
            run = id,
            rp_all_mm = result.rp_all_mm,
            "verification run completed"
        );
        Ok(())
    }

    pub async fn run(&self, id: i64) -> Result<VerificationRun> {
        self.store
            .verification_run(id)
            .await?
            .ok_or(VerificationError::NotFound(id))
    }

    /// The live state of a run whose task is alive; `None` otherwise.
    pub fn live(&self, id: i64) -> Option<watch::Receiver<Live>> {
        self.runs
            .lock()
            .ok()
            .and_then(|runs| runs.get(&id).map(|r| r.live.clone()))
    }

    /// The run's event lock and cancel cell, while its task lives.
    fn task(&self, id: i64) -> Option<(Arc<tokio::sync::Mutex<()>>, Arc<AtomicI64>)> {
        self.runs.lock().ok().and_then(|runs| {
            runs.get(&id)
                .map(|r| (r.events.clone(), r.cancelled_by.clone()))
        })
    }

    /// Why the run's task last stopped on an error, if it did (and was not resumed since).
    pub fn last_error(&self, id: i64) -> Option<String> {
        self.errors
            .lock()
            .ok()
            .and_then(|errors| errors.get(&id).cloned())
    }

    /// Pauses a running run after the pose under way.
    pub async fn pause(&self, user_id: i64, id: i64) -> Result<()> {
        let Some((events, _)) = self.task(id) else {
            return Err(self.wrong_state(id, "paused").await?);
        };
        let _events = events.lock().await;
        let run = self.run(id).await?;
        if run.state != RunState::Running || !self.send(id, RunControl::Pause) {
            return Err(wrong_state(&run, "paused"));
        }
        self.store
            .append_verification_event(id, RunState::Paused, Some(user_id))
            .await?;
        Ok(())
    }

    /// Resumes a paused run, or continues a cancelled or interrupted one from its samples.
    pub async fn resume(&self, user_id: i64, id: i64) -> Result<()> {
        if let Some((events, _)) = self.task(id) {
            let _events = events.lock().await;
            let run = self.run(id).await?;
            if run.state != RunState::Paused || !self.send(id, RunControl::Run) {
                return Err(wrong_state(&run, "resumed"));
            }
            self.store
                .append_verification_event(id, RunState::Running, Some(user_id))
                .await?;
            return Ok(());
        }
        let run = self.run(id).await?;
        if !matches!(run.state, RunState::Cancelled | RunState::Interrupted) {
            return Err(wrong_state(&run, "resumed"));
        }
        let backend = self.robot(&run.robot)?.backend.clone();
        if backend.sim().is_some() {
            // A run resumed after a restart: the simulated table lost its markers with it.
            // Best effort: without them the run still resumes, and says what the probe reads.
            let frame_version = match run.frame_version_id {
                Some(id) => self.frame_version(id).await.ok(),
                None => self.newest_frame(&run.robot).await.ok().flatten(),
            };
            if let Some(frame_version) = frame_version
                && let Ok(markers) = self.markers_of(&frame_version).await
            {
                restore_sim_markers(backend.as_ref(), &markers);
            }
        }
        let _claim = self.fleet.claim(&run.robot).await;
        self.check_idle(&run.robot)?;
        session::check_robot_free(&self.store, &run.robot).await?;
        let taken = self.store.verification_samples(id).await?;
        iso9283::check(backend.as_ref(), &run.spec)?;
        run.spec.check_taken(&taken)?;
        let _events = self
            .spawn(id, &run.robot, run.spec.clone(), taken, backend)
            .ok_or_else(|| wrong_state(&run, "resumed twice"))?;
        self.store
            .append_verification_event(id, RunState::Running, Some(user_id))
            .await?;
        Ok(())
    }

    /// Cancels a running or paused run after the pose under way, keeping every sample; waits
    /// for the task to stop, so the status never claims a stop the robot has not made.
    pub async fn cancel(&self, user_id: i64, id: i64) -> Result<()> {
        let Some((events, cancelled_by)) = self.task(id) else {
            return Err(self.wrong_state(id, "cancelled").await?);
        };
        let mut live = {
            let _events = events.lock().await;
            let run = self.run(id).await?;
            let live = self.live(id);
            cancelled_by.store(user_id, Ordering::SeqCst);
            match live {
                Some(live) if self.send(id, RunControl::Cancel) => live,
                _ => return Err(wrong_state(&run, "cancelled")),
            }
        };
        while !live.borrow_and_update().finished {
            if live.changed().await.is_err() {
                break;
            }
        }
        Ok(())
    }

    /// Discards a cancelled or interrupted run; its samples stay stored.
    pub async fn discard(&self, user_id: i64, id: i64) -> Result<()> {
        let run = self.run(id).await?;
        if !matches!(run.state, RunState::Cancelled | RunState::Interrupted) {
            return Err(wrong_state(&run, "discarded"));
        }
        self.store
            .append_verification_event(id, RunState::Discarded, Some(user_id))
            .await?;
        Ok(())
    }

    fn send(&self, id: i64, control: RunControl) -> bool {
        self.runs
            .lock()
            .ok()
            .and_then(|runs| runs.get(&id).map(|r| r.control.send(control).is_ok()))
            .unwrap_or(false)
    }

    /// A run with its samples and, once completed, its figures and the reference's.
    pub async fn report(&self, id: i64) -> Result<RunReport> {
        let run = self.run(id).await?;
        report::build(&self.store, run).await
    }

    /// The run as its page and the API show it, the live progress and last error included.
    pub async fn view(&self, id: i64) -> Result<RunView> {
        let report = self.report(id).await?;
        let live = self.live(id).map(|rx| rx.borrow().clone());
        let error = live
            .as_ref()
            .and_then(|l| l.error.clone())
            .or_else(|| self.last_error(id));
        Ok(RunView {
            report,
            live,
            error,
        })
    }

    /// The hold-out check: guide the tip onto an extra marker (the simulator does it itself
    /// when asked to), capture it, and measure |M · u − captured|.
    pub async fn holdout(
        &self,
        user_id: i64,
        frame_version_id: i64,
        marker: &str,
        user_mm: Vector3<f64>,
        guide: bool,
    ) -> Result<HoldoutOutcome> {
        let marker = marker.trim();
        if marker.is_empty() || marker.len() > 40 {
            return Err(VerificationError::BadInput(
                "name the extra marker (1 to 40 characters), as written on the table".into(),
            ));
        }
        if user_mm.iter().any(|v| !v.is_finite()) {
            return Err(VerificationError::BadInput(
                "every user coordinate must be a number of mm".into(),
            ));
        }
        let frame_version = self.frame_version(frame_version_id).await?;
        let used = self.markers_of(&frame_version).await?;
        if let Some(m) = used.iter().find(|m| m.name == marker || m.user == user_mm) {
            return Err(VerificationError::BadInput(format!(
                "{} was used in the fit; a hold-out check needs a marker the fit has not seen",
                m.name
            )));
        }
        let frame = frame_version.frame()?;
        let backend = self.robot(&frame_version.robot)?.backend.clone();
        if guide {
            let sim = backend
                .sim()
                .ok_or_else(|| VerificationError::NotSimulated(frame_version.robot.clone()))?;
            sim.guide_to_marker(user_mm).await?;
        }
        let captured = backend.capture(BurstSpec::default()).await?.position_mm;
        let error_mm = (frame.to_robot(&user_mm) - captured).norm();
        let id = self
            .store
            .insert_holdout_check(NewHoldout {
                frame_version_id,
                session_id: frame_version.session_id,
                marker,
                user_mm: [user_mm.x, user_mm.y, user_mm.z],
                robot_mm: [captured.x, captured.y, captured.z],
                error_mm,
                checked_by: user_id,
            })
            .await?;
        Ok(HoldoutOutcome {
            id,
            marker: marker.into(),
            error_mm,
        })
    }

    /// The frame whose markers a reference run of `robot` goes to; `None` before the first
    /// accepted frame.
    pub async fn newest_frame(&self, robot: &str) -> Result<Option<FrameVersion>> {
        Ok(self.store.newest_frame_of_robot(robot).await?)
    }

    pub async fn frame_version(&self, id: i64) -> Result<FrameVersion> {
        self.store
            .frame_version(id)
            .await?
            .ok_or(VerificationError::NoSuchFrame(id))
    }

    /// The markers of the session that produced a frame version (its layout, snapshotted).
    pub async fn markers_of(&self, frame_version: &FrameVersion) -> Result<Vec<Marker>> {
        let session_id = frame_version
            .session_id
            .ok_or(VerificationError::NoLayout(frame_version.id))?;
        let session = self
            .store
            .calib_session(session_id)
            .await?
            .ok_or(VerificationError::NoLayout(frame_version.id))?;
        Ok(session
            .markers
            .iter()
            .map(|m| Marker {
                name: m.name.clone(),
                user: m.user_mm(),
            })
            .collect())
    }
}

/// The stored `result_json`: the figures and the reference they were compared with.
#[derive(Serialize)]
struct StoredJson<'a> {
    #[serde(flatten)]
    result: &'a RunResult,
    reference: Option<&'a Reference>,
}

/// The probe where there is one (the study's measurement), else the external sensor; `check`
/// refuses a robot with neither, with its reason.
fn measurement_for(robot: &dyn RobotBackend) -> Measurement {
    let offer = iso9283::offer(robot);
    offer
        .measurements
        .first()
        .copied()
        .unwrap_or(Measurement::Probe1d)
}

/// On the simulator, puts the frame's markers back on the table before a run: after a
/// restart the simulated world has none, and the probe would read the bare table.
fn restore_sim_markers(backend: &dyn RobotBackend, markers: &[crate::iso9283::Marker]) {
    if let Some(sim) = backend.sim() {
        for marker in markers {
            sim.place_marker(marker.user);
        }
    }
}

impl Verifier {
    /// The refusal for a run without a task, naming its status.
    async fn wrong_state(&self, id: i64, wanted: &str) -> Result<VerificationError> {
        Ok(wrong_state(&self.run(id).await?, wanted))
    }
}

fn wrong_state(run: &VerificationRun, wanted: &str) -> VerificationError {
    VerificationError::WrongState {
        id: run.id,
        state: run.state.as_str(),
        wanted: wanted.into(),
    }
}

/// Commits each sample as the runner takes it and publishes progress to the run's page.
struct StoreSink {
    store: Store,
    run_id: i64,
    next_seq: AtomicUsize,
    live: watch::Sender<Live>,
}

#[async_trait]
impl SampleSink for StoreSink {
    async fn record(&self, sample: &Sample) -> std::result::Result<(), SinkError> {
        let seq = self.next_seq.load(Ordering::SeqCst);
        self.store
            .append_verification_sample(self.run_id, seq, sample)
            .await?;
        self.next_seq.store(seq + 1, Ordering::SeqCst);
        Ok(())
    }

    async fn progress(&self, progress: &Progress) {
        self.live
            .send_modify(|live| live.progress = Some(progress.clone()));
    }
}
