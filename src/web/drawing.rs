//! The SVG drawing of the work surface, computed here and rendered by `templates/drawing.html`:
//! each marker at its user position with its name and coordinates, the X and Y directions at
//! the user origin, and where +Z points (out of the table, toward the viewer).

use crate::layouts::Marker;

use super::pages::mm;

/// Drawing units across the larger side of the layout.
const SPAN: f64 = 560.0;
const PAD: f64 = 90.0;
const ARROW: f64 = 90.0;

/// How a marker is drawn.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum MarkerLook {
    Todo,
    Current,
    Captured,
    Suspect,
}

impl MarkerLook {
    fn class(self) -> &'static str {
        match self {
            MarkerLook::Todo => "todo",
            MarkerLook::Current => "current",
            MarkerLook::Captured => "captured",
            MarkerLook::Suspect => "suspect",
        }
    }
}

pub struct DrawnMarker {
    pub name: String,
    pub cx: String,
    pub cy: String,
    pub label_y: String,
    pub coords: String,
    pub class: &'static str,
    /// Radius and label of the residual circle on the result screen.
    pub residual: Option<(String, String)>,
}

pub struct Drawing {
    pub width: String,
    pub height: String,
    pub markers: Vec<DrawnMarker>,
    pub ox: String,
    pub oy: String,
    pub x_tip: String,
    pub y_tip: String,
}

impl Drawing {
    /// `look` decides each marker's style; `residual_mm` (result screen) its residual.
    pub fn new(
        markers: &[Marker],
        look: impl Fn(&Marker) -> MarkerLook,
        residual_mm: impl Fn(&Marker) -> Option<f64>,
    ) -> Self {
        let xs = markers.iter().map(|m| m.x).chain([0.0]);
        let ys = markers.iter().map(|m| m.y).chain([0.0]);
        let (min_x, max_x) = bounds(xs);
        let (min_y, max_y) = bounds(ys);
        let scale = SPAN / (max_x - min_x).max(max_y - min_y).max(1.0);
        let to_svg = |x: f64, y: f64| (PAD + (x - min_x) * scale, PAD + (max_y - y) * scale);
        let largest = markers
            .iter()
            .filter_map(&residual_mm)
            .fold(0.0_f64, f64::max)
            .max(1e-9);
        let drawn = markers
            .iter()
            .map(|m| {
                let (cx, cy) = to_svg(m.x, m.y);
                DrawnMarker {
                    name: m.name.clone(),
                    cx: num(cx),
                    cy: num(cy),
                    label_y: num(cy + 44.0),
                    coords: format!("{}, {} mm", mm(m.x), mm(m.y)),
                    class: look(m).class(),
                    residual: residual_mm(m)
                        .map(|r| (num(14.0 + 30.0 * r / largest), format!("{} mm", mm(r)))),
                }
            })
            .collect();
        let (ox, oy) = to_svg(0.0, 0.0);
        Self {
            width: num((max_x - min_x) * scale + 2.0 * PAD),
            height: num((max_y - min_y) * scale + 2.0 * PAD),
            markers: drawn,
            ox: num(ox),
            oy: num(oy),
            x_tip: num(ox + ARROW),
            y_tip: num(oy - ARROW),
        }
    }
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}

fn num(v: f64) -> String {
    format!("{v:.1}")
}
