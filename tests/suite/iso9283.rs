//! Verification and reference runs on the simulator: figures, control, resume, capabilities.

use std::sync::Mutex;

use async_trait::async_trait;
use nalgebra::Vector3;
use tokio::sync::watch;
use uframe::calib::{Limits, Method};
use uframe::iso9283::{
    self, Marker, Measurement, Pose, Progress, RunControl, RunKind, RunResult, RunSpec, RunStatus,
    Sample, SampleSink, SinkError, Target,
};
use uframe::robot::sim::{SimConfig, SimRobot};
use uframe::robot::{
    BurstSpec, Capabilities, Capture, ConnectionState, RobotBackend, RobotError, RobotState,
    TcpReading,
};
use uframe::study::{self, Layout, StudyMethod};

use crate::common::simulator::{complete, reference_spec, seeded, sim};

fn user_poses(markers: &[Marker]) -> Vec<Pose> {
    markers
        .iter()
        .map(|m| Pose {
            name: m.name.clone(),
            target: Target::UserMm(m.user),
        })
        .collect()
}

fn control() -> (watch::Sender<RunControl>, watch::Receiver<RunControl>) {
    watch::channel(RunControl::Run)
}

#[tokio::test]
async fn a_reference_run_gives_the_simulators_rp() {
    let robot = seeded(11);
    let spec = reference_spec(&robot, 30, Measurement::Probe1d);
    let samples = complete(&robot, &spec).await;
    let r = RunResult::compute(&spec, &samples, None).unwrap();
    // The simulator is tuned to the study's close-layout reference, 0.08 mm.
    assert!((0.06..0.11).contains(&r.rp_all_mm), "{r:?}");
    assert!(r.complete && r.cycles == 30 && r.ratio_to_reference.is_none());
    for p in &r.poses {
        assert_eq!(p.repeatability.n, 30);
        // Commanded to the truth above the marker: the reading is near the standoff.
        assert!(p.repeatability.ap_mm.unwrap() < 0.2, "{p:?}");
        assert!(p.repeatability.box_stats.q1 <= p.repeatability.box_stats.q3);
    }
}

#[tokio::test]
async fn a_three_d_reference_run_uses_the_external_sensor() {
    let robot = sim(SimConfig {
        external_3d: true,
        ..SimConfig::default()
    });
    let spec = reference_spec(&robot, 30, Measurement::External3d);
    let samples = complete(&robot, &spec).await;
    let r = RunResult::compute(&spec, &samples, None).unwrap();
    // 3-D RP of a per-axis σ of 0.022 mm and more off the sweet spot: about 3.6 σ and up.
    assert!((0.06..0.2).contains(&r.rp_all_mm), "{r:?}");
    // AP against the commanded point: the arm's kinematic error, a few tenths at most.
    assert!(r.poses.iter().all(|p| p.repeatability.ap_mm.unwrap() < 0.5));
}

/// RP_all ratio of a five-point best fit re-taught every cycle, on a fresh robot: a reference
/// run, then the verification run.
async fn five_point_ratio(seed: u64) -> f64 {
    let markers = Layout::Close.five();
    let robot = seeded(seed);
    let reference = reference_spec(&robot, 30, Measurement::Probe1d);
    let reference_rp = RunResult::compute(&reference, &complete(&robot, &reference).await, None)
        .unwrap()
        .rp_all_mm;
    let spec = RunSpec {
        kind: RunKind::ReteachPerCycle {
            method: Method::BestFit,
            markers: markers.clone(),
            limits: Limits::default(),
        },
        poses: user_poses(&markers),
        cycles: 30,
        measurement: Measurement::Probe1d,
    };
    let r = RunResult::compute(&spec, &complete(&robot, &spec).await, Some(reference_rp)).unwrap();
    r.ratio_to_reference.unwrap()
}

