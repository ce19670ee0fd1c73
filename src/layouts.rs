//! Marker layouts: named sets of marker positions in user coordinates (mm), touched markers
//! or vision landmarks. The built-in ones live here; supervisors' custom layouts (touched
//! markers) are stored in the database (`store::layouts`) and come back as the same [`Layout`].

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

/// What is placed at a layout's markers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum LayoutKind {
    /// Markers the tool tip touches, one captured position each.
    Touched,
    /// Printed vision landmarks (the marker name is the landmark's id), lying flat with their
    /// grid along user x, whose pose the wrist camera detects.
    Landmarks,
}

#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Layout {
    pub name: String,
    pub description: String,
    pub kind: LayoutKind,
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

/// The study's close set-up, 200 × 150 mm, which the landmark layouts share with `iso5-close`
/// so that `/methods` compares them over one work area.
const CLOSE_MM: [f64; 2] = [200.0, 150.0];

/// The built-in layouts, in the order the Start screen lists them.
pub fn builtin() -> Vec<Layout> {
    vec![
        Layout {
            name: "three-point".into(),
            description: "Pendant method: P1 origin, P2 on +X, P3 on the +Y side (200 × 150 mm)"
                .into(),
            kind: LayoutKind::Touched,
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
            kind: LayoutKind::Touched,
            markers: (0..9)
                .map(|i| {
                    let (col, row) = (f64::from(i % 3), f64::from(i / 3));
                    Marker::new(&format!("P{}", i + 1), col * 200.0, row * 150.0)
                })
                .collect(),
            builtin: true,
        },
        Layout {
            name: "landmark-one".into(),
            description: format!(
                "One vision landmark, the Sawyer's RPS: L1 mid-way along the far edge of a \
                 {w} × {h} mm area, {x} mm along x and {h} mm along y from the user origin",
                w = CLOSE_MM[0],
                h = CLOSE_MM[1],
                x = CLOSE_MM[0] / 2.0,
            ),
            kind: LayoutKind::Landmarks,
            markers: vec![Marker::new("L1", CLOSE_MM[0] / 2.0, CLOSE_MM[1])],
            builtin: true,
        },
        Layout {
            name: "landmarks4".into(),
            description: format!(
                "Four vision landmarks at the corners of a {} × {} mm work area, fitted into one \
                 frame; L1 at the user origin",
                CLOSE_MM[0], CLOSE_MM[1]
            ),
            kind: LayoutKind::Landmarks,
            markers: vec![
                Marker::new("L1", 0.0, 0.0),
                Marker::new("L2", CLOSE_MM[0], 0.0),
                Marker::new("L3", CLOSE_MM[0], CLOSE_MM[1]),
                Marker::new("L4", 0.0, CLOSE_MM[1]),
            ],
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
        kind: LayoutKind::Touched,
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

/// Why a supervisor's layout is refused, in the words the layouts page shows.
#[derive(Debug, thiserror::Error)]
pub enum LayoutError {
    #[error("the layout name must be {}", crate::text::name_rule(LAYOUT_NAME_MAX))]
    BadName,
    #[error("the description {0}")]
    BadDescription(crate::text::TextProblem),
    #[error("{0} is a built-in layout; choose another name")]
    BuiltinName(String),
    #[error(
        "line {line_no} ({line:?}): write the marker name and its x, y and optional z in mm, e.g. \"P1 0 0\""
    )]
    BadLine { line_no: usize, line: String },
    #[error(
        "line {line_no}: marker name {marker:?} must be {}",
        crate::text::name_rule(MARKER_NAME_MAX)
    )]
    BadMarkerName { line_no: usize, marker: String },
    #[error("line {line_no}: there is already a marker {marker}")]
    DuplicateMarker { line_no: usize, marker: String },
    #[error("line {line_no}: {marker} {axis} = {text:?} is not a number (mm)")]
    NotANumber {
        line_no: usize,
        marker: String,
        axis: &'static str,
        text: String,
    },
    #[error(transparent)]
    Calib(#[from] crate::calib::CalibError),
    #[error(
        "{close} and {marker} are {distance_mm:.1} mm apart; markers must be at least {min_separation_mm:.0} mm apart"
    )]
    TooClose {
        close: String,
        marker: String,
        distance_mm: f64,
        min_separation_mm: f64,
    },
    #[error("a layout needs at least 3 markers; {0} given")]
    TooFew(usize),
    #[error(
        "the markers lie almost on one line: no frame can be fitted to them; spread them over the plane"
    )]
    Collinear,
}

const LAYOUT_NAME_MAX: usize = 40;
/// Marker names label small drawings and table columns.
const MARKER_NAME_MAX: usize = 16;
/// What the layouts page's description field says it takes.
const DESCRIPTION_MAX: usize = 200;

