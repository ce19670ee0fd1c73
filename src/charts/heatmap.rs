//! A value over a rectangle of the plane, cell by cell, with a colour scale and labelled points
//! on it: the expected positioning error over the work area with the markers that hold the
//! frame. The colour scale is given, so maps drawn side by side (one per layout) compare.

use std::ops::Range;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::ChartError;
use super::style::{AXIS_PX, Area, DrawResult, FONT, LABEL_PX, TITLE_PX, check_finite, render};

/// The colour scale from low to high: pale yellow through orange to dark red, so the eye goes
/// to the worst place and black labels stay readable on the good ones.
const RAMP: [RGBColor; 5] = [
    RGBColor(0xff, 0xff, 0xcc),
    RGBColor(0xfe, 0xd9, 0x76),
    RGBColor(0xfd, 0x8d, 0x3c),
    RGBColor(0xe3, 0x1a, 0x1c),
    RGBColor(0x80, 0x00, 0x26),
];
/// Width of the colour scale's strip and its labels, px.
const SCALE_PX: u32 = 190;
/// Steps the colour scale's strip is drawn in.
const SCALE_STEPS: usize = 48;

/// A labelled point on the map (a marker), in the map's coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct MapPoint {
    pub label: String,
    pub x: f64,
    pub y: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct HeatMap {
    pub title: String,
    /// With their unit, e.g. "user X (mm)".
    pub x_label: String,
    pub y_label: String,
    pub x: Range<f64>,
    pub y: Range<f64>,
    /// One row per cell along y (from `y.start` up), one value per cell along x.
    pub values: Vec<Vec<f64>>,
    /// The values the colour scale runs over, and its label with the unit.
    pub scale: Range<f64>,
    pub scale_label: String,
    pub points: Vec<MapPoint>,
}

impl HeatMap {
    pub fn svg(&self) -> Result<String, ChartError> {
        let data = |why: String| ChartError::Data {
            chart: self.title.clone(),
            why,
        };
        let columns = self.values.first().map_or(0, Vec::len);
        if columns == 0 {
            return Err(data("there is nothing to draw: no cells".into()));
        }
        if let Some(row) = self.values.iter().position(|r| r.len() != columns) {
            return Err(data(format!(
                "row {row} has {} cells for {columns} columns",
                self.values[row].len()
            )));
        }
        for (name, value) in [
            ("the x range's start", self.x.start),
            ("the x range's end", self.x.end),
            ("the y range's start", self.y.start),
            ("the y range's end", self.y.end),
            ("the scale's start", self.scale.start),
            ("the scale's end", self.scale.end),
        ] {
            check_finite(&self.title, name, value)?;
        }
        if self.x.is_empty() || self.y.is_empty() || self.scale.start > self.scale.end {
            return Err(data(
                "an empty range: each must run from low to high".into(),
            ));
        }
        for (j, row) in self.values.iter().enumerate() {
            for (i, v) in row.iter().enumerate() {
                check_finite(&self.title, &format!("the cell at column {i}, row {j}"), *v)?;
            }
        }
        for p in &self.points {
            check_finite(&self.title, &format!("{}'s x", p.label), p.x)?;
            check_finite(&self.title, &format!("{}'s y", p.label), p.y)?;
        }
        render(&self.title, |root| self.draw(root))
    }

    /// The scale's colour of `value` (clamped to the scale).
    fn colour_of(&self, value: f64) -> RGBColor {
        let span = self.scale.end - self.scale.start;
        let share = if span > 0.0 {
            ((value - self.scale.start) / span).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let at = share * (RAMP.len() - 1) as f64;
        let low = (at.floor() as usize).min(RAMP.len() - 2);
        let t = at - low as f64;
        let mix = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * t).round() as u8;
        let (a, b) = (RAMP[low], RAMP[low + 1]);
        RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
    }

    fn draw(&self, root: &Area<'_>) -> DrawResult {
        let root = root.titled(&self.title, (FONT, TITLE_PX))?;
        let width = root.dim_in_pixel().0;
        let (map, scale) = root.split_horizontally(width.saturating_sub(SCALE_PX));
        self.draw_map(&map)?;
        self.draw_scale(&scale)
    }

