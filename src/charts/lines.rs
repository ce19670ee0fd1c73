//! Values over a sequence (frame versions) with a threshold line, for drift: a point beyond
//! the threshold is drawn large and red, the "cobot was moved or bumped" flag.

use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::series::LineSeries as Polyline;

use super::ChartError;
use super::axis::{ValueAxis, ValueRange};
use super::style::{
    ALERT, AXIS_PX, Area, Categories, DrawResult, FONT, LABEL_PX, TITLE_PX, check_finite,
    check_series_shape, colour, padded_range, render,
};

#[derive(Clone, Debug, PartialEq)]
pub struct LineSeries {
    pub name: String,
    /// One value per x label.
    pub values: Vec<f64>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Threshold {
    pub value: f64,
    /// E.g. "moved: 1.0 mm".
    pub label: String,
}

#[derive(Clone, Debug, PartialEq)]
pub struct LineChart {
    pub title: String,
    pub x_label: String,
    /// With its unit, e.g. "change from previous version (mm)".
    pub y_label: String,
    /// One label per point, e.g. "v3 2025-01-14".
    pub x_labels: Vec<String>,
    pub series: Vec<LineSeries>,
    pub threshold: Option<Threshold>,
}

impl LineChart {
    /// The chart on a plain value axis.
    pub fn svg(&self) -> Result<String, ChartError> {
        self.svg_on(ValueAxis::Plain)
    }

    /// The chart on this value axis (durations: from 0, ticks in the page's format).
    pub fn svg_on(&self, axis: ValueAxis) -> Result<String, ChartError> {
        check_series_shape(
            &self.title,
            ("x labels", self.x_labels.len()),
            "values",
            self.series
                .iter()
                .map(|s| (s.name.as_str(), s.values.len())),
        )?;
        for s in &self.series {
            for (v, x) in s.values.iter().zip(&self.x_labels) {
                check_finite(&self.title, &format!("{} at {x}", s.name), *v)?;
            }
        }
        if let Some(t) = &self.threshold {
            check_finite(&self.title, "the threshold", t.value)?;
        }
        render(&self.title, |root| self.draw(root, axis))
    }

    fn is_alert(&self, v: f64) -> bool {
        self.threshold.as_ref().is_some_and(|t| v > t.value)
    }

    fn draw(&self, root: &Area<'_>, axis: ValueAxis) -> DrawResult {
        let n = self.x_labels.len();
        let values = self.series.iter().flat_map(|s| s.values.iter().copied());
        let y = ValueRange::new(
            padded_range(
                values
                    .chain(self.threshold.iter().map(|t| t.value))
                    .chain([0.0]),
                0.1 * self.series.len() as f64,
            ),
            axis,
        );
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FONT, TITLE_PX))
            .margin(16)
            .x_label_area_size(56)
            .y_label_area_size(96)
            .build_cartesian_2d(Categories(self.x_labels.clone()), y)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style((FONT, LABEL_PX))
            .axis_desc_style((FONT, AXIS_PX))
            .draw()?;
        if let Some(t) = &self.threshold {
            chart.draw_series(std::iter::once(DashedPathElement::new(
                vec![(0.0, t.value), (n as f64, t.value)],
                10,
                6,
                ALERT.stroke_width(2),
            )))?;
            chart.draw_series(std::iter::once(Text::new(
                t.label.clone(),
                (0.05, t.value),
                (FONT, LABEL_PX).into_font().color(&ALERT),
            )))?;
        }
        for (j, s) in self.series.iter().enumerate() {
            let c = colour(j + 1);
            let points: Vec<(f64, f64)> = s
                .values
                .iter()
                .enumerate()
                .map(|(i, v)| (i as f64 + 0.5, *v))
                .collect();
            chart
                .draw_series(Polyline::new(points.clone(), c.stroke_width(3)))?
                .label(&s.name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                });
            chart.draw_series(points.into_iter().map(|(x, v)| {
                if self.is_alert(v) {
                    Circle::new((x, v), 8, ALERT.filled())
                } else {
                    Circle::new((x, v), 5, c.filled())
                }
            }))?;
        }
        chart
            .configure_series_labels()
            .label_font((FONT, LABEL_PX))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
        Ok(())
    }
}
