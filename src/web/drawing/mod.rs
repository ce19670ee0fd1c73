//! The SVG drawing of the work surface, computed here and rendered by `templates/drawing.html`:
//! each marker at its user position with its name and coordinates (or, on the result screen,
//! its residual), the X and Y directions at the user origin, and where +Z points (out of the
//! table, toward the viewer). Labels are placed by [`labels::place`] clear of the arrows, the
//! markers and each other.

mod labels;

use crate::layouts::Marker;

use super::pages::mm;
use labels::{Line, PlacedLine, Rect, Request};

/// The drawing's size in its own units, the same for every layout, so a label's size on screen
/// depends only on the page. The smallest the pages show it is on the capture screen of a
/// portrait tablet: 32vh high, 365 px in Chromium's 1140 px tall view at 800 × 1280, 0.76 CSS
/// px per unit.
const WIDTH: f64 = 720.0;
const HEIGHT: f64 = 480.0;
/// Type sizes in drawing units: at 0.76 px per unit, names 23 px and the rest 19.7 px.
const NAME_SIZE: f64 = 30.0;
const DETAIL_SIZE: f64 = 26.0;
/// Room around the markers for their labels (left and right, top, bottom).
const MARGIN_X: f64 = 110.0;
const MARGIN_TOP: f64 = 50.0;
const MARGIN_BOTTOM: f64 = 116.0;
/// Length of the X and Y arrows.
const ARROW: f64 = 72.0;
/// How far an arrow's head reaches past its tip.
const HEAD: f64 = 8.0;
/// Half the width of an arrow with its head (a head 8 strokes of 5 units wide, `drawing.html`).
const ARROW_HALF_WIDTH: f64 = 20.0;
/// Radius of the largest marker dot (the current one, `app.css`).
const DOT: f64 = 20.0;
/// A residual circle's radius: the smallest residual's at least, the largest's at most this
/// much more.
const RESIDUAL_MIN: f64 = 14.0;
const RESIDUAL_SPAN: f64 = 22.0;
/// Radius of the circle at the origin that stands for +Z.
const Z_RING: f64 = 14.0;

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

/// A line of text as the template writes it: centre x, baseline y, size in drawing units.
pub struct Text {
    pub text: String,
    pub x: String,
    pub y: String,
    pub size: String,
    pub class: &'static str,
}

impl From<&PlacedLine> for Text {
    fn from(p: &PlacedLine) -> Self {
        Self {
            text: p.line.text.clone(),
            x: num(p.x),
            y: num(p.y),
            size: num(p.line.size),
            class: p.line.class,
        }
    }
}

pub struct DrawnMarker {
    pub name: String,
    pub cx: String,
    pub cy: String,
    pub class: &'static str,
    /// Radius of the residual circle on the result screen.
    pub residual_r: Option<String>,
    /// The name, then the coordinates or the residual.
    pub label: Vec<Text>,
}

pub struct Drawing {
    pub width: String,
    pub height: String,
    pub markers: Vec<DrawnMarker>,
    pub ox: String,
    pub oy: String,
    pub x_tip: String,
    pub y_tip: String,
    /// "+X" and "+Y".
    pub axis_labels: Vec<Text>,
}

/// Where everything is, in drawing units, before it is written as text: what the label
/// layout works on and its tests check.
struct Plan {
    origin: (f64, f64),
    /// Centre and circle radius of each marker (the residual circle where there is one).
    circles: Vec<(f64, f64, f64)>,
    residual_r: Vec<Option<f64>>,
    /// "+X" and "+Y".
    axis_labels: Vec<labels::Placed>,
    /// One per marker, in the markers' order.
    labels: Vec<labels::Placed>,
}

