//! The forecast again from the fourth capture: the capture noise the line shows ([`noise`]),
//! pooled with what was assumed, through the same first-order model to the expected RP of
//! a frame re-taught over all the session's markers. The capture screen and the session's API
//! view show it after every capture.

use serde::Serialize;

use super::forecast::re_taught;
use super::touches::{count_of, touch_points};
use super::{Context, SessionError};
use crate::calib::noise::{self, NoiseEstimate};
use crate::calib::touches::{noisy_touches, solve_touched};
use crate::calib::{Method, error_map};
use crate::store::{CalibSession, CaptureRow};

/// What the captures so far say the finished calibration will give.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct LiveForecast {
    /// The touches the estimate is from (a marker touched again counts each touch).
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
        touches: &[CaptureRow],
    ) -> Result<Option<LiveForecast>, SessionError> {
        // The forecast models touched markers' heights; a landmark errs by its tilt.
        if self.fleet.get(&session.robot).is_none() || session.method.landmark().is_some() {
            return Ok(None);
        }
        let points = touch_points(&session.markers, touches);
        // The best fit through every touch, whatever the session's method (as predictions).
        let Ok(fit) = solve_touched(Method::BestFit, &points, &self.limits()) else {
            return Ok(None);
        };
        let noise = self.noise(&session.robot).await?;
        let Some(estimate) = noise::estimate(noise.capture_sigma_mm, &fit.frame, &points) else {
            return Ok(None);
        };
        // Every marker with the touches it has, at least one: the calibration once finished.
        let plan: Vec<_> = session
            .markers
            .iter()
            .map(|m| (m.user_mm(), count_of(touches, &m.name).max(1)))
            .collect();
        let markers = noisy_touches(session.method, &plan, estimate.sigma_mm);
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
