//! Bars with error bars: mean ± one standard deviation per category (calibration time per
//! method, the study's Figure 7).

use plotters::prelude::*;

use super::ChartError;
use super::axis::{ValueAxis, ValueRange};
use super::style::{
    AXIS_PX, Area, Categories, DrawResult, FONT, LABEL_PX, TITLE_PX, check_finite, colour, render,
};

#[derive(Clone, Debug, PartialEq)]
pub struct Bar {
    pub label: String,
    pub mean: f64,
    /// Standard deviation, in the unit of `mean`; 0 draws no error bar.
    pub sd: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct BarChart {
    pub title: String,
    /// The categories' axis, e.g. "method".
    pub x_label: String,
    /// With its unit, e.g. "calibration time (m:ss)".
    pub y_label: String,
    pub bars: Vec<Bar>,
}

impl BarChart {
    /// The chart on a plain value axis.
    pub fn svg(&self) -> Result<String, ChartError> {
        self.svg_on(ValueAxis::Plain)
    }

    /// The chart on this value axis (durations: from 0, ticks in the page's format; an error
    /// bar stops at 0).
    pub fn svg_on(&self, axis: ValueAxis) -> Result<String, ChartError> {
        if self.bars.is_empty() {
            return Err(ChartError::Data {
                chart: self.title.clone(),
                why: "there is nothing to draw: no bars".into(),
            });
        }
        for b in &self.bars {
            check_finite(&self.title, &format!("the mean of {}", b.label), b.mean)?;
            check_finite(&self.title, &format!("the spread of {}", b.label), b.sd)?;
        }
        render(&self.title, |root| self.draw(root, axis))
    }

    fn draw(&self, root: &Area<'_>, axis: ValueAxis) -> DrawResult {
        let top = self
            .bars
            .iter()
            .map(|b| b.mean + b.sd.abs())
            .fold(0.0, f64::max);
        let low = self.bars.iter().map(|b| b.mean).fold(0.0, f64::min);
        let y = ValueRange::new(low..(top * 1.15).max(low + 1e-9), axis);
        let floor = y.floor();
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FONT, TITLE_PX))
            .margin(16)
            .x_label_area_size(56)
            .y_label_area_size(96)
            .build_cartesian_2d(
                Categories(self.bars.iter().map(|b| b.label.clone()).collect()),
                y,
            )?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style((FONT, LABEL_PX))
            .axis_desc_style((FONT, AXIS_PX))
            .draw()?;
        chart.draw_series(self.bars.iter().enumerate().map(|(i, b)| {
            let x = i as f64;
            Rectangle::new([(x + 0.2, 0.0), (x + 0.8, b.mean)], colour(1).filled())
        }))?;
        for (i, b) in self.bars.iter().enumerate().filter(|(_, b)| b.sd != 0.0) {
            let (x, sd) = (i as f64 + 0.5, b.sd.abs());
            let bottom = (b.mean - sd).max(floor);
            let cap = |y: f64| {
                PathElement::new(vec![(x - 0.08, y), (x + 0.08, y)], BLACK.stroke_width(2))
            };
            chart.draw_series([
                PathElement::new(vec![(x, bottom), (x, b.mean + sd)], BLACK.stroke_width(2)),
                cap(bottom),
                cap(b.mean + sd),
            ])?;
        }
        Ok(())
    }
}
