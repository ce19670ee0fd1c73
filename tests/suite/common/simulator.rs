//! The simulator at full speed, and an ISO 9283 reference run on it: what the tests of the
//! procedures that run on the simulator (ISO 9283, the study, the charts) start from.

use tokio::sync::watch;
use uframe::iso9283::{
    self, Measurement, PROBE_STANDOFF_MM, Pose, RunControl, RunKind, RunSpec, RunStatus, Sample,
    Target,
};
use uframe::robot::RobotBackend;
use uframe::robot::sim::{SimConfig, SimRobot};
use uframe::study::Layout;

/// The simulator with `config`, moving instantaneously.
pub fn sim(config: SimConfig) -> SimRobot {
    SimRobot::new(SimConfig {
        time_scale: 0.0,
        ..config
    })
    .unwrap()
}

/// The default simulator with `seed`, moving instantaneously.
pub fn seeded(seed: u64) -> SimRobot {
    sim(SimConfig {
        seed,
        ..SimConfig::default()
    })
}

/// A reference run over the close five-point layout, the probe at its standoff above each
/// marker.
pub fn reference_spec(robot: &SimRobot, cycles: usize, measurement: Measurement) -> RunSpec {
    let poses = Layout::Close
        .five()
        .iter()
        .map(|m| Pose {
            name: m.name.clone(),
            target: Target::RobotMm(robot.truth_above_marker(&m.user, PROBE_STANDOFF_MM)),
        })
        .collect();
    RunSpec {
        kind: RunKind::Reference,
        poses,
        cycles,
        measurement,
    }
}

/// Runs `spec` to completion and returns its samples.
pub async fn complete(robot: &dyn RobotBackend, spec: &RunSpec) -> Vec<Sample> {
    let (_tx, rx) = watch::channel(RunControl::Run);
    let out = iso9283::run(robot, spec, Vec::new(), &(), rx)
        .await
        .unwrap();
    assert_eq!(out.status, RunStatus::Completed);
    out.samples
}
