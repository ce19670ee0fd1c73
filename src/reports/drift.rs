//! Drift: for each robot, station and frame name, its versions over time with the change from
//! the previous version. A change beyond the configured thresholds means the cobot (or the
//! table) was moved or bumped; a frame is due for calibration when its active version is
//! older than the configured age, or when that version came from such a jump (the new
//! position should be verified before it is trusted), or when the newest check of that version
//! failed. A failed check is a "moved or bumped" event between versions.

use serde::Serialize;

use super::ReviewResult;
use crate::calib::{Evidence, FrameDelta, Method};
use crate::config::Thresholds;
use crate::kinds::Timestamp;
use crate::store::{FrameCheck, FrameVersion, Store, StoreResult};

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct DriftVersion {
    pub frame_version_id: i64,
    pub version: i64,
    #[schema(value_type = String)]
    pub accepted_at: Timestamp,
    #[schema(value_type = String)]
    pub method: Method,
    pub points: i64,
    /// From the previous version; none for the first.
    pub change: Option<FrameDelta>,
    /// The change exceeds a threshold: moved or bumped
    /// ([`crate::config::Thresholds::moved_or_bumped`]).
    pub jump: bool,
    /// Why a supervisor accepted this version despite a red verdict.
    pub red_override_reason: Option<String>,
    /// The version's summary figure in the words every screen uses ([`Evidence`]).
    pub summary: String,
}

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum DueReason {
    /// The active version is older than the maximum age.
    Age { age_days: f64, max_days: u32 },
    /// The active version moved beyond a threshold from the one before it.
    Jump { version: i64, change: FrameDelta },
    /// The newest check of the active version failed.
    CheckFailed {
        check_id: i64,
        marker: String,
        deviation_mm: f64,
        tolerance_mm: f64,
    },
}

