//! What a run is: its kind, poses, cycles and measurement, and the samples it produces. All of
//! it serializes, so the server can store a run and resume it after a restart.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::{ISO_CYCLES, VerifyError};
use crate::calib::landmark::{LandmarkMethod, PlacedLandmark};
use crate::calib::{Frame, Limits, Method, check_vector};

/// A named marker at user coordinates, mm (z = 0 is the nominal marker-top plane).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Marker {
    pub name: String,
    pub user: Vector3<f64>,
}

/// Which positions are commanded, and how the frame comes in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum RunKind {
    /// The robot's own repeatability: poses in robot coordinates, no frame involved.
    Reference,
    /// A frame as accepted: every cycle commands M · u (poses in user coordinates).
    FrameFixed { frame: Frame },
    /// The study's procedure: the markers are re-captured and the frame re-computed at the
    /// start of every cycle (no single frame exists, so none is given). Needs a backend that
    /// can re-capture unattended.
    ReteachPerCycle {
        method: Method,
        markers: Vec<Marker>,
        #[serde(default)]
        limits: Limits,
    },
    /// The same with a vision method: the camera is guided over each landmark and the frame
    /// computed from the detected poses at the start of every cycle.
    LandmarksPerCycle {
        method: LandmarkMethod,
        landmarks: Vec<PlacedLandmark>,
        #[serde(default)]
        limits: Limits,
    },
}

impl RunKind {
    /// The frame is taught again at the start of every cycle (no single frame exists).
    pub fn reteaches(&self) -> bool {
        matches!(
            self,
            RunKind::ReteachPerCycle { .. } | RunKind::LandmarksPerCycle { .. }
        )
    }
}

/// Where a pose is: user coordinates of its marker (verification) or robot coordinates at the
/// probe standoff (reference), mm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    UserMm(Vector3<f64>),
    RobotMm(Vector3<f64>),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub name: String,
    #[serde(flatten)]
    pub target: Target,
}

/// How the arrival is measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Measurement {
    /// The single-axis proximity probe (the study's set-up).
    Probe1d,
    /// An external sensor reporting the tip's position in robot coordinates.
    External3d,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    pub kind: RunKind,
    pub poses: Vec<Pose>,
    #[serde(default = "iso_cycles")]
    pub cycles: usize,
    pub measurement: Measurement,
}

fn iso_cycles() -> usize {
    ISO_CYCLES
}

/// One measurement: pose `pose` in cycle `cycle` (1-based).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    pub cycle: usize,
    pub pose: String,
    /// Where the robot was commanded, robot frame, mm.
    pub target_mm: Vector3<f64>,
    pub reading: Reading,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Reading {
    /// Probe distance at the target, mm. `offset_mm` is the study's Eq. 15 shift FF along z
    /// when the reading at the target was out of range (0 otherwise); `distance_mm` is already
    /// corrected by it.
    Probe { distance_mm: f64, offset_mm: f64 },
    /// The tip's measured position, robot frame, mm.
    Position { position_mm: Vector3<f64> },
}

impl RunSpec {
    /// Number of samples of a complete run.
    pub fn total(&self) -> usize {
        self.cycles * self.poses.len()
    }

    /// Cycle (1-based) and pose of the `i`-th sample: cycle by cycle, poses in order.
    pub fn slot(&self, i: usize) -> (usize, &Pose) {
        let k = self.poses.len().max(1);
        (i / k + 1, &self.poses[i % k])
    }

    /// Checks the spec itself, before any robot is involved.
    pub fn validate(&self) -> Result<(), VerifyError> {
        let invalid = |why: String| Err(VerifyError::InvalidSpec { why });
        if self.cycles < 2 {
            return invalid(format!(
                "{} cycle(s) requested; repeatability needs at least 2 (ISO 9283 uses {ISO_CYCLES})",
                self.cycles
            ));
        }
        if self.poses.is_empty() {
            return invalid("no poses given; a run needs at least one".into());
        }
        let in_robot = matches!(self.kind, RunKind::Reference);
        for (i, p) in self.poses.iter().enumerate() {
            if self.poses[..i].iter().any(|q| q.name == p.name) {
                return invalid(format!(
                    "two poses are both named {}; every pose needs its own name",
                    p.name
                ));
            }
            let (v, space_ok) = match &p.target {
                Target::RobotMm(v) => (v, in_robot),
                Target::UserMm(v) => (v, !in_robot),
            };
            if !space_ok {
                return invalid(format!(
                    "pose {} is in {} coordinates; a {} run needs {} coordinates",
                    p.name,
                    if in_robot { "user" } else { "robot" },
                    if in_robot {
                        "reference"
                    } else {
                        "verification"
                    },
                    if in_robot { "robot" } else { "user" },
                ));
            }
            check_vector(&format!("pose {}", p.name), v).map_err(VerifyError::calib)?;
        }
        Ok(())
    }

    /// Checks that `taken` is a prefix of this run's samples (the right cycles and poses, in
    /// order, with this run's kind of reading), so a resumed run neither repeats nor skips one.
    pub fn check_taken(&self, taken: &[Sample]) -> Result<(), VerifyError> {
        if taken.len() > self.total() {
            return Err(VerifyError::Resume {
                why: format!(
                    "{} samples given, but the run has only {} ({} cycles × {} poses)",
                    taken.len(),
                    self.total(),
                    self.cycles,
                    self.poses.len()
                ),
            });
        }
        for (i, s) in taken.iter().enumerate() {
            let (cycle, pose) = self.slot(i);
            if s.cycle != cycle || s.pose != pose.name {
                return Err(VerifyError::Resume {
                    why: format!(
                        "sample {} is cycle {} pose {}, where cycle {cycle} pose {} was due",
                        i + 1,
                        s.cycle,
                        s.pose,
                        pose.name
                    ),
                });
            }
            let fits = matches!(
                (&s.reading, self.measurement),
                (Reading::Probe { .. }, Measurement::Probe1d)
                    | (Reading::Position { .. }, Measurement::External3d)
            );
            if !fits {
                return Err(VerifyError::Resume {
                    why: format!(
                        "sample {} ({} cycle {}) is not a {} reading",
                        i + 1,
                        s.pose,
                        s.cycle,
                        self.measurement.label()
                    ),
                });
            }
        }
        Ok(())
    }
}

impl Measurement {
    pub fn label(self) -> &'static str {
        match self {
            Measurement::Probe1d => "probe (1-D)",
            Measurement::External3d => "external 3-D",
        }
    }
}