impl Plan {
    fn new(markers: &[Marker], residual_mm: &[Option<f64>]) -> Self {
        let xs = markers.iter().map(|m| m.x).chain([0.0]);
        let ys = markers.iter().map(|m| m.y).chain([0.0]);
        let (min_x, max_x) = bounds(xs);
        let (min_y, max_y) = bounds(ys);
        let room_x = WIDTH - 2.0 * MARGIN_X;
        let room_y = HEIGHT - MARGIN_TOP - MARGIN_BOTTOM;
        let scale = (room_x / (max_x - min_x).max(1.0)).min(room_y / (max_y - min_y).max(1.0));
        // Centred in the room left for it.
        let left = MARGIN_X + (room_x - (max_x - min_x) * scale) / 2.0;
        let top = MARGIN_TOP + (room_y - (max_y - min_y) * scale) / 2.0;
        let to_svg = |x: f64, y: f64| (left + (x - min_x) * scale, top + (max_y - y) * scale);
        let largest = residual_mm.iter().flatten().fold(0.0_f64, |a, b| a.max(*b));
        let residual_r: Vec<Option<f64>> = residual_mm
            .iter()
            .map(|r| r.map(|r| RESIDUAL_MIN + RESIDUAL_SPAN * r / largest.max(1e-9)))
            .collect();
        let circles: Vec<(f64, f64, f64)> = markers
            .iter()
            .zip(&residual_r)
            .map(|(m, r)| {
                let (cx, cy) = to_svg(m.x, m.y);
                (cx, cy, r.unwrap_or(0.0).max(DOT))
            })
            .collect();
        let (ox, oy) = to_svg(0.0, 0.0);
        let marker_boxes = circles.iter().map(|&(cx, cy, r)| Rect::around(cx, cy, r));
        let arrows = arrow_boxes(ox, oy);
        // Inside the drawing's rounded border.
        let whole = Rect::spanning((0.0, 0.0), (WIDTH, HEIGHT), -4.0);
        let axis_labels = axis_labels(ox, oy);
        let obstacles: Vec<Rect> = arrows
            .into_iter()
            .chain(axis_labels.iter().map(|l| l.bounds))
            .chain(marker_boxes)
            .collect();
        let requests: Vec<Request> = markers
            .iter()
            .zip(residual_mm)
            .zip(&circles)
            .map(|((m, residual), &(cx, cy, r))| Request {
                cx,
                cy,
                r,
                lines: marker_label(m, *residual),
            })
            .collect();
        let labels = labels::place(&requests, &obstacles, whole);
        Self {
            origin: (ox, oy),
            circles,
            residual_r,
            axis_labels,
            labels,
        }
    }
}

impl Drawing {
    /// `look` decides each marker's style; `residual_mm` (result screen) its residual.
    pub fn new(
        markers: &[Marker],
        look: impl Fn(&Marker) -> MarkerLook,
        residual_mm: impl Fn(&Marker) -> Option<f64>,
    ) -> Self {
        let residuals: Vec<Option<f64>> = markers.iter().map(residual_mm).collect();
        let plan = Plan::new(markers, &residuals);
        let (ox, oy) = plan.origin;
        let drawn = markers
            .iter()
            .zip(&plan.circles)
            .zip(plan.residual_r.iter().zip(&plan.labels))
            .map(|((m, &(cx, cy, _)), (r, label))| DrawnMarker {
                name: m.name.clone(),
                cx: num(cx),
                cy: num(cy),
                class: look(m).class(),
                residual_r: r.map(num),
                label: label.lines.iter().map(Text::from).collect(),
            })
            .collect();
        Self {
            width: num(WIDTH),
            height: num(HEIGHT),
            markers: drawn,
            ox: num(ox),
            oy: num(oy),
            x_tip: num(ox + ARROW),
            y_tip: num(oy - ARROW),
            axis_labels: plan
                .axis_labels
                .iter()
                .flat_map(|l| &l.lines)
                .map(Text::from)
                .collect(),
        }
    }
}

/// "+X" in line beyond the X arrow's head, "+Y" left of the Y arrow's head.
fn axis_labels(ox: f64, oy: f64) -> Vec<labels::Placed> {
    let axis_label = |text: &str, class: &'static str, cx: f64, cy: f64| {
        let line = Line {
            text: text.into(),
            size: NAME_SIZE,
            bold: true,
            class,
        };
        let (w, h) = (line.width(), line.height());
        labels::Placed::at(vec![line], cx - w / 2.0, cy - h / 2.0)
    };
    vec![
        axis_label("+X", "axis-label x", ox + ARROW + HEAD + 34.0, oy),
        axis_label(
            "+Y",
            "axis-label y",
            ox - ARROW_HALF_WIDTH - 34.0,
            oy - ARROW,
        ),
    ]
}

/// A marker's label: its name, then its residual (result screen) or its coordinates.
fn marker_label(m: &Marker, residual_mm: Option<f64>) -> Vec<Line> {
    let detail = match residual_mm {
        Some(r) => Line {
            text: format!("{} mm", mm(r)),
            size: DETAIL_SIZE,
            bold: true,
            class: "residual-label",
        },
        None => Line {
            text: format!("{}, {} mm", coordinate(m.x), coordinate(m.y)),
            size: DETAIL_SIZE,
            bold: false,
            class: "coords",
        },
    };
    vec![
        Line {
            text: m.name.clone(),
            size: NAME_SIZE,
            bold: true,
            class: "name",
        },
        detail,
    ]
}

