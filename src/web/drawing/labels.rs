//! Where the drawing's labels go: each label is a block of text lines placed next to its marker
//! where it overlaps nothing (no axis arrow, no marker, no other label) and stays inside the
//! drawing. Text boxes are estimated from per-character widths a little wider than DejaVu Sans
//! (the widest of the fonts a tablet's `system-ui` resolves to), so the estimate errs large.

/// An axis-aligned box in drawing units: left, top, width, height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    pub x: f64,
    pub y: f64,
    pub w: f64,
    pub h: f64,
}

impl Rect {
    /// The square of half-size `r` around a point (a marker's dot or residual circle).
    pub fn around(cx: f64, cy: f64, r: f64) -> Self {
        Self {
            x: cx - r,
            y: cy - r,
            w: 2.0 * r,
            h: 2.0 * r,
        }
    }

    /// The box spanned by two corners, in any order, grown by `margin` on every side.
    pub fn spanning((x1, y1): (f64, f64), (x2, y2): (f64, f64), margin: f64) -> Self {
        Self {
            x: x1.min(x2) - margin,
            y: y1.min(y2) - margin,
            w: (x1 - x2).abs() + 2.0 * margin,
            h: (y1 - y2).abs() + 2.0 * margin,
        }
    }

    /// Area shared with `other` (0 when they only touch).
    pub fn overlap(&self, other: &Rect) -> f64 {
        let w = (self.x + self.w).min(other.x + other.w) - self.x.max(other.x);
        let h = (self.y + self.h).min(other.y + other.h) - self.y.max(other.y);
        w.max(0.0) * h.max(0.0)
    }

    /// Shifted the least distance that puts it inside `bounds` (as far as it fits).
    fn moved_inside(self, bounds: &Rect) -> Rect {
        let shift = |start: f64, size: f64, lo: f64, span: f64| start.min(lo + span - size).max(lo);
        Rect {
            x: shift(self.x, self.w, bounds.x, bounds.w),
            y: shift(self.y, self.h, bounds.y, bounds.h),
            ..self
        }
    }
}

/// One line of a label: its text, font size (drawing units) and CSS class.
#[derive(Clone, Debug, PartialEq)]
pub struct Line {
    pub text: String,
    pub size: f64,
    pub bold: bool,
    pub class: &'static str,
}

/// Line height as a share of the font size.
const LEADING: f64 = 1.2;
/// Where the baseline sits in a line, from its top, as a share of the font size.
const BASELINE: f64 = 0.95;
/// Space between a marker's circle and its label, drawing units.
const GAP: f64 = 6.0;

impl Line {
    /// Estimated width in drawing units (bold type is about 10 % wider).
    pub fn width(&self) -> f64 {
        let em: f64 = self.text.chars().map(char_em).sum();
        em * self.size * if self.bold { 1.1 } else { 1.0 }
    }

    pub fn height(&self) -> f64 {
        self.size * LEADING
    }
}

/// Advance width of a character in em, rounded up from DejaVu Sans.
fn char_em(c: char) -> f64 {
    match c {
        '0'..='9' => 0.64,
        ' ' | '.' | ',' | ':' | 'i' | 'l' | 'j' => 0.33,
        '-' | 'f' | 'r' | 't' => 0.42,
        '−' | '+' | '±' => 0.84,
        'm' | 'w' | 'M' | 'W' => 1.0,
        'A'..='Z' => 0.76,
        _ => 0.64,
    }
}

/// A text line placed: centre x and baseline y, drawing units.
#[derive(Clone, Debug, PartialEq)]
pub struct PlacedLine {
    pub line: Line,
    pub x: f64,
    pub y: f64,
}

/// A label block placed: its lines and the box they take.
#[derive(Clone, Debug, PartialEq)]
pub struct Placed {
    pub lines: Vec<PlacedLine>,
    pub bounds: Rect,
}

impl Placed {
    /// A block with its top left corner at (x, y).
    pub fn at(lines: Vec<Line>, x: f64, y: f64) -> Self {
        let (w, h) = block_size(&lines);
        let bounds = Rect { x, y, w, h };
        Self {
            lines: lay_out(&lines, bounds),
            bounds,
        }
    }
}

/// A label to place beside the point (cx, cy), whose circle has radius `r`.
pub struct Request {
    pub cx: f64,
    pub cy: f64,
    pub r: f64,
    pub lines: Vec<Line>,
}

