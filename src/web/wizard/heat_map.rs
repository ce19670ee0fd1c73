//! The heat map of a forecast, for the Start and placement screens: the expected RP of a
//! re-taught frame over the work area, with the markers that hold it.

use std::ops::Range;

use crate::charts::{HeatMap, MapPoint};
use crate::gateway::{WebError, WebResult};
use crate::layouts::Marker;
use crate::session::LayoutForecast;

/// The colour scale that covers every one of `forecasts`, mm, so maps side by side compare.
pub fn shared_scale<'a>(forecasts: impl Iterator<Item = &'a LayoutForecast>) -> Range<f64> {
    forecasts.fold(f64::INFINITY..f64::NEG_INFINITY, |scale, f| {
        scale.start.min(f.map.min_rp_mm)..scale.end.max(f.map.max_rp_mm)
    })
}

/// The SVG of `forecast`'s map with `markers` on it, coloured over `scale` (mm).
pub fn svg(forecast: &LayoutForecast, markers: &[Marker], scale: Range<f64>) -> WebResult<String> {
    let area = &forecast.map.area;
    HeatMap {
        title: format!("Expected error over the table · {}", forecast.layout),
        x_label: "user X (mm)".into(),
        y_label: "user Y (mm)".into(),
        x: area.x_min_mm..area.x_max_mm,
        y: area.y_min_mm..area.y_max_mm,
        values: forecast.map.rp_mm.clone(),
        scale,
        scale_label: "expected RP (mm)".into(),
        points: markers
            .iter()
            .map(|m| MapPoint {
                label: m.name.clone(),
                x: m.x,
                y: m.y,
            })
            .collect(),
    }
    .svg()
    .map_err(|e| WebError::internal(format!("heat map: {e}")))
}
