//! Box plots of repeatability per pose, several series side by side (the study's Figures 2–4):
//! box from q1 to q3, median solid, mean dashed, whiskers at 1.5 IQR, outliers as dots. The
//! statistics come from the calibration core's [`BoxStats`].

use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::ChartError;
use super::style::{
    AXIS_PX, Categories, DrawResult, FONT, LABEL_PX, TITLE_PX, check_finite, check_series_shape,
    colour, padded_range, render,
};
use crate::calib::box_stats::BoxStats;
use crate::iso9283::{Measurement, RunResult};

/// One series (e.g. "reference", "this frame"): a box per pose, in the chart's pose order.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxSeries {
    pub name: String,
    pub boxes: Vec<BoxStats>,
}

impl BoxSeries {
    /// The boxes of a run, in its pose order.
    pub fn of_run(name: impl Into<String>, run: &RunResult) -> Self {
        Self {
            name: name.into(),
            boxes: run
                .poses
                .iter()
                .map(|p| p.repeatability.box_stats.clone())
                .collect(),
        }
    }
}

/// What a run's boxes show, as the y-axis label.
pub fn repeatability_axis(measurement: Measurement) -> &'static str {
    match measurement {
        Measurement::Probe1d => "probe reading (mm)",
        Measurement::External3d => "distance from the mean position (mm)",
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct BoxPlot {
    pub title: String,
    /// With its unit, e.g. "probe reading (mm)".
    pub y_label: String,
    pub poses: Vec<String>,
    /// The first series is drawn grey: put the reference first.
    pub series: Vec<BoxSeries>,
}

/// Share of a pose's slot taken by its boxes.
const GROUP_WIDTH: f64 = 0.8;

impl BoxPlot {
    pub fn svg(&self) -> Result<String, ChartError> {
        self.check()?;
        let values = self
            .series
            .iter()
            .flat_map(|s| s.boxes.iter())
            .flat_map(|b| {
                [b.whisker_low, b.whisker_high, b.mean]
                    .into_iter()
                    .chain(b.outliers.iter().copied())
            });
        // Four legend rows: median, mean and the series.
        let y = padded_range(values, 0.45);
        render(&self.title, |root| self.draw(root, y))
    }

    fn check(&self) -> Result<(), ChartError> {
        check_series_shape(
            &self.title,
            ("poses", self.poses.len()),
            "boxes",
            self.series.iter().map(|s| (s.name.as_str(), s.boxes.len())),
        )?;
        for s in &self.series {
            for (b, pose) in s.boxes.iter().zip(&self.poses) {
                let named = [b.q1, b.q3, b.median, b.mean, b.whisker_low, b.whisker_high];
                for v in named.iter().chain(&b.outliers) {
                    check_finite(&self.title, &format!("{} at {pose}", s.name), *v)?;
                }
            }
        }
        Ok(())
    }

    fn draw(&self, root: &super::style::Area<'_>, y: std::ops::Range<f64>) -> DrawResult {
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FONT, TITLE_PX))
            .margin(16)
            .x_label_area_size(56)
            .y_label_area_size(96)
            .build_cartesian_2d(Categories(self.poses.clone()), y)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_desc("pose")
            .y_desc(&self.y_label)
            .label_style((FONT, LABEL_PX))
            .axis_desc_style((FONT, AXIS_PX))
            .y_label_formatter(&|v| format!("{v:.2}"))
            .draw()?;

        let width = GROUP_WIDTH / self.series.len() as f64;
        for (j, s) in self.series.iter().enumerate() {
            let c = colour(j);
            let centre = |i: usize| i as f64 + (1.0 - GROUP_WIDTH) / 2.0 + width * (j as f64 + 0.5);
            let half = width * 0.4;
            chart
                .draw_series(s.boxes.iter().enumerate().map(|(i, b)| {
                    let x = centre(i);
                    Rectangle::new([(x - half, b.q1), (x + half, b.q3)], c.mix(0.35).filled())
                }))?
                .label(&s.name)
                .legend(move |(x, y)| Rectangle::new([(x, y - 8), (x + 20, y + 8)], c.filled()));
            for (i, b) in s.boxes.iter().enumerate() {
                let x = centre(i);
                let line = |y: f64, w: f64| vec![(x - w, y), (x + w, y)];
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(x - half, b.q1), (x + half, b.q3)],
                    c.stroke_width(2),
                )))?;
                chart.draw_series([
                    PathElement::new(vec![(x, b.q3), (x, b.whisker_high)], c.stroke_width(2)),
                    PathElement::new(vec![(x, b.whisker_low), (x, b.q1)], c.stroke_width(2)),
                    PathElement::new(line(b.whisker_high, half / 2.0), c.stroke_width(2)),
                    PathElement::new(line(b.whisker_low, half / 2.0), c.stroke_width(2)),
                    PathElement::new(line(b.median, half), BLACK.stroke_width(3)),
                ])?;
                chart.draw_series(std::iter::once(DashedPathElement::new(
                    line(b.mean, half),
                    6,
                    4,
                    BLACK.stroke_width(2),
                )))?;
                chart.draw_series(
                    b.outliers
                        .iter()
                        .map(|v| Circle::new((x, *v), 4, c.filled())),
                )?;
            }
        }
        // The key to the lines, once for all series.
        chart
            .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())?
            .label("median")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(3)));
        chart
            .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())?
            .label("mean (dashed)")
            .legend(|(x, y)| {
                DashedPathElement::new(vec![(x, y), (x + 20, y)], 6, 4, BLACK.stroke_width(2))
            });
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
