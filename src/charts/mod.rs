//! Server-side charts as SVG strings (plotters' SVG backend, no system fonts: text is written
//! as SVG `<text>` and the browser renders it). Pure functions of their data, sized for a
//! 10-inch tablet: large type, thick lines, a 960 × 600 viewport that scales.
//!
//! - [`BoxPlot`]: repeatability per pose, one box per series (reference next to this frame),
//!   as the study's Figures 2–4.
//! - [`BarChart`]: mean ± standard deviation per category (calibration time per method, the
//!   study's Figure 7).
//! - [`LineChart`]: values over frame versions with a threshold (drift), or over weeks.
//! - [`HeatMap`]: a value over the work area with a colour scale and the markers on it (the
//!   expected positioning error before the first capture).
//!
//! Bars and lines draw on a [`ValueAxis`]: plain, or durations from 0 with ticks in the
//! page's own duration format.

mod axis;
mod bars;
mod boxplot;
mod heatmap;
mod lines;
mod style;

pub use axis::ValueAxis;
pub use bars::{Bar, BarChart};
pub use boxplot::{BoxPlot, BoxSeries, repeatability_axis};
pub use heatmap::{HeatMap, MapPoint};
pub use lines::{LineChart, LineSeries, Threshold};

/// Why a chart could not be drawn.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ChartError {
    #[error("chart \"{chart}\": {why}")]
    Data { chart: String, why: String },
    #[error("chart \"{chart}\" could not be drawn: {why}")]
    Drawing { chart: String, why: String },
}
