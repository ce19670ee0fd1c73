//! The async runner: drives the robot through a [`RunSpec`], hands each sample to a sink as it
//! is taken, reports progress, and obeys pause / resume / cancel between poses.
//!
//! Control is looked at between poses, never during a move: dropping a move half-way would not
//! stop a real robot, and a sample is either taken completely or not at all. A cancel therefore
//! takes effect after the current pose (in re-teach mode, after the cycle's teaching too).

use std::time::Duration;

use async_trait::async_trait;
use nalgebra::Vector3;
use serde::Serialize;
use tokio::sync::watch;
use tokio::time::Instant;

use super::measure::{measure_at, teach, teach_landmarks};
use super::{PROBE_STANDOFF_MM, RunKind, RunSpec, Sample, Target, VerifyError, check};
use crate::calib::{Frame, Solution};
use crate::robot::RobotBackend;

/// What a sink's failure carries; the runner stops on it.
pub type SinkError = Box<dyn std::error::Error + Send + Sync>;

/// Where samples and progress go while a run is under way (the server: a SQLite commit per
/// sample and a server-sent event per progress update).
#[async_trait]
pub trait SampleSink: Send + Sync {
    /// Stores one sample. The runner waits for it, so a sample reported is a sample kept.
    async fn record(&self, sample: &Sample) -> Result<(), SinkError>;
    /// Told before each pose is measured.
    async fn progress(&self, _progress: &Progress) {}
}

/// Records nothing: for callers that only want the returned samples (`uframe simulate`).
#[async_trait]
impl SampleSink for () {
    async fn record(&self, _sample: &Sample) -> Result<(), SinkError> {
        Ok(())
    }
}

/// The operator's command to a running run, sent through a `tokio::sync::watch` channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RunControl {
    Run,
    /// Stop after the current pose until `Run` (or `Cancel`) comes.
    Pause,
    /// Stop after the current pose, keeping every sample.
    Cancel,
}

/// Where a run stands, before the pose it is about to measure.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Progress {
    /// Cycle k of n, 1-based.
    pub cycle: usize,
    pub cycles: usize,
    pub pose: String,
    /// 0-based index of the pose in the spec.
    pub pose_index: usize,
    pub samples_done: usize,
    pub samples_total: usize,
    /// Estimated time left, s, from the pace of the samples taken since (re)start; `None`
    /// before the first one.
    pub time_left_s: Option<f64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    Completed,
    Cancelled,
}

/// How a run ended, with every sample (those passed in first).
#[derive(Clone, Debug, PartialEq)]
pub struct RunOutcome {
    pub status: RunStatus,
    pub samples: Vec<Sample>,
}

/// Runs `spec` on `robot`, continuing after the samples in `taken` (empty for a new run).
///
/// Checks the spec, the robot's capabilities and `taken` before the first move. Every sample
/// goes to `sink` before the next pose; on an error the run stops and the samples recorded so
/// far stay with the sink, ready for a resume.
pub async fn run(
    robot: &dyn RobotBackend,
    spec: &RunSpec,
    taken: Vec<Sample>,
    sink: &dyn SampleSink,
    mut control: watch::Receiver<RunControl>,
) -> Result<RunOutcome, VerifyError> {
    check(robot, spec)?;
    spec.check_taken(&taken)?;
    let total = spec.total();
    let resumed_with = taken.len();
    let mut samples = taken;
    let mut active = Duration::ZERO;
    // Re-teach mode: the frame of the current cycle (taught again after a resume mid-cycle).
    let mut taught: Option<Taught> = None;
    while samples.len() < total {
        if !obey(&mut control).await {
            return Ok(RunOutcome {
                status: RunStatus::Cancelled,
                samples,
            });
        }
        let i = samples.len();
        let (cycle, pose) = spec.slot(i);
        let pose_index = i % spec.poses.len();
        let done_here = i - resumed_with;
        sink.progress(&Progress {
            cycle,
            cycles: spec.cycles,
            pose: pose.name.clone(),
            pose_index,
            samples_done: i,
            samples_total: total,
            time_left_s: (done_here > 0)
                .then(|| active.as_secs_f64() / done_here as f64 * (total - i) as f64),
        })
        .await;
        let started = Instant::now();
        let target_mm = match (&spec.kind, &pose.target) {
            (RunKind::Reference, Target::RobotMm(r)) => *r,
            (RunKind::FrameFixed { frame }, Target::UserMm(u)) => frame.to_robot(&at_standoff(u)),
            (
                RunKind::ReteachPerCycle {
                    method,
                    markers,
                    limits,
                },
                Target::UserMm(u),
            ) => {
                let solution = match &mut taught {
                    Some(s) if pose_index != 0 => s,
                    slot => slot.insert(Taught::Touched(Box::new(
                        teach(robot, *method, markers, limits).await?,
                    ))),
                };
                solution.to_robot(&at_standoff(u))
            }
            (
                RunKind::LandmarksPerCycle {
                    method,
                    landmarks,
                    limits,
                },
                Target::UserMm(u),
            ) => {
                let frame = match &mut taught {
                    Some(s) if pose_index != 0 => s,
                    slot => slot.insert(Taught::Seen(
                        teach_landmarks(robot, *method, landmarks, limits).await?,
                    )),
                };
                frame.to_robot(&at_standoff(u))
            }
            // `check` refused these mixes before the first move.
            (_, target) => {
                return Err(VerifyError::InvalidSpec {
                    why: format!("pose {} has the wrong kind of target {target:?}", pose.name),
                });
            }
        };
        let reading = measure_at(robot, spec.measurement, &target_mm).await?;
        let sample = Sample {
            cycle,
            pose: pose.name.clone(),
            target_mm,
            reading,
        };
        sink.record(&sample).await.map_err(VerifyError::Sink)?;
        samples.push(sample);
        active += started.elapsed();
    }
    Ok(RunOutcome {
        status: RunStatus::Completed,
        samples,
    })
}

/// The frame of a re-teaching cycle: from touched markers or from seen landmarks.
enum Taught {
    Touched(Box<Solution>),
    Seen(Frame),
}

impl Taught {
    fn to_robot(&self, user: &Vector3<f64>) -> Vector3<f64> {
        match self {
            Taught::Touched(solution) => solution.to_robot(user),
            Taught::Seen(frame) => frame.to_robot(user),
        }
    }
}

/// The user point at the probe standoff above a marker (user z up).
fn at_standoff(marker_user: &Vector3<f64>) -> Vector3<f64> {
    marker_user + Vector3::new(0.0, 0.0, PROBE_STANDOFF_MM)
}

/// Waits while paused; false when the run is to stop. A controller that goes away while the
/// run is paused can never resume it, so that counts as a cancel.
async fn obey(control: &mut watch::Receiver<RunControl>) -> bool {
    loop {
        match *control.borrow_and_update() {
            RunControl::Run => return true,
            RunControl::Cancel => return false,
            RunControl::Pause => {}
        }
        if control.changed().await.is_err() {
            return false;
        }
    }
}
