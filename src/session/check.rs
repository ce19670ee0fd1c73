//! A frame checked in one touch: the operator touches one marker of the frame's layout (or
//! the station's check marker) and the measured robot position is compared with M · u. The
//! deviation is said in the user axes, where the operator can see which way the table moved.
//! A check holds the robot like any job (one robot, one job) and every check is stored.

use nalgebra::Vector3;

use super::{Context, SessionError, check_position, check_robot_free};
use crate::calib;
use crate::kinds::{CaptureSource, Timestamp};
use crate::layouts::Marker;
use crate::robot::BurstSpec;
use crate::store::{CheckMarker, FrameCheck, FrameVersion, NewFrameCheck, StationCheckSettings};

/// The default tolerance of a check, in units of the robot's reference repeatability.
pub const CHECK_TOLERANCE_X_RP: f64 = 3.0;

/// What a frame can be checked with, and against which tolerance.
pub struct CheckSubject {
    pub frame: FrameVersion,
    /// The layout the frame was calibrated with (for a re-teach), when it came from a session.
    pub layout_name: Option<String>,
    /// The layout's markers, then the station's check marker if one is set.
    pub markers: Vec<Marker>,
    /// The station's check marker, when one is set (it is not one of the layout's).
    pub check_marker: Option<String>,
    pub tolerance_mm: f64,
    /// Where the tolerance comes from, in words for the check screen.
    pub tolerance_source: String,
    /// The robot is the simulator: the check screen offers its guide.
    pub simulated: bool,
}

impl CheckSubject {
    /// A check at this marker touched one of the layout's markers, so they are on the table.
    pub fn touched_layout_marker(&self, name: &str) -> bool {
        self.layout_name.is_some()
            && self.check_marker.as_deref() != Some(name)
            && self.markers.iter().any(|m| m.name == name)
    }

    fn marker(&self, name: &str) -> Result<&Marker, SessionError> {
        self.markers
            .iter()
            .find(|m| m.name == name)
            .ok_or_else(|| SessionError::UnknownMarker {
                marker: name.into(),
                layout: format!(
                    "{} and the check marker of station {}",
                    self.layout_name.as_deref().unwrap_or("the frame's layout"),
                    self.frame.station
                ),
                known: self.markers.iter().map(|m| m.name.clone()).collect(),
            })
    }
}

/// A check as asked for: the marker touched and, for a point measured elsewhere, the robot
/// position (mm); without it the robot is read (a capture burst).
pub struct CheckRequest<'a> {
    pub marker: &'a str,
    pub robot_mm: Option<[f64; 3]>,
    /// When the check screen was opened, for the check's duration.
    pub opened_at: Option<Timestamp>,
}

