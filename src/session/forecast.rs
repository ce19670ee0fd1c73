//! The error before the first capture, for the start screen and the API: the calibration
//! core's first-order forecast ([`prediction`]) with this robot's repeatability (its newest
//! reference run, or its configured value, as the verdict uses) and its touch noise, over the
//! layout's own markers as the check poses of an ISO 9283 run of the re-taught frame, and the
//! expected error over the work area ([`error_map`]) for the heat map: the rectangle all
//! layouts span, so a close layout shows how it extrapolates to the rest of the table.

use nalgebra::Vector3;
use serde::Serialize;

use super::{Context, SessionError, method_for};
use crate::calib::error_map::{self, ErrorMap, WorkArea};
use crate::calib::{Method, prediction};
use crate::layouts::Marker;
use crate::store::CalibSession;

/// What a layout is expected to give on a robot, before any capture.
#[derive(Clone, Debug, Serialize, utoipa::ToSchema)]
pub struct LayoutForecast {
    pub robot: String,
    pub layout: String,
    pub method: Method,
    /// The robot's repeatability the forecast starts from, mm, and where it comes from.
    pub reference_rp_mm: f64,
    pub reference_source: String,
    /// σ of a touch's height the forecast assumes, mm (the robot's `touch_sigma_mm`).
    pub touch_sigma_mm: f64,
    /// Expected RP at each marker of a frame re-taught every cycle, mm, in layout order.
    pub rp_mm: Vec<f64>,
    /// Their RMS, mm.
    pub rp_all_mm: f64,
    /// `rp_all_mm` over the robot's own repeatability: 1.0 is the physical limit.
    pub ratio_to_reference: f64,
    /// The expected RP of a re-taught frame over the work area every layout spans, mm.
    pub map: ErrorMap,
}

impl Context<'_> {
    /// The forecast of `layout` on `robot`.
    pub async fn forecast(
        &self,
        robot: &str,
        layout: &str,
    ) -> Result<LayoutForecast, SessionError> {
        let layout = self.layout(layout).await?;
        let method = method_for(&layout);
        self.forecast_of(robot, &layout.name, method, &layout.markers)
            .await
    }

    /// The forecast of a session's markers on its robot with its method (the placement
    /// screen: the markers as the session started with them).
    pub async fn session_forecast(
        &self,
        session: &CalibSession,
    ) -> Result<LayoutForecast, SessionError> {
        self.forecast_of(
            &session.robot,
            &session.layout_name,
            session.method,
            &session.markers,
        )
        .await
    }

    async fn forecast_of(
        &self,
        robot: &str,
        layout: &str,
        method: Method,
        layout_markers: &[Marker],
    ) -> Result<LayoutForecast, SessionError> {
        let noise = self.noise(robot).await?;
        let markers = noisy(layout_markers, noise.capture_sigma_mm);
        let forecast = re_taught(method, layout_markers, &markers, noise.robot_sigma_mm)?;
        Ok(LayoutForecast {
            robot: robot.to_owned(),
            layout: layout.to_owned(),
            method,
            reference_rp_mm: noise.reference_rp_mm,
            reference_source: noise.reference_source,
            touch_sigma_mm: self.robot(robot)?.settings.touch_sigma_mm,
            rp_mm: forecast.poses.iter().map(|p| p.rp_mm).collect(),
            rp_all_mm: forecast.rp_all_mm,
            ratio_to_reference: forecast.ratio_to_reference,
            map: error_map::error_map(
                method,
                &markers,
                noise.robot_sigma_mm,
                self.work_area().await?,
            )?,
        })
    }

    /// The work area every map is drawn over, so that layouts compare on one table: the
    /// rectangle the markers of every layout (built in and custom) span, with a margin.
    pub(super) async fn work_area(&self) -> Result<WorkArea, SessionError> {
        Ok(self.areas().await?.0)
    }

    /// The work area, and where a marker may be added: the rectangle the markers of every
    /// layout span (the work area without its margin, which the map shows only to say how a
    /// fit extrapolates; the work area itself should no layout have a marker).
    pub(super) async fn areas(&self) -> Result<(WorkArea, WorkArea), SessionError> {
        let users: Vec<Vector3<f64>> = self
            .layouts()
            .await?
            .iter()
            .flat_map(|l| l.markers.iter().map(Marker::user_mm))
            .collect();
        let work = WorkArea::around(&users);
        Ok((work, WorkArea::spanned(&users).unwrap_or(work)))
    }

    /// The noise a forecast on `robot` starts from.
    pub(super) async fn noise(&self, robot: &str) -> Result<Noise, SessionError> {
        let settings = &self.robot(robot)?.settings;
        let (reference_rp_mm, reference_source) = self.reference(robot).await?;
        let robot_sigma_mm = reference_rp_mm / prediction::RP_PER_SIGMA;
        Ok(Noise {
            reference_rp_mm,
            reference_source,
            robot_sigma_mm,
            // A capture scatters as the robot does, plus the touch's own scatter.
            capture_sigma_mm: settings.touch_sigma_mm.hypot(robot_sigma_mm),
        })
    }
}

/// What a forecast on a robot starts from: its repeatability and a capture's scatter, mm.
pub(super) struct Noise {
    pub reference_rp_mm: f64,
    pub reference_source: String,
    /// σ of the robot's own scatter at a pose.
    pub robot_sigma_mm: f64,
    /// σ of a capture's height, as assumed before any capture.
    pub capture_sigma_mm: f64,
}

/// `markers` captured with height σ `sigma_mm` each.
fn noisy(markers: &[Marker], sigma_mm: f64) -> Vec<prediction::NoisyMarker> {
    markers
        .iter()
        .map(|m| prediction::NoisyMarker {
            user: m.user_mm(),
            sigma_mm,
        })
        .collect()
}

/// The forecast of an ISO 9283 run of a frame re-taught over `captured`, checked at the
/// layout's own markers.
pub(super) fn re_taught(
    method: Method,
    layout_markers: &[Marker],
    captured: &[prediction::NoisyMarker],
    robot_sigma_mm: f64,
) -> Result<prediction::Forecast, SessionError> {
    let checks: Vec<prediction::CheckPose> = layout_markers
        .iter()
        .map(|m| prediction::CheckPose {
            user: m.user_mm(),
            robot_sigma_mm,
        })
        .collect();
    Ok(prediction::forecast(method, captured, &checks, 0.0)?)
}