/// The X arrow, the Y arrow (each with its head, which reaches `HEAD` past the tip) and the
/// +Z ring at the origin (ox, oy).
fn arrow_boxes(ox: f64, oy: f64) -> [Rect; 3] {
    let half = ARROW_HALF_WIDTH;
    let length = ARROW + HEAD + Z_RING;
    [
        Rect {
            x: ox - Z_RING,
            y: oy - half,
            w: length,
            h: 2.0 * half,
        },
        Rect {
            x: ox - half,
            y: oy - ARROW - HEAD,
            w: 2.0 * half,
            h: length,
        },
        Rect::around(ox, oy, Z_RING),
    ]
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}

/// A layout coordinate, mm, short enough to stay beside its marker: "200" or "12.5".
fn coordinate(v: f64) -> String {
    let text = format!("{v:.1}");
    text.strip_suffix(".0").map_or(text.clone(), str::to_owned)
}

fn num(v: f64) -> String {
    format!("{v:.1}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layouts::{Layout, builtin};

    fn marker(name: &str, x: f64, y: f64) -> Marker {
        Marker {
            name: name.into(),
            x,
            y,
            z: 0.0,
        }
    }

    /// Every box that must stay clear of the labels: the arrows with their heads, the +Z
    /// ring, each marker's circle.
    fn obstacles(plan: &Plan) -> Vec<(String, Rect)> {
        let (ox, oy) = plan.origin;
        let mut boxes: Vec<(String, Rect)> = ["X arrow", "Y arrow", "+Z ring"]
            .into_iter()
            .map(String::from)
            .zip(arrow_boxes(ox, oy))
            .collect();
        for (i, &(cx, cy, r)) in plan.circles.iter().enumerate() {
            boxes.push((format!("marker {i}"), Rect::around(cx, cy, r)));
        }
        boxes
    }

    /// No label overlaps an arrow, a marker or another label, and each is inside the drawing.
    fn assert_clear(what: &str, plan: &Plan) {
        let labels: Vec<(String, Rect)> = plan
            .axis_labels
            .iter()
            .chain(&plan.labels)
            .map(|l| (l.lines[0].line.text.clone(), l.bounds))
            .collect();
        let whole = Rect::spanning((0.0, 0.0), (WIDTH, HEIGHT), 0.0);
        for (i, (name, b)) in labels.iter().enumerate() {
            assert!(
                (b.overlap(&whole) - b.w * b.h).abs() < 1e-6,
                "{what}: label {name} leaves the drawing: {b:?}"
            );
            for (other, o) in obstacles(plan).iter().chain(&labels[i + 1..]) {
                assert!(
                    b.overlap(o) == 0.0,
                    "{what}: label {name} {b:?} overlaps {other} {o:?}"
                );
            }
        }
    }

    fn residuals(layout: &Layout, pattern: &[f64]) -> Vec<Option<f64>> {
        (0..layout.markers.len())
            .map(|i| Some(pattern[i % pattern.len()]))
            .collect()
    }

    #[test]
    fn labels_clear_the_arrows_the_markers_and_each_other_on_every_built_in_layout() {
        for layout in builtin() {
            let none = vec![None; layout.markers.len()];
            assert_clear(&layout.name, &Plan::new(&layout.markers, &none));
            for pattern in [&[0.1][..], &[0.02, 0.31, 0.09, 0.5], &[2.0, 0.01]] {
                let with = residuals(&layout, pattern);
                let what = format!("{} with residuals {pattern:?}", layout.name);
                assert_clear(&what, &Plan::new(&layout.markers, &with));
            }
        }
    }

    #[test]
    fn labels_clear_the_arrows_when_the_origin_is_among_the_markers() {
        // A custom layout taught around its centre: markers on all four sides of the arrows.
        let markers = [
            marker("P1", -150.0, -100.0),
            marker("P2", 150.0, -100.0),
            marker("P3", 150.0, 100.0),
            marker("P4", -150.0, 100.0),
            marker("P5", 0.0, 0.0),
            marker("P6", 45.0, 45.0),
        ];
        let with: Vec<Option<f64>> = vec![Some(0.12); markers.len()];
        assert_clear("centred layout", &Plan::new(&markers, &with));
        assert_clear("centred layout", &Plan::new(&markers, &[None; 6]));
    }

    #[test]
    fn residual_labels_say_the_residual_in_mm() {
        let layout = &builtin()[0];
        let with = residuals(layout, &[0.123]);
        let plan = Plan::new(&layout.markers, &with);
        let detail = &plan.labels[0].lines[1].line;
        assert_eq!(
            (detail.text.as_str(), detail.class),
            ("0.12 mm", "residual-label")
        );
    }

    #[test]
    fn coordinates_are_short() {
        assert_eq!(coordinate(200.0), "200");
        assert_eq!(coordinate(12.5), "12.5");
    }
}
