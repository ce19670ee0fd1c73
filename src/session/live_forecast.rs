//! The forecast again from the fourth capture: the capture noise the line shows ([`noise`]),
//! pooled with what was assumed, through the same first-order model to the expected RP of
//! a frame re-taught over all the session's markers. The capture screen and the session's API
//! view show it after every capture.

use serde::Serialize;

use super::analysis::{self, CaptureAnalysis};
use super::forecast::{noisy, re_taught};
use super::{Context, SessionError};
use crate::calib::error_map;
use crate::calib::noise::{self, NoiseEstimate};
use crate::store::{CalibSession, CaptureRow};

/// What the captures so far say the finished calibration will give.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct LiveForecast {
    /// The captures the estimate is from.
    pub captures: usize,
    /// σ of a capture's height: assumed, observed, and the two pooled, mm.
    pub noise: NoiseEstimate,
    /// Expected RP_all of a frame re-taught over every marker of the session, mm.
    pub rp_all_mm: f64,
    /// `rp_all_mm` over the robot's own repeatability: 1.0 is the physical limit.
    pub ratio_to_reference: f64,
    /// The worst expected RP over the work area (the heat map's), mm: what a station's
    /// target is compared with.
    pub worst_rp_mm: f64,
}

impl Context<'_> {
    /// The forecast from the captures so far; none before four captures, when they do not
    /// yet define a frame, or when the session's robot is no longer configured (an old
    /// session, viewed after the fleet changed).
    pub(super) async fn live_forecast(
        &self,
        session: &CalibSession,
        captures: &[CaptureRow],
        analysis: &CaptureAnalysis,
    ) -> Result<Option<LiveForecast>, SessionError> {
        let (Some(fit), Some(_)) = (&analysis.fit, self.fleet.get(&session.robot)) else {
            return Ok(None);
        };
        // The forecast models touched markers' heights; a landmark errs by its tilt.
        if session.method.landmark().is_some() {
            return Ok(None);
        }
        let points = analysis::points(&session.markers, captures);
        let noise = self.noise(&session.robot).await?;
        let Some(estimate) = noise::estimate(noise.capture_sigma_mm, &fit.frame, &points) else {
            return Ok(None);
        };
        let markers = noisy(&session.markers, estimate.sigma_mm);
        let forecast = re_taught(
            session.method,
            &session.markers,
            &markers,
            noise.robot_sigma_mm,
        )?;
        let map = error_map::error_map(
            session.method,
            &markers,
            noise.robot_sigma_mm,
            self.work_area().await?,
        )?;
        Ok(Some(LiveForecast {
            captures: points.len(),
            noise: estimate,
            rp_all_mm: forecast.rp_all_mm,
            ratio_to_reference: forecast.ratio_to_reference,
            worst_rp_mm: map.max_rp_mm,
        }))
    }
}
