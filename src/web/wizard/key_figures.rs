//! The figures an operator decides by, shown large on the result and done screens
//! (`templates/key_figures.html`): the verdict's expected positioning error, its ratio to the
//! robot's repeatability, and the fit's RMS residual.

use super::super::pages::mm;
use crate::session::SessionResult;

pub struct KeyFigure {
    pub label: &'static str,
    pub value: String,
    pub unit: &'static str,
    pub testid: &'static str,
}

/// The figures of a result. None where the verdict has no expected error to judge by (three
/// points fit exactly, so their RMS of about 0 mm would read as a perfect frame).
pub fn key_figures(result: &SessionResult) -> Vec<KeyFigure> {
    let verdict = &result.verdict;
    let Some(expected) = verdict.expected_error_mm else {
        return Vec::new();
    };
    let mut figures = vec![KeyFigure {
        label: "Expected positioning error",
        value: mm(expected),
        unit: "mm",
        testid: "key-expected-error",
    }];
    if let Some(ratio) = verdict.ratio {
        figures.push(KeyFigure {
            label: "Ratio to the robot's repeatability",
            value: format!("{ratio:.1}"),
            unit: "×",
            testid: "key-ratio",
        });
    }
    figures.push(KeyFigure {
        label: "RMS residual",
        value: mm(result.solution.quality.rms_mm),
        unit: "mm",
        testid: "key-rms",
    });
    figures
}
