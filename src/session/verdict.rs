//! The verdict in plain words. The figure is the expected positioning error (leave-one-out RMS,
//! else the residual RMS) relative to the robot's reference repeatability: the frame cannot do
//! better than the robot repeats. A frame exact by construction ([`Evidence::Exact`]: three
//! points) has no such figure; only the distance check speaks for it.

use serde::{Deserialize, Serialize};

use super::CaptureAnalysis;
use crate::calib::{self, Evidence, Method, Solution};
use crate::config::Thresholds;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Level {
    Green,
    Amber,
    Red,
}

impl Level {
    pub fn as_str(self) -> &'static str {
        match self {
            Level::Green => "green",
            Level::Amber => "amber",
            Level::Red => "red",
        }
    }
}

/// Stored with each fit and with the accepted frame version (JSON), as the operator saw it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Verdict {
    pub level: Level,
    pub headline: String,
    pub explanation: String,
    /// Expected positioning error, mm.
    pub expected_error_mm: Option<f64>,
    /// `expected_error_mm` / reference RP.
    pub ratio: Option<f64>,
}

impl Verdict {
    pub fn new(
        solution: &Solution,
        analysis: &CaptureAnalysis,
        reference_rp_mm: f64,
        thresholds: &Thresholds,
    ) -> Self {
        let quality = &solution.quality;
        if let Some(wrong) = &analysis.wrong {
            let pair = &wrong.failing[0];
            let redo = wrong
                .suspect
                .as_ref()
                .map_or(format!("{} or {}", pair.a, pair.b), Clone::clone);
            return Self {
                level: Level::Red,
                headline: "Do not use: a marker was probably touched wrong".into(),
                explanation: format!(
                    "The distance {}–{} is {:.2} mm on the table but {:.2} mm at the robot \
                     ({:.2} mm off). Recapture {redo}.",
                    pair.a, pair.b, pair.user_mm, pair.robot_mm, pair.error_mm
                ),
                expected_error_mm: None,
                ratio: None,
            };
        }
        let points = quality.residuals_mm.len();
        let evidence = Evidence::of(solution.method, points);
        if solution.method == Method::SingleLandmark {
            return Self {
                level: Level::Amber,
                headline: "Usable, but nothing checks this frame".into(),
                explanation: "One landmark's detected pose is the frame: nothing checks it, and \
                    its tilt acts through the lever arm, so the error grows with the distance \
                    from the landmark (the study's RPS: 1.42 mm in z, against 0.33 mm with three \
                    touched points). Verify it, or use four landmarks for a fitted frame."
                    .into(),
                expected_error_mm: None,
                ratio: None,
            };
        }
        if let Some(note) = evidence.note(points) {
            let mismatch_mm = analysis
                .distance_check
                .iter()
                .map(|p| p.error_mm)
                .fold(0.0, f64::max);
            return Self {
                level: Level::Amber,
                headline: "Usable, but nothing checks this frame".into(),
                explanation: format!(
                    "The touches agree with the layout's distances within {mismatch_mm:.2} mm \
                     (tolerance {:.2} mm). {note} The study measured 0.33 mm with three \
                     points against 0.12 mm with five.",
                    thresholds.distance_tolerance_mm
                ),
                expected_error_mm: None,
                ratio: None,
            };
        }
        let expected = quality
            .loo_mm
            .as_ref()
            .map(|loo| loo.iter().flatten().copied().collect::<Vec<f64>>())
            .filter(|loo| !loo.is_empty())
            .map_or(quality.rms_mm, |loo| calib::rms(&loo));
        let ratio = expected / reference_rp_mm;
        let figures = format!(
            "Expected positioning error {expected:.2} mm, {ratio:.1} × the robot's own \
             repeatability ({reference_rp_mm:.2} mm)."
        );
        let outlier = quality.outlier.as_ref().map(|o| o.name.clone());
        let (level, headline, advice) = if ratio > thresholds.amber_ratio {
            (
                Level::Red,
                "Do not use: the frame is not accurate enough",
                "Check that the markers are fixed and clean, then recapture the worst points.",
            )
        } else if ratio > thresholds.green_ratio || outlier.is_some() {
            // Advice names the point (the result screen puts its Recapture button beside it),
            // or is not given: no outlier, no guess at which point to redo.
            let advice = if outlier.is_some() {
                "Recapturing it may improve the frame."
            } else {
                ""
            };
            (Level::Amber, "Usable, with care", advice)
        } else {
            (Level::Green, "Good frame", "Accept it.")
        };
        let outlier_note = outlier
            .map(|name| format!(" {name} stands out from the others."))
            .unwrap_or_default();
        Self {
            level,
            headline: headline.into(),
            explanation: format!("{figures}{outlier_note} {advice}")
                .trim_end()
                .to_owned(),
            expected_error_mm: Some(expected),
            ratio: Some(ratio),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calib::{Limits, Point, solve};

    /// A five-point fit with P5 lifted by `lift_mm`; the others exact.
    fn verdict_with(lift_mm: f64, noise_mm: f64) -> (Verdict, Option<String>) {
        let user = [
            ("P1", [0.0, 0.0, 0.0]),
            ("P2", [200.0, 0.0, 0.0]),
            ("P3", [200.0, 150.0, 0.0]),
            ("P4", [0.0, 150.0, 0.0]),
            ("P5", [100.0, 75.0, 0.0]),
        ];
        let points: Vec<Point> = user
            .iter()
            .enumerate()
            .map(|(i, (name, u))| {
                let wobble = if i % 2 == 0 { noise_mm } else { -noise_mm };
                let lift = if *name == "P5" { lift_mm } else { 0.0 };
                Point::new(
                    *name,
                    *u,
                    [u[0] + 300.0 + wobble, u[1] - 200.0, u[2] + 20.0 + lift],
                )
            })
            .collect();
        let solution = solve(Method::BestFit, &points, &Limits::default()).unwrap();
        let analysis = CaptureAnalysis {
            distance_check: Vec::new(),
            wrong: None,
            fit: None,
            predictions: Vec::new(),
        };
        let outlier = solution.quality.outlier.as_ref().map(|o| o.name.clone());
        (
            Verdict::new(&solution, &analysis, 0.08, &Thresholds::default()),
            outlier,
        )
    }

    #[test]
    fn amber_advice_names_the_point_or_is_not_given() {
        let (spread, outlier) = verdict_with(0.0, 0.12);
        assert_eq!(spread.level, Level::Amber, "{spread:?}");
        assert_eq!(outlier, None);
        assert!(!spread.explanation.contains("ecaptur"), "{spread:?}");
        for lift_mm in [0.1, 0.2, 0.3, 0.5] {
            let (verdict, outlier) = verdict_with(lift_mm, 0.01);
            let advised = verdict.explanation.contains("Recapturing it");
            assert_eq!(advised, outlier.is_some(), "{lift_mm} mm: {verdict:?}");
            if let Some(name) = outlier {
                assert!(verdict.explanation.contains(&name), "{verdict:?}");
            }
        }
    }
}