impl Context<'_> {
    /// The frame version `frame_id` with what it can be checked with.
    pub async fn check_subject(&self, frame_id: i64) -> Result<CheckSubject, SessionError> {
        let frame = self
            .store
            .frame_version(frame_id)
            .await?
            .ok_or(SessionError::FrameNotFound(frame_id))?;
        let session = match frame.session_id {
            Some(id) => self.store.calib_session(id).await?,
            None => None,
        };
        let station = self.store.station_check_settings(&frame.station).await?;
        let mut markers = session
            .as_ref()
            .map(|s| s.markers.clone())
            .unwrap_or_default();
        if let Some(check) = &station.marker {
            markers.retain(|m| m.name != check.name);
            let [x, y, z] = check.user_mm;
            markers.push(Marker {
                name: check.name.clone(),
                x,
                y,
                z,
            });
        }
        let (tolerance_mm, tolerance_source) = match station.tolerance_mm {
            Some(mm) => (mm, format!("set for station {}", frame.station)),
            None => {
                let (rp, source) = self.reference(&frame.robot).await?;
                (
                    CHECK_TOLERANCE_X_RP * rp,
                    format!(
                        "{CHECK_TOLERANCE_X_RP:.0} × the robot's repeatability {rp:.2} mm \
                         ({source})"
                    ),
                )
            }
        };
        let simulated = self.robot(&frame.robot)?.backend.sim().is_some();
        Ok(CheckSubject {
            layout_name: session.map(|s| s.layout_name),
            check_marker: station.marker.map(|m| m.name),
            frame,
            markers,
            tolerance_mm,
            tolerance_source,
            simulated,
        })
    }

    /// Simulator only: guides the tip onto a check marker (stands in for hand guiding). Holds
    /// the robot like the check itself, so it never moves a robot another job is using.
    pub async fn guide_for_check(&self, frame_id: i64, marker: &str) -> Result<(), SessionError> {
        let subject = self.check_subject(frame_id).await?;
        let user = subject.marker(marker)?.user_mm();
        let robot_name = &subject.frame.robot;
        let sim = self
            .robot(robot_name)?
            .backend
            .sim()
            .ok_or_else(|| SessionError::NotSimulated(robot_name.clone()))?;
        let _claim = self.fleet.claim(robot_name).await;
        check_robot_free(self.store, robot_name).await?;
        sim.guide_to_marker(user).await?;
        Ok(())
    }

    /// Checks the frame at one marker and stores the check; returns it as stored.
    pub async fn check_frame(
        &self,
        user_id: i64,
        frame_id: i64,
        req: CheckRequest<'_>,
    ) -> Result<FrameCheck, SessionError> {
        let subject = self.check_subject(frame_id).await?;
        let marker = subject.marker(req.marker)?;
        let user = marker.user_mm();
        let robot_name = &subject.frame.robot;
        let robot = self.robot(robot_name)?;
        // A check is a job on the robot: never beside a session or a run.
        let _claim = self.fleet.claim(robot_name).await;
        check_robot_free(self.store, robot_name).await?;
        let (measured, source) = match req.robot_mm {
            Some(mm) => (Vector3::from(mm), CaptureSource::Manual),
            None => (
                robot
                    .backend
                    .capture(BurstSpec::default())
                    .await?
                    .position_mm,
                CaptureSource::Backend,
            ),
        };
        check_position(&marker.name, &measured)?;
        let frame = subject.frame.frame()?;
        let deviation = deviation_in_user_axes(&frame, &user, &measured);
        let deviation_mm = deviation.norm();
        let passed = deviation_mm <= subject.tolerance_mm;
        let id = self
            .store
            .insert_frame_check(NewFrameCheck {
                frame_version_id: frame_id,
                marker: &marker.name,
                user_mm: user.into(),
                robot_mm: measured.into(),
                source,
                deviation_user_mm: deviation.into(),
                deviation_mm,
                tolerance_mm: subject.tolerance_mm,
                passed,
                opened_at: req.opened_at.filter(|t| *t <= Timestamp::now()),
                checked_by: user_id,
            })
            .await?;
        tracing::info!(
            check = id,
            frame_version = frame_id,
            marker = %marker.name,
            deviation_mm,
            passed,
            "frame checked"
        );
        self.store
            .frame_check(id)
            .await?
            .ok_or(SessionError::FrameNotFound(frame_id))
    }

    /// Sets a station's check marker and tolerance (a new setting; the old ones are kept).
    pub async fn set_station_checks(
        &self,
        user_id: i64,
        station: &str,
        settings: StationCheckSettings,
    ) -> Result<(), SessionError> {
        if self.settings.station(station).is_none() {
            return Err(SessionError::UnknownStation(station.into()));
        }
        if let Some(problem) = check_settings_problem(&settings) {
            return Err(SessionError::BadCheckSettings(problem));
        }
        self.store
            .set_station_check_settings(station, &settings, user_id)
            .await?;
        Ok(())
    }
}

/// Measured minus M · u, turned into the user axes (dx, dy, dz), mm.
pub fn deviation_in_user_axes(
    frame: &calib::Frame,
    user: &Vector3<f64>,
    measured: &Vector3<f64>,
) -> Vector3<f64> {
    frame.rotation.transpose() * (measured - frame.to_robot(user))
}

/// A check marker is named like a layout's markers.
const CHECK_MARKER_NAME_MAX: usize = 16;

/// What is wrong with a station's check settings, in words a supervisor can act on.
fn check_settings_problem(settings: &StationCheckSettings) -> Option<String> {
    if let Some(mm) = settings.tolerance_mm
        && !(mm.is_finite() && mm > 0.0 && mm <= 50.0)
    {
        return Some(format!(
            "the tolerance must be a number of mm above 0 and at most 50, not {mm}"
        ));
    }
    let CheckMarker { name, user_mm } = settings.marker.as_ref()?;
    if !crate::text::is_name(name, CHECK_MARKER_NAME_MAX) {
        return Some(format!(
            "the check marker's name {name:?} is not valid: use {}",
            crate::text::name_rule(CHECK_MARKER_NAME_MAX)
        ));
    }
    calib::check_vector(
        &format!("check marker {name} user position"),
        &Vector3::from(*user_mm),
    )
    .err()
    .map(|e| e.to_string())
}
