//! A station's required positioning accuracy over its work area (the worst expected RP of a
//! re-taught frame on its heat map, mm), set by a supervisor, and what the wizard says about
//! it: at placement, whether this layout reaches it and which layouts do with the fewest
//! touches; from the fourth capture, whether the captures so far say it will be reached.

use serde::Serialize;

use super::{Context, LayoutForecast, SessionError};
use crate::store::{CalibSession, StationTarget};

/// The largest target a supervisor may set, mm: beyond it any frame would do.
pub const TARGET_MAX_MM: f64 = 50.0;

/// Whether one layout reaches the target with one touch per marker.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct LayoutReach {
    pub layout: String,
    pub touches: usize,
    /// The worst expected RP over the work area, mm.
    pub worst_rp_mm: f64,
    pub reaches: bool,
}

impl LayoutReach {
    fn of(forecast: &LayoutForecast, touches: usize, target_mm: f64) -> Self {
        Self {
            layout: forecast.layout.clone(),
            touches,
            worst_rp_mm: forecast.map.max_rp_mm,
            reaches: forecast.map.max_rp_mm <= target_mm,
        }
    }
}

/// The placement screen's advice for a station's target.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetAdvice {
    pub target_mm: f64,
    pub this_layout: LayoutReach,
    /// The layouts that reach it, fewest touches first (then the smaller worst error).
    pub reaching: Vec<LayoutReach>,
}

impl Context<'_> {
    /// The target in force at `station`; `None` when none is set (or it was cleared).
    pub async fn station_target(
        &self,
        station: &str,
    ) -> Result<Option<StationTarget>, SessionError> {
        if self.settings.station(station).is_none() {
            return Err(SessionError::UnknownStation(station.into()));
        }
        Ok(self.store.station_target(station).await?)
    }

    /// Sets (or, with `None`, clears) a station's target; the old ones are kept.
    pub async fn set_station_target(
        &self,
        user_id: i64,
        station: &str,
        accuracy_mm: Option<f64>,
    ) -> Result<StationTarget, SessionError> {
        if self.settings.station(station).is_none() {
            return Err(SessionError::UnknownStation(station.into()));
        }
        if let Some(mm) = accuracy_mm
            && !(mm.is_finite() && mm > 0.0 && mm <= TARGET_MAX_MM)
        {
            return Err(SessionError::BadTarget(format!(
                "the accuracy must be a number of mm above 0 and at most {TARGET_MAX_MM}, not {mm}"
            )));
        }
        self.store
            .set_station_target(station, accuracy_mm, user_id)
            .await?;
        self.store
            .station_target(station)
            .await?
            .ok_or_else(|| SessionError::UnknownStation(station.into()))
    }

    /// What the placement screen says about the session's station target; `None` without a
    /// target.
    pub async fn target_advice(
        &self,
        session: &CalibSession,
        this: &LayoutForecast,
    ) -> Result<Option<TargetAdvice>, SessionError> {
        let Some(target_mm) = self
            .station_target(&session.station)
            .await?
            .and_then(|t| t.accuracy_mm)
        else {
            return Ok(None);
        };
        let mut reaching = Vec::new();
        for layout in self.layouts().await? {
            // A layout the forecast cannot judge (no spread) reaches nothing.
            let forecast = match self.forecast(&session.robot, &layout.name).await {
                Ok(forecast) => forecast,
                Err(SessionError::Calib(_)) => continue,
                Err(other) => return Err(other),
            };
            let reach = LayoutReach::of(&forecast, layout.markers.len(), target_mm);
            if reach.reaches {
                reaching.push(reach);
            }
        }
        reaching.sort_by(|a, b| {
            (a.touches, a.worst_rp_mm)
                .partial_cmp(&(b.touches, b.worst_rp_mm))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        Ok(Some(TargetAdvice {
            target_mm,
            this_layout: LayoutReach::of(this, session.markers.len(), target_mm),
            reaching,
        }))
    }
}