#[tokio::test]
async fn re_teaching_a_five_point_frame_per_cycle_matches_the_study() {
    // One 30-cycle ratio scatters by about ±0.3 (two RP estimates from 150 readings each), so
    // compare the means over seeds; the study runs other methods first, so its draws differ.
    let seeds = 1..=6u64;
    let mut runs = Vec::new();
    let mut studied = Vec::new();
    for seed in seeds.clone() {
        runs.push(five_point_ratio(seed).await);
        let report = study::run(&seeded(seed), Layout::Close, 30).await.unwrap();
        studied.push(
            report
                .methods
                .iter()
                .find(|m| m.method == StudyMethod::Touched(Method::BestFit) && m.points == 5)
                .and_then(|m| m.ratio_to_reference)
                .unwrap(),
        );
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (run, study) = (mean(&runs), mean(&studied));
    assert!(
        (run - study).abs() < 0.2 && run > 1.0,
        "runs {runs:.2?} (mean {run:.2}) vs study {studied:.2?} (mean {study:.2})"
    );
}

#[tokio::test]
async fn a_fixed_five_point_frame_repeats_like_the_robot_and_shows_its_error_as_ap() {
    let markers = Layout::Close.five();
    let robot = seeded(5);
    let frame = iso9283::teach(&robot, Method::BestFit, &markers, &Limits::default())
        .await
        .unwrap()
        .frame;
    let reference = reference_spec(&robot, 30, Measurement::Probe1d);
    let reference_rp = RunResult::compute(&reference, &complete(&robot, &reference).await, None)
        .unwrap()
        .rp_all_mm;
    let spec = RunSpec {
        kind: RunKind::FrameFixed { frame },
        poses: user_poses(&markers),
        cycles: 30,
        measurement: Measurement::Probe1d,
    };
    let r = RunResult::compute(&spec, &complete(&robot, &spec).await, Some(reference_rp)).unwrap();
    // A frame taught once sends the robot to the same place every cycle: its scatter is the
    // robot's; the frame's own error is a constant offset, which AP shows.
    let ratio = r.ratio_to_reference.unwrap();
    assert!((0.7..1.4).contains(&ratio), "{ratio}");
    assert!(r.poses.iter().all(|p| p.repeatability.ap_mm.unwrap() < 0.3));
}

/// Keeps every sample, and sends `command` on the control channel before sample `at`.
struct Recorder {
    samples: Mutex<Vec<Sample>>,
    progress: Mutex<Vec<Progress>>,
    control: watch::Sender<RunControl>,
    at: usize,
    command: RunControl,
}

impl Recorder {
    fn new(control: watch::Sender<RunControl>, at: usize, command: RunControl) -> Self {
        Self {
            samples: Mutex::new(Vec::new()),
            progress: Mutex::new(Vec::new()),
            control,
            at,
            command,
        }
    }

    fn samples(&self) -> Vec<Sample> {
        self.samples.lock().unwrap().clone()
    }
}

#[async_trait]
impl SampleSink for Recorder {
    async fn record(&self, sample: &Sample) -> Result<(), SinkError> {
        let mut samples = self.samples.lock().unwrap();
        samples.push(sample.clone());
        if samples.len() == self.at {
            self.control.send_replace(self.command);
        }
        Ok(())
    }

    async fn progress(&self, progress: &Progress) {
        self.progress.lock().unwrap().push(progress.clone());
    }
}

#[tokio::test]
async fn a_cancelled_run_keeps_its_samples_and_resumes_without_duplicates() {
    let robot = seeded(2);
    let spec = reference_spec(&robot, 6, Measurement::Probe1d);
    let (tx, rx) = control();
    let first = Recorder::new(tx, 13, RunControl::Cancel);
    let out = iso9283::run(&robot, &spec, Vec::new(), &first, rx)
        .await
        .unwrap();
    assert_eq!(out.status, RunStatus::Cancelled);
    assert_eq!(out.samples.len(), 13);
    assert_eq!(out.samples, first.samples());
    // The figures of an unfinished run are still available, and say so.
    let partial = RunResult::compute(&spec, &out.samples, None).unwrap();
    assert!(!partial.complete && partial.cycles == 2);

    // Resumed (e.g. after a server restart) from the stored samples.
    let (tx, rx) = control();
    let sink = Recorder::new(tx, usize::MAX, RunControl::Run);
    let done = iso9283::run(&robot, &spec, first.samples(), &sink, rx)
        .await
        .unwrap();
    assert_eq!(done.status, RunStatus::Completed);
    assert_eq!(done.samples.len(), 6 * 5);
    assert_eq!(done.samples[..13], out.samples[..]);
    assert_eq!(
        sink.samples().len(),
        30 - 13,
        "only new samples are recorded"
    );
    let mut slots: Vec<(usize, String)> = done
        .samples
        .iter()
        .map(|s| (s.cycle, s.pose.clone()))
        .collect();
    slots.sort();
    slots.dedup();
    assert_eq!(slots.len(), 30);
    let first = &sink.progress.lock().unwrap()[0];
    assert_eq!((first.cycle, first.pose.as_str()), (3, "P4"));
}

#[tokio::test(start_paused = true)]
async fn a_paused_run_waits_and_then_finishes_with_a_time_estimate() {
    let robot = SimRobot::new(SimConfig {
        time_scale: 1.0,
        ..SimConfig::default()
    })
    .unwrap();
    let spec = reference_spec(&robot, 2, Measurement::Probe1d);
    let (tx, rx) = control();
    let resume = tx.clone();
    let sink = Recorder::new(tx, 4, RunControl::Pause);
    let run = iso9283::run(&robot, &spec, Vec::new(), &sink, rx);
    let operator = async {
        // Long after the pause, still four samples: the robot waits for the operator.
        while sink.samples().len() < 4 {
            tokio::time::sleep(std::time::Duration::from_secs(1)).await;
        }
        tokio::time::sleep(std::time::Duration::from_secs(600)).await;
        assert_eq!(sink.samples().len(), 4);
        resume.send_replace(RunControl::Run);
    };
    let (out, ()) = tokio::join!(run, operator);
    assert_eq!(out.unwrap().samples.len(), 10);
    let progress = sink.progress.lock().unwrap();
    assert!(progress[0].time_left_s.is_none());
    let late = progress.last().unwrap().time_left_s.unwrap();
    let early = progress[1].time_left_s.unwrap();
    assert!(late > 0.0 && late < early, "{early} s then {late} s");
}

#[tokio::test]
async fn samples_that_do_not_fit_the_run_are_refused() {
    let robot = seeded(1);
    let spec = reference_spec(&robot, 2, Measurement::Probe1d);
    let mut samples = complete(&robot, &spec).await;
    samples.swap(0, 1);
    let (_tx, rx) = control();
    let e = iso9283::run(&robot, &spec, samples, &(), rx)
        .await
        .unwrap_err();
    assert!(
        e.to_string()
            .contains("sample 1 is cycle 1 pose P2, where cycle 1 pose P1 was due"),
        "{e}"
    );
}

#[tokio::test]
async fn a_robot_without_a_probe_gets_a_clear_message_instead_of_a_run() {
    let robot = sim(SimConfig {
        has_probe: false,
        ..SimConfig::default()
    });
    let spec = reference_spec(&robot, 30, Measurement::Probe1d);
    let (_tx, rx) = control();
    let e = iso9283::run(&robot, &spec, Vec::new(), &(), rx)
        .await
        .unwrap_err();
    assert!(
        e.to_string().starts_with(
            "robot sim-1 cannot do this run: it has no proximity probe and no external 3-D sensor"
        ),
        "{e}"
    );
    assert!(iso9283::offer(&robot).measurements.is_empty());

    let tracked = sim(SimConfig {
        has_probe: false,
        external_3d: true,
        ..SimConfig::default()
    });
    let e = iso9283::check(&tracked, &spec).unwrap_err().to_string();
    assert!(
        e.contains("no proximity probe to read; measure with the external 3-D instead"),
        "{e}"
    );
}

/// A robot that reports only its capabilities; any motion would be a test failure.
struct Bare(Capabilities);

#[async_trait]
impl RobotBackend for Bare {
    fn name(&self) -> &str {
        "cell-4"
    }
    fn capabilities(&self) -> Capabilities {
        self.0
    }
    fn watch(&self) -> watch::Receiver<RobotState> {
        watch::channel(RobotState {
            connection: ConnectionState::Connected,
            tcp: None,
            moving: false,
        })
        .1
    }
    async fn tcp(&self) -> Result<TcpReading, RobotError> {
        unreachable!("the capability check comes first")
    }
    async fn is_still(&self) -> Result<bool, RobotError> {
        unreachable!("the capability check comes first")
    }
    async fn capture(&self, _: BurstSpec) -> Result<Capture, RobotError> {
        unreachable!("the capability check comes first")
    }
    async fn move_linear(&self, _: Vector3<f64>, _: f64) -> Result<(), RobotError> {
        unreachable!("the capability check comes first")
    }
    async fn jog(&self, _: Vector3<f64>) -> Result<(), RobotError> {
        unreachable!("the capability check comes first")
    }
    async fn read_probe(&self) -> Result<f64, RobotError> {
        unreachable!("the capability check comes first")
    }
}

#[tokio::test]
async fn a_robot_that_cannot_move_or_re_capture_is_told_so_up_front() {
    let markers = Layout::Close.five();
    let reteach = RunSpec {
        kind: RunKind::ReteachPerCycle {
            method: Method::BestFit,
            markers: markers.clone(),
            limits: Limits::default(),
        },
        poses: user_poses(&markers),
        cycles: 30,
        measurement: Measurement::Probe1d,
    };
    let fixed_caps = Capabilities {
        can_move: false,
        has_probe: true,
        external_3d: false,
        simulated: false,
        landmarks: false,
    };
    let e = iso9283::check(&Bare(fixed_caps), &reteach).unwrap_err();
    assert!(e.to_string().contains("cannot be moved by uframe"), "{e}");

    let real = Bare(Capabilities {
        can_move: true,
        ..fixed_caps
    });
    let e = iso9283::check(&real, &reteach).unwrap_err();
    assert!(
        e.to_string()
            .contains("only the simulator can do; verify the frame as accepted"),
        "{e}"
    );
    let seen = RunSpec {
        kind: RunKind::LandmarksPerCycle {
            method: uframe::calib::landmark::LandmarkMethod::SingleLandmark,
            landmarks: Layout::Close.one_landmark(),
            limits: Limits::default(),
        },
        ..reteach.clone()
    };
    let e = iso9283::check(&real, &seen).unwrap_err();
    assert!(e.to_string().contains("needs a wrist camera"), "{e}");
    let offer = iso9283::offer(&real);
    assert_eq!(offer.measurements, [Measurement::Probe1d]);
    assert!(!offer.reteach_per_cycle);
}

#[test]
fn a_spec_serializes_for_storage_and_is_checked() {
    let spec = RunSpec {
        kind: RunKind::Reference,
        poses: vec![Pose {
            name: "P1".into(),
            target: Target::UserMm(Vector3::new(1.0, 2.0, 3.0)),
        }],
        cycles: 1,
        measurement: Measurement::Probe1d,
    };
    let json = serde_json::to_value(&spec).unwrap();
    assert_eq!(
        json["poses"][0]["user_mm"],
        serde_json::json!([1.0, 2.0, 3.0])
    );
    assert_eq!(json["kind"]["type"], "reference");
    let back: RunSpec = serde_json::from_value(json).unwrap();
    assert_eq!(back, spec);
    let e = spec.validate().unwrap_err().to_string();
    assert!(e.contains("1 cycle(s) requested"), "{e}");
    let e = RunSpec { cycles: 30, ..spec }
        .validate()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("pose P1 is in user coordinates; a reference run needs robot coordinates"),
        "{e}"
    );
}