/// A supervisor's layout as typed on the layouts page: one marker per line,
/// `NAME X Y [Z]` in mm (commas or spaces between the values).
///
/// Checked like a calibration would check it, so a layout that cannot give a frame is refused
/// when it is defined, not at the line: names unique, numbers finite, markers at least
/// `min_separation_mm` apart, and not all on one line.
pub fn parse_custom(
    name: &str,
    description: &str,
    text: &str,
    min_separation_mm: f64,
) -> Result<Layout, LayoutError> {
    let name = name.trim();
    if !crate::text::is_name(name, LAYOUT_NAME_MAX) {
        return Err(LayoutError::BadName);
    }
    let description = match description.trim() {
        "" => "",
        text => {
            crate::text::check_text(text, DESCRIPTION_MAX).map_err(LayoutError::BadDescription)?
        }
    };
    if builtin_named(name).is_some() {
        return Err(LayoutError::BuiltinName(name.to_owned()));
    }
    let mut markers: Vec<Marker> = Vec::new();
    for (n, line) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let fields: Vec<&str> = line
            .split([',', ' ', '\t', ';'])
            .filter(|f| !f.is_empty())
            .collect();
        let line_no = n + 1;
        let (marker, values) = match fields.as_slice() {
            [marker, values @ ..] if (2..=3).contains(&values.len()) => (*marker, values),
            _ => {
                return Err(LayoutError::BadLine {
                    line_no,
                    line: line.trim().to_owned(),
                });
            }
        };
        if !crate::text::is_name(marker, MARKER_NAME_MAX) {
            return Err(LayoutError::BadMarkerName {
                line_no,
                marker: marker.to_owned(),
            });
        }
        if markers.iter().any(|m| m.name == marker) {
            return Err(LayoutError::DuplicateMarker {
                line_no,
                marker: marker.to_owned(),
            });
        }
        let mut xyz = [0.0; 3];
        for (axis, (slot, text)) in ["x", "y", "z"].iter().zip(xyz.iter_mut().zip(values)) {
            let value: f64 = text.parse().map_err(|_| LayoutError::NotANumber {
                line_no,
                marker: marker.to_owned(),
                axis,
                text: (*text).to_owned(),
            })?;
            crate::calib::check_number(&format!("{marker} {axis}"), value)?;
            *slot = value;
        }
        let [x, y, z] = xyz;
        if let Some(close) = markers
            .iter()
            .find(|m| (m.user_mm() - Vector3::new(x, y, z)).norm() < min_separation_mm)
        {
            return Err(LayoutError::TooClose {
                close: close.name.clone(),
                marker: marker.to_owned(),
                distance_mm: (close.user_mm() - Vector3::new(x, y, z)).norm(),
                min_separation_mm,
            });
        }
        markers.push(Marker {
            name: marker.to_string(),
            x,
            y,
            z,
        });
    }
    if markers.len() < 3 {
        return Err(LayoutError::TooFew(markers.len()));
    }
    let users: Vec<Vector3<f64>> = markers.iter().map(Marker::user_mm).collect();
    let [s1, s2, _] = crate::calib::geometry::spread(&users).singular_values;
    if s2 < crate::calib::Limits::default().collinear_ratio * s1 {
        return Err(LayoutError::Collinear);
    }
    Ok(Layout {
        name: name.to_string(),
        description: description.to_string(),
        kind: LayoutKind::Touched,
        markers,
        builtin: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_typed_layout_is_parsed_with_heights() {
        let l = parse_custom(
            "fixture-B",
            "Fixture B",
            "P1 0 0\nP2, 300, 0, 12.5\n\nP3 0 200\n",
            10.0,
        )
        .unwrap();
        assert_eq!(l.markers.len(), 3);
        assert_eq!(
            l.markers[1],
            Marker {
                name: "P2".into(),
                x: 300.0,
                y: 0.0,
                z: 12.5
            }
        );
        assert!(!l.builtin);
    }

    #[test]
    fn bad_layouts_are_refused_with_a_reason() {
        let cases = [
            ("grid9", "P1 0 0\nP2 100 0\nP3 0 100", "built-in"),
            ("a b", "P1 0 0\nP2 100 0\nP3 0 100", "layout name"),
            ("x", "P1 0 0\nP2 100 0", "at least 3 markers"),
            ("x", "P1 0 0\nP1 100 0\nP3 0 100", "already a marker P1"),
            (
                "x",
                "P1 0 0\nP2 abc 0\nP3 0 100",
                "P2 x = \"abc\" is not a number",
            ),
            ("x", "P1 0 0\nP2 NaN 0\nP3 0 100", "not a finite number"),
            (
                "x",
                "P1 0 0\nP2 5 0\nP3 0 100",
                "P1 and P2 are 5.0 mm apart",
            ),
            ("x", "P1 0 0\nP2 100 0\nP3 200 1", "almost on one line"),
            ("x", "P1 0", "line 1"),
        ];
        for (name, text, expected) in cases {
            let err = parse_custom(name, "", text, 10.0).unwrap_err().to_string();
            assert!(err.contains(expected), "{name} {text:?}: {err}");
        }
    }

    #[test]
    fn names_and_descriptions_take_the_server_wide_text_rules() {
        let three = "P1 0 0\nP2 100 0\nP3 0 100";
        for (name, description, markers, expected) in [
            ("=cmd", "", three, "layout name"),
            (
                "x",
                &"d".repeat(10_240),
                three,
                "has 10240 characters (at most 200)",
            ),
            ("x", "table \u{202E}A", three, "invisible character U+202E"),
            (
                "x",
                "",
                "<b> 0 0\nP2 100 0\nP3 0 100",
                "marker name \"<b>\"",
            ),
        ] {
            let err = parse_custom(name, description, markers, 10.0)
                .unwrap_err()
                .to_string();
            assert!(err.contains(expected), "{name} {description:.20}: {err}");
        }
        let ok = parse_custom("x", "  Assembly table A  ", three, 10.0).unwrap();
        assert_eq!(ok.description, "Assembly table A");
    }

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

    #[test]
    fn the_landmark_layouts_are_one_landmark_and_four_corners() {
        let one = builtin_named("landmark-one").unwrap();
        assert_eq!(one.kind, LayoutKind::Landmarks);
        assert_eq!(one.markers, vec![Marker::new("L1", 100.0, 150.0)]);
        let four = builtin_named("landmarks4").unwrap();
        assert_eq!(four.kind, LayoutKind::Landmarks);
        let corners: Vec<[f64; 2]> = four.markers.iter().map(|m| [m.x, m.y]).collect();
        assert_eq!(
            corners,
            [[0.0, 0.0], [200.0, 0.0], [200.0, 150.0], [0.0, 150.0]]
        );
    }
}
