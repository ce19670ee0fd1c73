//! What the captures so far tell, before the final fit: the distance check (from two captures
//! on) and the predicted robot position of the remaining markers: from the frame's previous
//! version before and after the first captures, from a fit of this session's own from three.

use nalgebra::Vector3;
use serde::Serialize;

use crate::calib::{self, Frame, Method, PairDistance, Point, Solution};
use crate::layouts::Marker;
use crate::store::CaptureRow;

/// The captured points in layout order, user and robot coordinates side by side.
pub(super) fn points(markers: &[Marker], captures: &[CaptureRow]) -> Vec<Point> {
    markers
        .iter()
        .filter_map(|m| {
            let c = captures.iter().find(|c| c.marker == m.name)?;
            Some(Point {
                name: m.name.clone(),
                user: m.user_mm(),
                robot: Vector3::from(c.robot_mm),
            })
        })
        .collect()
}

/// Where the robot should find a marker that is not captured yet, mm, robot frame.
#[derive(Clone, Debug, Serialize)]
pub struct Prediction {
    pub marker: String,
    pub robot_mm: Vector3<f64>,
    pub by: PredictedBy,
}

/// What a prediction comes from.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "source")]
pub enum PredictedBy {
    /// The best fit through three or more captures of this session.
    Fit,
    /// The active version of the same robot, station and frame name, moved by the mean offset
    /// this session's captures found (the cart was moved, not turned much).
    PreviousFrame { version: i64 },
}

/// In the words of the capture screen: "(predicted from) version 3 of this frame".
impl std::fmt::Display for PredictedBy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PredictedBy::Fit => f.write_str("the fit of the captures so far"),
            PredictedBy::PreviousFrame { version } => write!(f, "version {version} of this frame"),
        }
    }
}

/// The active frame of the same robot, station and frame name, with its version number.
#[derive(Clone, Copy, Debug)]
pub struct PreviousFrame<'a> {
    pub frame: &'a Frame,
    pub version: i64,
}

/// A failed distance check, and the marker to redo when one marker is common to every
/// failing pair (with only two captures, either of the pair may be wrong).
#[derive(Clone, Debug, Serialize)]
pub struct WrongMarker {
    pub failing: Vec<PairDistance>,
    pub suspect: Option<String>,
}

#[derive(Clone, Debug, Serialize)]
pub struct CaptureAnalysis {
    pub distance_check: Vec<PairDistance>,
    pub wrong: Option<WrongMarker>,
    /// The best fit through the captures so far (three or more, not collinear).
    #[serde(skip)]
    pub fit: Option<Solution>,
    pub predictions: Vec<Prediction>,
}

impl CaptureAnalysis {
    pub fn new(
        markers: &[Marker],
        captures: &[CaptureRow],
        limits: &calib::Limits,
        tolerance_mm: f64,
        previous: Option<PreviousFrame<'_>>,
    ) -> Self {
        let points = points(markers, captures);
        let distance_check = calib::distance_check(&points, tolerance_mm);
        let failing: Vec<PairDistance> = distance_check.iter().filter(|p| !p.ok).cloned().collect();
        let wrong = (!failing.is_empty()).then(|| WrongMarker {
            suspect: common_marker(&failing),
            failing,
        });
        let fit = (points.len() >= 3)
            .then(|| calib::solve(Method::BestFit, &points, limits).ok())
            .flatten();
        let predictor = match (&fit, previous) {
            (Some(fit), _) => Some(Predictor::Fit(fit)),
            (None, Some(previous)) => {
                let shift = mean_offset(previous.frame, &points);
                Some(Predictor::Previous(previous, shift))
            }
            (None, None) => None,
        };
        let predictions = predictor
            .map(|predictor| {
                markers
                    .iter()
                    .filter(|m| !captures.iter().any(|c| c.marker == m.name))
                    .map(|m| predictor.predict(m))
                    .collect()
            })
            .unwrap_or_default();
        Self {
            distance_check,
            wrong,
            fit,
            predictions,
        }
    }

    pub fn prediction(&self, marker: &str) -> Option<&Prediction> {
        self.predictions.iter().find(|p| p.marker == marker)
    }
}

/// The map a prediction uses: the session's own fit, or the previous frame moved by `shift`.
enum Predictor<'a> {
    Fit(&'a Solution),
    Previous(PreviousFrame<'a>, Vector3<f64>),
}

impl Predictor<'_> {
    fn predict(&self, marker: &Marker) -> Prediction {
        let user = marker.user_mm();
        let (robot_mm, by) = match self {
            Predictor::Fit(fit) => (fit.to_robot(&user), PredictedBy::Fit),
            Predictor::Previous(previous, shift) => (
                previous.frame.to_robot(&user) + shift,
                PredictedBy::PreviousFrame {
                    version: previous.version,
                },
            ),
        };
        Prediction {
            marker: marker.name.clone(),
            robot_mm,
            by,
        }
    }
}

/// How far this session's captures lie from where the previous frame puts their markers, on
/// average: the move of the cart since. Zero before the first capture.
fn mean_offset(previous: &Frame, points: &[Point]) -> Vector3<f64> {
    if points.is_empty() {
        return Vector3::zeros();
    }
    points
        .iter()
        .map(|p| p.robot - previous.to_robot(&p.user))
        .sum::<Vector3<f64>>()
        / points.len() as f64
}

/// The one marker that every failing pair shares, if there is exactly one and more than one
/// pair fails.
fn common_marker(failing: &[PairDistance]) -> Option<String> {
    if failing.len() < 2 {
        return None;
    }
    let first = &failing[0];
    let shared: Vec<&String> = [&first.a, &first.b]
        .into_iter()
        .filter(|name| failing.iter().all(|p| &p.a == *name || &p.b == *name))
        .collect();
    match shared.as_slice() {
        [one] => Some((*one).clone()),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(a: &str, b: &str) -> PairDistance {
        PairDistance {
            a: a.into(),
            b: b.into(),
            user_mm: 100.0,
            robot_mm: 150.0,
            error_mm: 50.0,
            ok: false,
        }
    }

    #[test]
    fn the_marker_shared_by_all_failing_pairs_is_the_suspect() {
        assert_eq!(
            common_marker(&[pair("P1", "P3"), pair("P2", "P3")]),
            Some("P3".into())
        );
        assert_eq!(common_marker(&[pair("P1", "P2")]), None);
        assert_eq!(common_marker(&[pair("P1", "P2"), pair("P3", "P4")]), None);
    }
}
