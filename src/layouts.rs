//! Marker layouts: named sets of marker positions in user coordinates (mm). The built-in ones
//! live here; supervisors' custom layouts are stored in the database (`store::layouts`) and
//! come back as the same [`Layout`].

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// One marker: its name (what the operator reads on the table) and its user coordinates, mm.
/// `z` is the marker's height above the work surface (0 on a flat table).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Marker {
    pub name: String,
    pub x: f64,
    pub y: f64,
    #[serde(default)]
    pub z: f64,
}

impl Marker {
    fn new(name: &str, x: f64, y: f64) -> Self {
        Self {
            name: name.into(),
            x,
            y,
            z: 0.0,
        }
    }

    pub fn user_mm(&self) -> Vector3<f64> {
        Vector3::new(self.x, self.y, self.z)
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Layout {
    pub name: String,
    pub description: String,
    pub markers: Vec<Marker>,
    pub builtin: bool,
}

impl Layout {
    pub fn marker(&self, name: &str) -> Option<&Marker> {
        self.markers.iter().find(|m| m.name == name)
    }
}

/// The layout the Start screen preselects: the study's five points gave 0.12 mm against
/// 0.33 mm for three, and more points plateau near the robot's own repeatability.
pub const RECOMMENDED: &str = "iso5-close";

/// The built-in layouts, in the order the Start screen lists them.
pub fn builtin() -> Vec<Layout> {
    vec![
        Layout {
            name: "three-point".into(),
            description: "Pendant method: P1 origin, P2 on +X, P3 on the +Y side (200 × 150 mm)"
                .into(),
            markers: vec![
                Marker::new("P1", 0.0, 0.0),
                Marker::new("P2", 200.0, 0.0),
                Marker::new("P3", 0.0, 150.0),
            ],
            builtin: true,
        },
        rectangle_with_centre(
            "iso5-close",
            "ISO 9283 five points: corners of a 200 × 150 mm rectangle and its centre",
            200.0,
            150.0,
        ),
        rectangle_with_centre(
            "iso5-wide",
            "ISO 9283 five points over most of the table: 600 × 400 mm corners and centre",
            600.0,
            400.0,
        ),
        Layout {
            name: "grid9".into(),
            description: "3 × 3 grid over 400 × 300 mm".into(),
            markers: (0..9)
                .map(|i| {
                    let (col, row) = (f64::from(i % 3), f64::from(i / 3));
                    Marker::new(&format!("P{}", i + 1), col * 200.0, row * 150.0)
                })
                .collect(),
            builtin: true,
        },
    ]
}

/// Corners counter-clockwise from the origin, then the centre (so the first three captures are
/// already well spread for the prediction of the rest).
fn rectangle_with_centre(name: &str, description: &str, width: f64, height: f64) -> Layout {
    Layout {
        name: name.into(),
        description: description.into(),
        markers: vec![
            Marker::new("P1", 0.0, 0.0),
            Marker::new("P2", width, 0.0),
            Marker::new("P3", width, height),
            Marker::new("P4", 0.0, height),
            Marker::new("P5", width / 2.0, height / 2.0),
        ],
        builtin: true,
    }
}

pub fn builtin_named(name: &str) -> Option<Layout> {
    builtin().into_iter().find(|l| l.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_have_unique_marker_names_and_the_recommended_one_exists() {
        for layout in builtin() {
            let mut names: Vec<_> = layout.markers.iter().map(|m| &m.name).collect();
            names.dedup();
            assert_eq!(names.len(), layout.markers.len(), "{}", layout.name);
        }
        assert_eq!(builtin_named(RECOMMENDED).map(|l| l.markers.len()), Some(5));
        assert_eq!(builtin_named("grid9").map(|l| l.markers.len()), Some(9));
    }
}