    fn draw_map(&self, area: &Area<'_>) -> DrawResult {
        let mut chart = ChartBuilder::on(area)
            .margin(16)
            .x_label_area_size(56)
            .y_label_area_size(96)
            .build_cartesian_2d(self.x.clone(), self.y.clone())?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style((FONT, LABEL_PX))
            .axis_desc_style((FONT, AXIS_PX))
            .draw()?;
        let rows = self.values.len() as f64;
        let columns = self.values[0].len() as f64;
        let dx = (self.x.end - self.x.start) / columns;
        let dy = (self.y.end - self.y.start) / rows;
        chart.draw_series(self.values.iter().enumerate().flat_map(|(j, row)| {
            let y = self.y.start + j as f64 * dy;
            row.iter().enumerate().map(move |(i, v)| {
                let x = self.x.start + i as f64 * dx;
                Rectangle::new([(x, y), (x + dx, y + dy)], self.colour_of(*v).filled())
            })
        }))?;
        let label = TextStyle::from((FONT, LABEL_PX).into_font().style(FontStyle::Bold))
            .pos(Pos::new(HPos::Center, VPos::Center));
        chart.draw_series(self.points.iter().map(|p| {
            let half = 8 + 7 * p.label.chars().count() as i32;
            EmptyElement::at((p.x, p.y))
                + Circle::new((0, 0), 9, WHITE.filled())
                + Circle::new((0, 0), 9, BLACK.stroke_width(3))
                + Rectangle::new([(-half, -46), (half, -16)], WHITE.mix(0.85).filled())
                + Text::new(p.label.clone(), (0, -31), label.clone())
        }))?;
        Ok(())
    }

    fn draw_scale(&self, area: &Area<'_>) -> DrawResult {
        let span = (self.scale.end - self.scale.start).max(1e-6);
        let top = self.scale.start + span;
        // Enough decimals that neighbouring ticks (about a fifth of the span apart) differ.
        let decimals = (-(span / 5.0).log10()).ceil().clamp(2.0, 4.0) as usize;
        let mut chart = ChartBuilder::on(area)
            .margin_top(16)
            .margin_bottom(72)
            .margin_right(8)
            .y_label_area_size(96)
            .build_cartesian_2d(0.0..1.0, self.scale.start..top)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(&self.scale_label)
            .y_labels(6)
            .y_label_formatter(&|v| format!("{v:.decimals$}"))
            .label_style((FONT, LABEL_PX))
            .axis_desc_style((FONT, AXIS_PX))
            .draw()?;
        let step = span / SCALE_STEPS as f64;
        chart.draw_series((0..SCALE_STEPS).map(|k| {
            let low = self.scale.start + k as f64 * step;
            Rectangle::new(
                [(0.0, low), (1.0, low + step)],
                self.colour_of(low + step / 2.0).filled(),
            )
        }))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> HeatMap {
        HeatMap {
            title: "Expected error".into(),
            x_label: "user X (mm)".into(),
            y_label: "user Y (mm)".into(),
            x: -20.0..220.0,
            y: -20.0..120.0,
            values: vec![vec![0.1, 0.2, 0.3], vec![0.15, 0.25, 0.35]],
            scale: 0.1..0.35,
            scale_label: "expected RP (mm)".into(),
            points: vec![MapPoint {
                label: "P1".into(),
                x: 0.0,
                y: 0.0,
            }],
        }
    }

    #[test]
    fn cells_take_the_scales_colours_from_pale_to_dark() {
        let m = map();
        assert_eq!(m.colour_of(0.1), RAMP[0]);
        assert_eq!(m.colour_of(0.35), RAMP[4]);
        assert_eq!(m.colour_of(9.0), RAMP[4]);
        let svg = m.svg().unwrap();
        assert!(svg.contains("#FFFFCC") || svg.contains("#ffffcc"), "{svg}");
        assert!(svg.contains("P1") && svg.contains("expected RP (mm)"));
    }

    #[test]
    fn ragged_rows_and_empty_ranges_are_refused_with_the_reason() {
        let mut m = map();
        m.values[1].pop();
        assert!(
            m.svg()
                .unwrap_err()
                .to_string()
                .contains("row 1 has 2 cells")
        );
        let mut m = map();
        m.x = 5.0..5.0;
        assert!(m.svg().unwrap_err().to_string().contains("empty range"));
        let mut m = map();
        m.values[0][0] = f64::NAN;
        assert!(m.svg().unwrap_err().to_string().contains("column 0, row 0"));
    }
}
