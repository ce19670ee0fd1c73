//! The value (y) axis: what range it spans and where its ticks go and how they read. A plain
//! axis is plotters' own; a duration axis starts at 0 (a duration is never negative), ticks
//! at whole seconds, minutes or hours, written by the page's duration format so the chart
//! reads as the tables beside it.

use std::ops::Range;

use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;

/// What a chart's values are, which decides its value axis.
#[derive(Clone, Copy, Debug)]
pub enum ValueAxis {
    /// Lengths, ratios and the like: the range covers the data, padded, and ticks read as
    /// plain numbers.
    Plain,
    /// Durations in seconds: from 0 up, ticks at round durations, written by this format
    /// (e.g. `m:ss`).
    Seconds(fn(f64) -> String),
}

/// Tick spacings of a duration axis, seconds: round to a reader of clocks.
const DURATION_STEPS: [f64; 16] = [
    1.0, 2.0, 5.0, 10.0, 15.0, 20.0, 30.0, 60.0, 120.0, 300.0, 600.0, 900.0, 1800.0, 3600.0,
    7200.0, 18000.0,
];

/// A value axis over a range.
pub struct ValueRange {
    range: Range<f64>,
    axis: ValueAxis,
}

impl ValueRange {
    /// `range` as it would be drawn plain; a duration axis starts it at 0 instead of below.
    pub fn new(range: Range<f64>, axis: ValueAxis) -> Self {
        let range = match axis {
            ValueAxis::Plain => range,
            ValueAxis::Seconds(_) => 0.0..range.end.max(1.0),
        };
        Self { range, axis }
    }

    /// The lowest value drawn: where a bar or an error bar that would go lower stops.
    pub fn floor(&self) -> f64 {
        self.range.start
    }

    fn duration_ticks(&self, most: usize) -> Vec<f64> {
        let Range { start, end } = self.range;
        let most = most.max(2) as f64;
        let step = DURATION_STEPS
            .into_iter()
            .find(|step| (end - start) / step < most)
            .unwrap_or_else(|| ((end - start) / most / 3600.0).ceil() * 3600.0);
        let first = (start / step).ceil() as i64;
        let last = (end / step).floor() as i64;
        (first..=last).map(|i| i as f64 * step).collect()
    }
}

impl Ranged for ValueRange {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        RangedCoordf64::from(self.range.clone()).map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        match self.axis {
            ValueAxis::Plain => RangedCoordf64::from(self.range.clone()).key_points(hint),
            ValueAxis::Seconds(_) if hint.weight().allow_light_points() => Vec::new(),
            ValueAxis::Seconds(_) => self.duration_ticks(hint.max_num_points()),
        }
    }

    fn range(&self) -> Range<f64> {
        self.range.clone()
    }
}

impl ValueFormatter<f64> for ValueRange {
    fn format_ext(&self, value: &f64) -> String {
        match self.axis {
            ValueAxis::Plain => <RangedCoordf64 as ValueFormatter<f64>>::format(value),
            ValueAxis::Seconds(format) => format(*value),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m_ss(seconds: f64) -> String {
        let s = seconds.round() as i64;
        format!("{}:{:02}", s / 60, s % 60)
    }

    #[test]
    fn a_duration_axis_starts_at_zero_and_ticks_at_round_durations() {
        // The range a plain axis would take for values 95 s to 410 s, padded below zero.
        let axis = ValueRange::new(-40.0..470.0, ValueAxis::Seconds(m_ss));
        assert_eq!(axis.floor(), 0.0);
        let ticks = axis.duration_ticks(10);
        assert_eq!(ticks.first(), Some(&0.0));
        assert!(
            ticks.iter().all(|t| *t >= 0.0 && t % 60.0 == 0.0),
            "{ticks:?}"
        );
        let labels: Vec<String> = ticks.iter().map(|t| axis.format_ext(t)).collect();
        assert_eq!(
            labels,
            [
                "0:00", "1:00", "2:00", "3:00", "4:00", "5:00", "6:00", "7:00"
            ]
        );
    }

    #[test]
    fn a_duration_axis_of_short_or_long_times_keeps_a_few_ticks() {
        let short = ValueRange::new(-2.0..9.0, ValueAxis::Seconds(m_ss)).duration_ticks(10);
        assert_eq!(short, [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
        let day = ValueRange::new(0.0..86_400.0, ValueAxis::Seconds(m_ss)).duration_ticks(10);
        assert!((2..=10).contains(&day.len()), "{day:?}");
        // Nothing to show yet: still an axis from 0.
        let empty = ValueRange::new(-1.0..0.0, ValueAxis::Seconds(m_ss));
        assert_eq!(empty.range(), 0.0..1.0);
    }

    #[test]
    fn a_plain_axis_is_left_as_it_is() {
        let axis = ValueRange::new(-0.2..1.8, ValueAxis::Plain);
        assert_eq!(axis.floor(), -0.2);
        assert_eq!(axis.format_ext(&0.5), "0.5");
    }
}
