//! A session's captures replayed in the order they were taken: which ones of each marker the
//! session used and which a later recapture superseded (a touch again adds to them), and whether the distance check failed
//! right after each one. Replayed with the same pure check the capture screen runs
//! ([`calib::distance_check`]), so nothing about it needs storing.

use nalgebra::Vector3;

use crate::calib::{self, PairDistance, Point};
use crate::kinds::Timestamp;
use crate::layouts::Marker;
use crate::store::CaptureRecord;

/// What became of one capture.
#[derive(Clone, Debug, PartialEq)]
pub struct CaptureFate {
    /// The later recapture of the same marker that replaced it (id, time); none: it is used
    /// (alone, or with the touches added to it).
    pub superseded_by: Option<(i64, Timestamp)>,
    /// The pairs that failed the distance check right after this capture, among the captures
    /// standing then; empty when it passed.
    pub failing: Vec<PairDistance>,
}

/// One fate per capture, in the order of `captures` (oldest first, as the store lists them).
pub fn replay(
    markers: &[Marker],
    captures: &[CaptureRecord],
    tolerance_mm: f64,
) -> Vec<CaptureFate> {
    let mut standing: Vec<&CaptureRecord> = Vec::with_capacity(markers.len());
    captures
        .iter()
        .enumerate()
        .map(|(i, capture)| {
            if !capture.adds {
                standing.retain(|c| c.marker != capture.marker);
            }
            standing.push(capture);
            // Each marker at the mean of its standing touches, as the fit takes it.
            let points: Vec<Point> = markers
                .iter()
                .filter_map(|m| {
                    let touches: Vec<Vector3<f64>> = standing
                        .iter()
                        .filter(|c| c.marker == m.name)
                        .map(|c| Vector3::from(c.robot_mm))
                        .collect();
                    (!touches.is_empty()).then(|| Point {
                        name: m.name.clone(),
                        user: m.user_mm(),
                        robot: touches.iter().sum::<Vector3<f64>>() / touches.len() as f64,
                    })
                })
                .collect();
            CaptureFate {
                superseded_by: captures[i + 1..]
                    .iter()
                    .find(|later| later.marker == capture.marker && !later.adds)
                    .map(|later| (later.id, later.captured_at)),
                failing: calib::distance_check(&points, tolerance_mm)
                    .into_iter()
                    .filter(|pair| !pair.ok)
                    .collect(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinds::CaptureSource;

    fn marker(name: &str, x: f64, y: f64) -> Marker {
        Marker {
            name: name.into(),
            x,
            y,
            z: 0.0,
        }
    }

    fn capture(id: i64, marker: &str, robot_mm: [f64; 3]) -> CaptureRecord {
        CaptureRecord {
            id,
            marker: marker.into(),
            robot_mm,
            spread_mm: None,
            burst_json: None,
            source: CaptureSource::Manual,
            captured_by: "op".into(),
            captured_at: format!("2025-01-31T10:0{id}:00.000Z").parse().unwrap(),
            adds: false,
        }
    }

    #[test]
    fn a_touch_again_is_used_with_the_touch_it_adds_to() {
        let markers = [
            marker("P1", 0.0, 0.0),
            marker("P2", 200.0, 0.0),
            marker("P3", 0.0, 150.0),
        ];
        let again = CaptureRecord {
            adds: true,
            ..capture(4, "P1", [500.0, 0.0, 0.4])
        };
        let fates = replay(
            &markers,
            &[
                capture(1, "P1", [500.0, 0.0, 0.0]),
                capture(2, "P2", [700.0, 0.0, 0.0]),
                capture(3, "P3", [500.0, 150.0, 0.0]),
                again,
                capture(5, "P2", [700.0, 0.0, 0.1]),
            ],
            1.0,
        );
        let superseded: Vec<Option<i64>> = fates
            .iter()
            .map(|f| f.superseded_by.map(|(id, _)| id))
            .collect();
        // P1's first touch stays in use beside the one added; P2's first is recaptured.
        assert_eq!(superseded, [None, Some(5), None, None, None]);
    }

    #[test]
    fn a_wrong_touch_fails_the_check_until_it_is_superseded() {
        let markers = [
            marker("P1", 0.0, 0.0),
            marker("P2", 200.0, 0.0),
            marker("P3", 0.0, 150.0),
        ];
        let fates = replay(
            &markers,
            &[
                capture(1, "P1", [500.0, 0.0, 0.0]),
                // P3 touched 30 mm off.
                capture(2, "P3", [500.0, 180.0, 0.0]),
                capture(3, "P2", [700.0, 0.0, 0.0]),
                capture(4, "P3", [500.0, 150.0, 0.0]),
            ],
            1.0,
        );
        let superseded: Vec<Option<i64>> = fates
            .iter()
            .map(|f| f.superseded_by.map(|(id, _)| id))
            .collect();
        assert_eq!(superseded, [None, Some(4), None, None]);
        let failed: Vec<usize> = fates.iter().map(|f| f.failing.len()).collect();
        // After the bad P3: P1–P3; after P2: P1–P3 and P2–P3; after the redo: none.
        assert_eq!(failed, [0, 1, 2, 0]);
    }
}
