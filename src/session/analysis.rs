//! What the captures so far tell, before the final fit: the distance check (from two captures
//! on) and the predicted robot position of the remaining markers (from three on).

use nalgebra::Vector3;
use serde::Serialize;

use crate::calib::{self, Method, PairDistance, Point, Solution};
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
        let predictions = fit
            .as_ref()
            .map(|fit| {
                markers
                    .iter()
                    .filter(|m| !captures.iter().any(|c| c.marker == m.name))
                    .map(|m| Prediction {
                        marker: m.name.clone(),
                        robot_mm: fit.to_robot(&m.user_mm()),
                    })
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
