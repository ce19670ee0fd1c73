//! What every chart shares: size, type, colours, the SVG rendering and the value checks.

use plotters::coord::Shift;
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::prelude::*;

use super::ChartError;

/// Viewport, px; the SVG scales to the screen.
pub const SIZE: (u32, u32) = (960, 600);
pub const FONT: &str = "sans-serif";
pub const TITLE_PX: u32 = 32;
/// Tick labels and legend: readable at arm's length on a 10-inch tablet (plotters draws SVG
/// type at 1/1.24 of these sizes, so 24 becomes about 19 px).
pub const LABEL_PX: u32 = 24;
pub const AXIS_PX: u32 = 26;
/// The first colour is a neutral grey, so a reference series put first reads as the baseline.
pub const PALETTE: [RGBColor; 5] = [
    RGBColor(0x7f, 0x7f, 0x7f),
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0x94, 0x67, 0xbd),
];
/// Colour of values beyond a threshold.
pub const ALERT: RGBColor = RGBColor(0xd6, 0x27, 0x28);

pub fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
pub type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// Draws on a fresh white SVG and returns its text.
pub fn render(
    chart: &str,
    draw: impl FnOnce(&Area<'_>) -> DrawResult,
) -> Result<String, ChartError> {
    let failed = |e: &dyn std::fmt::Display| ChartError::Drawing {
        chart: chart.to_string(),
        why: e.to_string(),
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| failed(&e))?;
        draw(&root).map_err(|e| failed(&e))?;
        root.present().map_err(|e| failed(&e))?;
    }
    Ok(svg)
}

/// Refuses a non-finite value, naming it.
pub fn check_finite(chart: &str, what: &str, value: f64) -> Result<(), ChartError> {
    if value.is_finite() {
        return Ok(());
    }
    Err(ChartError::Data {
        chart: chart.to_string(),
        why: format!("{what} is not a finite number ({value})"),
    })
}

/// Refuses a chart with no categories (`categories`, named e.g. "poses") or no series, and a
/// series whose number of `items` is not one per category.
pub fn check_series_shape<'a>(
    chart: &str,
    categories: (&str, usize),
    items: &str,
    series: impl ExactSizeIterator<Item = (&'a str, usize)>,
) -> Result<(), ChartError> {
    let data = |why: String| ChartError::Data {
        chart: chart.to_string(),
        why,
    };
    let (category, count) = categories;
    if count == 0 || series.len() == 0 {
        return Err(data(format!(
            "there is nothing to draw: no {category} or no series"
        )));
    }
    for (name, len) in series {
        if len != count {
            return Err(data(format!(
                "series {name} has {len} {items} for {count} {category}"
            )));
        }
    }
    Ok(())
}

/// A value range covering `values` with some headroom, plus `legend_share` of the span on top
/// so the legend sits above the data; never empty.
pub fn padded_range(values: impl Iterator<Item = f64>, legend_share: f64) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * 0.1).max(hi.abs().max(1e-3) * 0.05);
    let (lo, hi) = (lo - pad, hi + pad);
    lo..(hi + (hi - lo) * legend_share)
}

/// An x axis of named categories: category i spans [i, i + 1] and is labelled at its centre,
/// at most 12 labels so they stay apart on a tablet.
pub struct Categories(pub Vec<String>);

const MAX_LABELS: usize = 12;

impl Ranged for Categories {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let n = self.0.len().max(1) as f64;
        limit.0 + (f64::from(limit.1 - limit.0) * value / n).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            return Vec::new();
        }
        let most = hint.max_num_points().clamp(1, MAX_LABELS);
        let step = self.0.len().div_ceil(most).max(1);
        (0..self.0.len())
            .step_by(step)
            .map(|i| i as f64 + 0.5)
            .collect()
    }

    fn range(&self) -> std::ops::Range<f64> {
        0.0..self.0.len() as f64
    }
}

impl ValueFormatter<f64> for Categories {
    fn format_ext(&self, value: &f64) -> String {
        self.0
            .get(value.floor().max(0.0) as usize)
            .cloned()
            .unwrap_or_default()
    }
}
