//! The study's marker layouts (paper Section 4.3, Figures 5 and 6): a rectangle's four corners
//! and its centre (ISO 9283), small in the middle of the table ("close") or covering most of
//! it ("wide"), and a 3 × 3 grid over the same rectangle for the nine-point fit.

use nalgebra::Vector3;
use serde::Serialize;

use crate::calib::landmark::PlacedLandmark;
use crate::iso9283::Marker;

/// Which of the study's two set-ups to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Layout {
    /// About 200 × 150 mm in the middle of the table.
    Close,
    /// About 600 × 400 mm, most of the table (which is not flat).
    Wide,
}

/// Centre of the layouts in user coordinates, mm: the middle of the simulator's default table.
const CENTRE_MM: [f64; 2] = [300.0, 200.0];

impl Layout {
    pub fn name(self) -> &'static str {
        match self {
            Layout::Close => "close",
            Layout::Wide => "wide",
        }
    }

    /// Size of the rectangle along user x and y, mm.
    pub fn size_mm(self) -> [f64; 2] {
        match self {
            Layout::Close => [200.0, 150.0],
            Layout::Wide => [600.0, 400.0],
        }
    }

    /// User point at fractions (fx, fy) ∈ [0, 1]² of the rectangle.
    fn at(self, fx: f64, fy: f64) -> Vector3<f64> {
        let [w, h] = self.size_mm();
        Vector3::new(
            CENTRE_MM[0] + (fx - 0.5) * w,
            CENTRE_MM[1] + (fy - 0.5) * h,
            0.0,
        )
    }

    /// The five ISO 9283 markers, which are also the five check poses: P1..P4 the corners
    /// (counter-clockwise from the origin corner), P5 the centre.
    pub fn five(self) -> Vec<Marker> {
        [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (0.5, 0.5)]
            .iter()
            .enumerate()
            .map(|(i, &(fx, fy))| Marker {
                name: format!("P{}", i + 1),
                user: self.at(fx, fy),
            })
            .collect()
    }

    /// The pendant method's markers in its order origin, +X, XY: corners P1, P2 and P4.
    pub fn three(self) -> Vec<Marker> {
        let five = self.five();
        [0, 1, 3].iter().map(|&i| five[i].clone()).collect()
    }

    /// A 3 × 3 grid over the same rectangle, G1..G9 row by row.
    pub fn nine(self) -> Vec<Marker> {
        (0..9)
            .map(|i| Marker {
                name: format!("G{}", i + 1),
                user: self.at(f64::from(i % 3) / 2.0, f64::from(i / 3) / 2.0),
            })
            .collect()
    }

    /// The study's RPS set-up: one landmark between P3 and P4 (paper Figure 1).
    pub fn one_landmark(self) -> Vec<PlacedLandmark> {
        vec![self.landmark("L1", 0.5, 1.0)]
    }

    /// One landmark at each corner of the rectangle, L1..L4 counter-clockwise from the origin
    /// corner: the global fit the study's authors call for.
    pub fn four_landmarks(self) -> Vec<PlacedLandmark> {
        [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
            .iter()
            .enumerate()
            .map(|(i, &(fx, fy))| self.landmark(&format!("L{}", i + 1), fx, fy))
            .collect()
    }

    fn landmark(self, id: &str, fx: f64, fy: f64) -> PlacedLandmark {
        PlacedLandmark {
            id: id.into(),
            user_mm: self.at(fx, fy),
            yaw_deg: 0.0,
        }
    }

    /// User points of an 11 × 11 grid over the rectangle, where accuracy is judged.
    pub fn accuracy_grid(self) -> Vec<Vector3<f64>> {
        (0..121)
            .map(|i| self.at(f64::from(i % 11) / 10.0, f64::from(i / 11) / 10.0))
            .collect()
    }
}