/// Places each label at the first candidate position (below, above, right, left, then the
/// diagonals; each moved inside `bounds`) that overlaps neither an obstacle nor a label
/// placed before it; where none is free, at the candidate with the least overlap. The labels
/// with the fewest positions clear of the obstacles choose first, so a marker beside the
/// arrows is not crowded out by its neighbours. Returns the labels in the order asked.
pub fn place(requests: &[Request], obstacles: &[Rect], bounds: Rect) -> Vec<Placed> {
    let options: Vec<[Rect; 8]> = requests
        .iter()
        .map(|request| {
            let (w, h) = block_size(&request.lines);
            candidates(request, w, h).map(|c| c.moved_inside(&bounds))
        })
        .collect();
    let mut order: Vec<usize> = (0..requests.len()).collect();
    order.sort_by_key(|&i| {
        options[i]
            .iter()
            .filter(|c| obstacles.iter().all(|o| c.overlap(o) == 0.0))
            .count()
    });
    let mut chosen: Vec<Option<Rect>> = vec![None; requests.len()];
    for i in order {
        let taken: Vec<Rect> = chosen.iter().flatten().copied().collect();
        let mut best: Option<(Rect, f64)> = None;
        for &r in &options[i] {
            let cost: f64 = obstacles.iter().chain(&taken).map(|o| r.overlap(o)).sum();
            if best.is_none_or(|(_, lowest)| cost < lowest) {
                best = Some((r, cost));
            }
            if cost == 0.0 {
                break;
            }
        }
        chosen[i] = best.map(|(r, _)| r);
    }
    requests
        .iter()
        .zip(chosen)
        .filter_map(|(request, r)| {
            r.map(|r| Placed {
                lines: lay_out(&request.lines, r),
                bounds: r,
            })
        })
        .collect()
}

fn block_size(lines: &[Line]) -> (f64, f64) {
    let w = lines.iter().map(Line::width).fold(0.0, f64::max);
    let h = lines.iter().map(Line::height).sum();
    (w, h)
}

/// The positions tried, best first: centred below or above the circle, beside it (level
/// with the circle's bottom, clear of a neighbour's label below), then at its corners.
fn candidates(request: &Request, w: f64, h: f64) -> [Rect; 8] {
    let Request { cx, cy, r, .. } = *request;
    let d = r + GAP;
    let corner = d * 0.7;
    let at = |x: f64, y: f64| Rect { x, y, w, h };
    [
        at(cx - w / 2.0, cy + d),
        at(cx - w / 2.0, cy - d - h),
        at(cx + d, cy + r - h),
        at(cx - d - w, cy + r - h),
        at(cx + corner, cy + corner),
        at(cx - corner - w, cy + corner),
        at(cx + corner, cy - corner - h),
        at(cx - corner - w, cy - corner - h),
    ]
}

/// Each line centred in the block, one under the other.
fn lay_out(lines: &[Line], block: Rect) -> Vec<PlacedLine> {
    let mut top = block.y;
    lines
        .iter()
        .map(|line| {
            let placed = PlacedLine {
                line: line.clone(),
                x: block.x + block.w / 2.0,
                y: top + line.size * BASELINE,
            };
            top += line.size * LEADING;
            placed
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn label(cx: f64, cy: f64) -> Request {
        Request {
            cx,
            cy,
            r: 10.0,
            lines: vec![Line {
                text: "P1".into(),
                size: 20.0,
                bold: true,
                class: "name",
            }],
        }
    }

    const BOUNDS: Rect = Rect {
        x: 0.0,
        y: 0.0,
        w: 400.0,
        h: 300.0,
    };

    #[test]
    fn a_label_goes_below_its_marker_unless_something_is_there() {
        let free = place(&[label(200.0, 100.0)], &[], BOUNDS);
        assert!(free[0].bounds.y >= 100.0 + 10.0, "{:?}", free[0].bounds);
        let arrow = Rect::spanning((150.0, 130.0), (250.0, 130.0), 10.0);
        let blocked = place(&[label(200.0, 100.0)], &[arrow], BOUNDS);
        let b = blocked[0].bounds;
        assert_eq!(b.overlap(&arrow), 0.0, "{b:?}");
        assert!(b.y + b.h <= 100.0 - 10.0, "above: {b:?}");
    }

    #[test]
    fn labels_of_neighbours_do_not_overlap_and_stay_inside() {
        let placed = place(&[label(20.0, 290.0), label(40.0, 290.0)], &[], BOUNDS);
        let (a, b) = (placed[0].bounds, placed[1].bounds);
        assert_eq!(a.overlap(&b), 0.0, "{a:?} {b:?}");
        for r in [a, b] {
            assert!(r.x >= 0.0 && r.y >= 0.0 && r.x + r.w <= 400.0 && r.y + r.h <= 300.0);
        }
    }

    #[test]
    fn lines_stack_in_their_block() {
        let mut request = label(200.0, 100.0);
        request.lines.push(Line {
            text: "0.12 mm".into(),
            size: 16.0,
            bold: false,
            class: "coords",
        });
        let placed = &place(&[request], &[], BOUNDS)[0];
        let [name, detail] = &placed.lines[..] else {
            panic!("two lines: {placed:?}");
        };
        assert_eq!(name.x, detail.x);
        assert!(detail.y - name.y >= 16.0, "{placed:?}");
        assert!(placed.bounds.w >= detail.line.width());
    }
}
