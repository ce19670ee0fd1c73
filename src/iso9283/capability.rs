//! What a robot can run, decided from its capabilities before the first move, so the UI offers
//! only what works and a run never fails half-way for a missing probe.

use serde::Serialize;

use super::{Measurement, RunKind, RunSpec, VerifyError};
use crate::robot::RobotBackend;

/// The runs a robot can do.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Offer {
    /// Measurements the robot can take; empty when it cannot run at all.
    pub measurements: Vec<Measurement>,
    /// Whether it can re-capture markers unattended (the study's re-teach per cycle).
    pub reteach_per_cycle: bool,
    /// Why something is missing, for the screen; `None` when everything is offered.
    pub missing: Option<String>,
}

/// What `robot` can run.
pub fn offer(robot: &dyn RobotBackend) -> Offer {
    let caps = robot.capabilities();
    let reteach = robot.sim().is_some();
    if !caps.can_move {
        return Offer {
            measurements: Vec::new(),
            reteach_per_cycle: false,
            missing: Some(
                "it cannot be moved by uframe, and a run commands every pose again each cycle; \
                 the hold-out check (touch one more marker by hand) is still possible"
                    .into(),
            ),
        };
    }
    let measurements: Vec<Measurement> = [
        (caps.has_probe, Measurement::Probe1d),
        (caps.external_3d, Measurement::External3d),
    ]
    .into_iter()
    .filter_map(|(has, m)| has.then_some(m))
    .collect();
    let mut missing = Vec::new();
    if measurements.is_empty() {
        missing.push(
            "it has no proximity probe and no external 3-D sensor, so nothing can measure where \
             it arrives; fit a probe to run verifications",
        );
    }
    if !reteach {
        missing.push(
            "re-teach per cycle needs the markers re-captured unattended every cycle, which only \
             the simulator can do; verify the frame as accepted instead",
        );
    }
    Offer {
        measurements,
        reteach_per_cycle: reteach,
        missing: (!missing.is_empty()).then(|| missing.join("; ")),
    }
}

/// Checks `spec` and that `robot` can run it, naming what it lacks.
pub fn check(robot: &dyn RobotBackend, spec: &RunSpec) -> Result<(), VerifyError> {
    spec.validate()?;
    let offer = offer(robot);
    let unable = |why: String| VerifyError::Unable {
        robot: robot.name().to_string(),
        why,
    };
    if offer.measurements.is_empty() {
        return Err(unable(offer.missing.unwrap_or_default()));
    }
    if !offer.measurements.contains(&spec.measurement) {
        let why = match spec.measurement {
            Measurement::Probe1d => "it has no proximity probe to read",
            Measurement::External3d => "it has no external 3-D sensor",
        };
        let instead = offer
            .measurements
            .iter()
            .map(|m| m.label())
            .collect::<Vec<_>>()
            .join(" or ");
        return Err(unable(format!("{why}; measure with the {instead} instead")));
    }
    if matches!(spec.kind, RunKind::LandmarksPerCycle { .. }) && !robot.capabilities().landmarks {
        return Err(unable(
            "a landmark method needs a wrist camera that detects landmarks; use a touched \
             method instead"
                .into(),
        ));
    }
    if spec.kind.reteaches() && !offer.reteach_per_cycle {
        return Err(unable(
            "re-teach per cycle needs the markers re-captured unattended every cycle, which \
             only the simulator can do; verify the frame as accepted (frame fixed) instead"
                .into(),
        ));
    }
    Ok(())
}