impl DueReason {
    /// What the drift page says.
    pub fn text(&self) -> String {
        match self {
            DueReason::Age { age_days, max_days } => format!(
                "the active version is {age_days:.0} days old (at most {max_days} days allowed)"
            ),
            DueReason::Jump { version, change } => format!(
                "version {version} moved {:.2} mm and turned {:.3}° from the one before: \
                 the cobot was moved or bumped; verify the frame",
                change.translation_mm, change.rotation_deg
            ),
            DueReason::CheckFailed {
                marker,
                deviation_mm,
                tolerance_mm,
                ..
            } => format!(
                "the newest check failed: {marker} was {deviation_mm:.2} mm from the frame \
                 (tolerance {tolerance_mm:.2} mm); the cobot or the table was moved or bumped"
            ),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct FrameDrift {
    pub robot: String,
    pub station: String,
    pub frame_name: String,
    /// The newest versions (at most [`VERSIONS_SHOWN`]), oldest first; the last one is active.
    pub versions: Vec<DriftVersion>,
    /// Versions older than those, not in `versions` (every version is on the frame page).
    pub older_versions: i64,
    /// Age of the active version, days.
    pub active_age_days: f64,
    /// Empty when the frame is not due.
    pub due: Vec<DueReason>,
    /// Failed checks of any version, oldest first: each a "moved or bumped" event.
    pub failed_checks: Vec<FailedCheck>,
}

/// A failed frame check as `/drift` shows it.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct FailedCheck {
    pub check_id: i64,
    /// The version checked.
    pub version: i64,
    pub marker: String,
    /// Measured minus M · u in the user axes, mm.
    pub deviation_user_mm: [f64; 3],
    pub deviation_mm: f64,
    pub tolerance_mm: f64,
    #[schema(value_type = String)]
    pub checked_at: Timestamp,
}

impl From<&FrameCheck> for FailedCheck {
    fn from(c: &FrameCheck) -> Self {
        Self {
            check_id: c.id,
            version: c.version,
            marker: c.marker.clone(),
            deviation_user_mm: c.deviation_user_mm,
            deviation_mm: c.deviation_mm,
            tolerance_mm: c.tolerance_mm,
            checked_at: c.checked_at,
        }
    }
}

/// The checks `/drift` takes into account.
#[derive(Default)]
pub struct DriftChecks<'a> {
    /// Every failed check.
    pub failed: &'a [FrameCheck],
    /// The newest check of each version.
    pub newest: &'a [FrameCheck],
}

/// Versions of a frame that `/drift` shows: a line's history is years of re-calibrations,
/// and what a supervisor reads there is the recent trend and the jumps in it.
pub const VERSIONS_SHOWN: u32 = 30;

/// The drift of every frame in the store, as of `now`: its newest [`VERSIONS_SHOWN`] versions.
pub async fn drift(
    store: &Store,
    thresholds: &Thresholds,
    now: Timestamp,
) -> ReviewResult<Vec<FrameDrift>> {
    let failed = store.failed_frame_checks().await?;
    let newest = store.newest_check_per_version().await?;
    let checks = DriftChecks {
        failed: &failed,
        newest: &newest,
    };
    // One more than shown, so the oldest shown has the change from its predecessor.
    let (versions, counts) = store.newest_frame_versions(VERSIONS_SHOWN + 1).await?;
    let mut report = drift_report(&versions, &checks, thresholds, now)?;
    // Both lists are sorted by robot, station and frame name, one entry per frame.
    for (frame, count) in report.iter_mut().zip(&counts) {
        let shown = VERSIONS_SHOWN as usize;
        if frame.versions.len() > shown {
            frame.versions.drain(..frame.versions.len() - shown);
        }
        frame.older_versions = count.versions - frame.versions.len() as i64;
    }
    Ok(report)
}

/// `versions` sorted by robot, station, frame name and version (as the store returns them).
pub fn drift_report(
    versions: &[FrameVersion],
    checks: &DriftChecks<'_>,
    thresholds: &Thresholds,
    now: Timestamp,
) -> StoreResult<Vec<FrameDrift>> {
    let same_frame = |a: &FrameVersion, b: &FrameVersion| {
        (&a.robot, &a.station, &a.frame_name) == (&b.robot, &b.station, &b.frame_name)
    };
    versions
        .chunk_by(same_frame)
        .map(|group| frame_drift(group, checks, thresholds, now))
        .collect()
}

fn frame_drift(
    group: &[FrameVersion],
    checks: &DriftChecks<'_>,
    thresholds: &Thresholds,
    now: Timestamp,
) -> StoreResult<FrameDrift> {
    let frames = group
        .iter()
        .map(FrameVersion::frame)
        .collect::<StoreResult<Vec<_>>>()?;
    let versions: Vec<DriftVersion> = group
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let change = i
                .checked_sub(1)
                .map(|previous| frames[previous].difference(&frames[i]));
            DriftVersion {
                frame_version_id: v.id,
                version: v.version,
                accepted_at: v.accepted_at,
                method: v.method,
                points: v.points,
                red_override_reason: v.red_override_reason.clone(),
                summary: Evidence::of(v.method, v.points as usize).summary(v.points, v.rms_mm),
                jump: change
                    .as_ref()
                    .is_some_and(|c| thresholds.moved_or_bumped(c)),
                change,
            }
        })
        .collect();
    // `chunk_by` never yields an empty group.
    let active = &group[group.len() - 1];
    let age = now - active.accepted_at;
    let active_age_days = age.num_milliseconds() as f64 / 86_400_000.0;
    let mut due = Vec::new();
    if active_age_days > f64::from(thresholds.max_frame_age_days) {
        due.push(DueReason::Age {
            age_days: active_age_days,
            max_days: thresholds.max_frame_age_days,
        });
    }
    if let Some(last) = versions.last().filter(|v| v.jump)
        && let Some(change) = last.change
    {
        due.push(DueReason::Jump {
            version: last.version,
            change,
        });
    }
    let of_this_frame = |c: &&FrameCheck| group.iter().any(|v| v.id == c.frame_version_id);
    if let Some(newest) = checks
        .newest
        .iter()
        .find(|c| c.frame_version_id == active.id && !c.passed)
    {
        due.push(DueReason::CheckFailed {
            check_id: newest.id,
            marker: newest.marker.clone(),
            deviation_mm: newest.deviation_mm,
            tolerance_mm: newest.tolerance_mm,
        });
    }
    Ok(FrameDrift {
        failed_checks: checks
            .failed
            .iter()
            .filter(of_this_frame)
            .map(FailedCheck::from)
            .collect(),
        robot: active.robot.clone(),
        station: active.station.clone(),
        frame_name: active.frame_name.clone(),
        versions,
        older_versions: 0,
        active_age_days,
        due,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Vector3};

    fn version(n: i64, x_mm: f64, turn_deg: f64, at: &str) -> FrameVersion {
        let frame = crate::calib::Frame::new(
            Rotation3::from_axis_angle(&Vector3::z_axis(), turn_deg.to_radians()).into_inner(),
            Vector3::new(400.0 + x_mm, 0.0, 0.0),
        )
        .unwrap();
        FrameVersion {
            id: n,
            robot: "r".into(),
            station: "s".into(),
            frame_name: "f".into(),
            version: n,
            matrix: frame.rows(),
            method: Method::BestFit,
            points: 5,
            rms_mm: Some(0.1),
            quality_json: "{}".into(),
            session_id: None,
            accepted_by: 1,
            accepted_at: at.parse().unwrap(),
            red_override_reason: None,
            verdict_json: None,
        }
    }

    #[test]
    fn a_jump_is_strictly_beyond_a_threshold() {
        let t = Thresholds::default();
        let at = "2025-01-01T00:00:00.000Z";
        let now = "2025-01-02T00:00:00.000Z".parse().unwrap();
        let report = drift_report(
            &[
                version(1, 0.0, 0.0, at),
                version(2, 0.25, 0.0, at),
                // Exactly the 0.5 mm threshold: still normal.
                version(3, 0.75, 0.0, at),
                version(4, 0.75, 0.05, at),
                version(5, 0.75, 0.2, at),
            ],
            &DriftChecks::default(),
            &t,
            now,
        )
        .unwrap();
        let jumps: Vec<bool> = report[0].versions.iter().map(|v| v.jump).collect();
        assert_eq!(jumps, [false, false, false, false, true]);
        assert!(matches!(
            report[0].due[..],
            [DueReason::Jump { version: 5, .. }]
        ));
    }

    fn check(id: i64, frame_version_id: i64, passed: bool) -> FrameCheck {
        FrameCheck {
            id,
            frame_version_id,
            robot: "r".into(),
            station: "s".into(),
            frame_name: "f".into(),
            version: frame_version_id,
            marker: "P2".into(),
            user_mm: [200.0, 0.0, 0.0],
            robot_mm: [602.0, 0.0, 0.0],
            source: crate::kinds::CaptureSource::Backend,
            deviation_user_mm: [2.0, 0.0, 0.0],
            deviation_mm: 2.0,
            tolerance_mm: 0.24,
            passed,
            opened_at: None,
            checked_by: 1,
            checked_by_name: "anna".into(),
            checked_at: "2025-01-01T12:00:00.000Z".parse().unwrap(),
        }
    }

    #[test]
    fn a_failed_newest_check_makes_the_active_version_due_until_a_new_version() {
        let t = Thresholds::default();
        let at = "2025-01-01T00:00:00.000Z";
        let now = "2025-01-02T00:00:00.000Z".parse().unwrap();
        let failed = [check(7, 1, false)];
        let checks = DriftChecks {
            failed: &failed,
            newest: &failed,
        };
        let report = drift_report(&[version(1, 0.0, 0.0, at)], &checks, &t, now).unwrap();
        assert!(matches!(
            report[0].due[..],
            [DueReason::CheckFailed { check_id: 7, .. }]
        ));
        assert_eq!(report[0].failed_checks.len(), 1);
        // A passing check since, or a new version: no longer due; the event stays shown.
        let passed = [check(8, 1, true)];
        let since = DriftChecks {
            failed: &failed,
            newest: &passed,
        };
        let report = drift_report(&[version(1, 0.0, 0.0, at)], &since, &t, now).unwrap();
        assert!(report[0].due.is_empty());
        let versions = [version(1, 0.0, 0.0, at), version(2, 0.1, 0.0, at)];
        let report = drift_report(&versions, &checks, &t, now).unwrap();
        assert!(report[0].due.is_empty());
        assert_eq!(report[0].failed_checks[0].version, 1);
    }

    #[test]
    fn an_old_active_version_is_due() {
        let t = Thresholds::default();
        let report = drift_report(
            &[version(1, 0.0, 0.0, "2025-01-01T00:00:00.000Z")],
            &DriftChecks::default(),
            &t,
            "2025-04-02T00:00:00.000Z".parse::<Timestamp>().unwrap(),
        )
        .unwrap();
        assert!(matches!(
            report[0].due[..],
            [DueReason::Age { max_days: 90, .. }]
        ));
        assert!((report[0].active_age_days - 91.0).abs() < 1e-9);
    }
}
