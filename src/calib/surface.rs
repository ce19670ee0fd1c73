//! A table that is not flat (docs/calibration-math.md, "Surface compensation"): with nine or
//! more markers, the heights the rigid best fit leaves over are fitted with a smooth surface in
//! the user x and y (with its own height and tilt, since the rigid fit of a bowed set of points
//! is a compromise): a bow along x and y, or from ten markers the full quadratic (a twist too)
//! when it predicts clearly better. It is chosen only when it predicts each marker left out
//! better than the rigid frame alone does, by a margin, so a flat table rarely gets a
//! correction (one seed in twenty on the simulator, and a harmless one).
//!
//! A compensated point goes through the rigid frame from the user point raised by the
//! correction there: P_robot = M · (x, y, z + h(x, y)).

use nalgebra::{DMatrix, DVector, Vector3};
use serde::{Deserialize, Serialize};

use super::best_fit::{check_not_collinear, fit_unchecked};
use super::point::check_points;
use super::{CalibError, Frame, Limits, Point};

/// Markers beyond a shape's coefficients that each fit with one marker left out keeps, to
/// judge it: with fewer the shape follows the noise and a left-out corner is a guess.
const JUDGES: usize = 3;
/// Fewest markers for a surface: the bow's five coefficients, three to judge them, and the one
/// left out.
pub const MIN_SURFACE_POINTS: usize = 9;
/// The correction must predict left-out markers at least this much better than the rigid
/// frame (RMS of their height errors), or it is not chosen.
const MARGIN: f64 = 0.8;

/// h(x, y) = c · [1, s, t, s², s t, t²], with s, t the user x, y centred and scaled by the
/// markers' extent, mm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct SurfaceCorrection {
    /// Centre of the markers, user x and y, mm.
    pub centre_mm: [f64; 2],
    /// Half the markers' larger extent, mm: s = (x − centre_x) / scale.
    pub scale_mm: f64,
    /// Half the markers' extent along user x and y, mm: the rectangle the correction was
    /// fitted over (beyond it the quadratic extrapolates).
    pub half_size_mm: [f64; 2],
    /// Coefficients of 1, s, t, s², s t, t², mm.
    pub coefficients_mm: [f64; 6],
}

impl SurfaceCorrection {
    /// The height to add to a user point at (x, y), mm.
    pub fn height_mm(&self, x: f64, y: f64) -> f64 {
        basis(self, x, y)
            .iter()
            .zip(self.coefficients_mm)
            .map(|(b, c)| b * c)
            .sum()
    }

    /// Where the robot goes for `user` on the corrected surface, through `frame`.
    pub fn to_robot(&self, frame: &Frame, user: &Vector3<f64>) -> Vector3<f64> {
        frame.to_robot(&Vector3::new(
            user.x,
            user.y,
            user.z + self.height_mm(user.x, user.y),
        ))
    }
}

/// What the fit found: the correction if chosen, and the evidence either way.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct SurfaceChoice {
    pub correction: Option<SurfaceCorrection>,
    /// RMS height error of each marker predicted by the rigid frame fitted without it, mm.
    pub leave_one_out_rigid_mm: f64,
    /// The same with a bow along user x and y (no twist term) fitted without it, mm.
    pub leave_one_out_bow_mm: f64,
    /// The same with the full quadratic fitted without it, mm (a candidate from ten markers).
    pub leave_one_out_quadratic_mm: f64,
}

/// Fits the rigid frame and decides whether a surface correction is worth having, and which.
pub fn choose_surface(points: &[Point], limits: &Limits) -> Result<SurfaceChoice, CalibError> {
    if points.len() < MIN_SURFACE_POINTS {
        return Err(CalibError::PointCount {
            method: "surface compensation",
            expected: format!("at least {MIN_SURFACE_POINTS}"),
            got: points.len(),
        });
    }
    check_points(points, limits)?;
    check_not_collinear(points, limits)?;
    let (mut rigid, mut bow, mut quadratic) = (0.0, 0.0, 0.0);
    for i in 0..points.len() {
        let rest: Vec<Point> = points
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != i)
            .map(|(_, p)| p.clone())
            .collect();
        let frame = fit_unchecked(&rest);
        let height = height_error(&frame, &points[i]);
        let (x, y) = (points[i].user.x, points[i].user.y);
        rigid += height * height;
        bow += (height - fit_surface(&frame, &rest, Shape::Bow).height_mm(x, y)).powi(2);
        quadratic +=
            (height - fit_surface(&frame, &rest, Shape::Quadratic).height_mm(x, y)).powi(2);
    }
    let n = points.len() as f64;
    let [rigid, bow, quadratic] = [rigid, bow, quadratic].map(|sum| (sum / n).sqrt());
    // The simpler shape unless the full quadratic is judged as surely and predicts clearly
    // better still.
    let judged = Shape::Quadratic.terms().len() + JUDGES < points.len();
    let (shape, best) = if judged && quadratic < MARGIN * bow {
        (Shape::Quadratic, quadratic)
    } else {
        (Shape::Bow, bow)
    };
    let frame = fit_unchecked(points);
    Ok(SurfaceChoice {
        correction: (best < MARGIN * rigid).then(|| fit_surface(&frame, points, shape)),
        leave_one_out_rigid_mm: rigid,
        leave_one_out_bow_mm: bow,
        leave_one_out_quadratic_mm: quadratic,
    })
}

/// How far above its user point (along the frame's z) a marker was touched, mm.
fn height_error(frame: &Frame, p: &Point) -> f64 {
    frame.to_user(&p.robot).z - p.user.z
}

/// Least squares of `shape`'s terms to the markers' height errors over `frame`.
fn fit_surface(frame: &Frame, points: &[Point], shape: Shape) -> SurfaceCorrection {
    let (lo, hi) = points.iter().fold(
        ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
        |(lo, hi), p| {
            (
                [lo[0].min(p.user.x), lo[1].min(p.user.y)],
                [hi[0].max(p.user.x), hi[1].max(p.user.y)],
            )
        },
    );
    let mut surface = SurfaceCorrection {
        centre_mm: [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0],
        // The markers are not collinear, so they span more than a point.
        scale_mm: ((hi[0] - lo[0]).max(hi[1] - lo[1]) / 2.0).max(1.0),
        half_size_mm: [(hi[0] - lo[0]) / 2.0, (hi[1] - lo[1]) / 2.0],
        coefficients_mm: [0.0; 6],
    };
    let terms = shape.terms();
    let rows: Vec<[f64; 6]> = points
        .iter()
        .map(|p| basis(&surface, p.user.x, p.user.y))
        .collect();
    let a = DMatrix::from_fn(rows.len(), terms.len(), |i, j| rows[i][terms[j]]);
    let b = DVector::from_iterator(points.len(), points.iter().map(|p| height_error(frame, p)));
    // A layout whose markers lie on two lines leaves some terms undetermined; the SVD's
    // least-norm answer sets those to nothing rather than to noise.
    if let Ok(c) = a.svd(true, true).solve(&b, 1e-9) {
        for (&k, v) in terms.iter().zip(c.iter()) {
            surface.coefficients_mm[k] = *v;
        }
    }
    surface
}

/// Which terms of the quadratic a correction may use.
#[derive(Clone, Copy)]
enum Shape {
    /// 1, s, t, s², t²: a table bowed along user x and y, the common case; one term fewer
    /// to fit, so nine markers judge it more surely.
    Bow,
    /// All six, the twist s t too.
    Quadratic,
}

impl Shape {
    /// Indices into [`basis`].
    fn terms(self) -> &'static [usize] {
        match self {
            Shape::Bow => &[0, 1, 2, 3, 5],
            Shape::Quadratic => &[0, 1, 2, 3, 4, 5],
        }
    }
}

fn basis(surface: &SurfaceCorrection, x: f64, y: f64) -> [f64; 6] {
    let s = (x - surface.centre_mm[0]) / surface.scale_mm;
    let t = (y - surface.centre_mm[1]) / surface.scale_mm;
    [1.0, s, t, s * s, s * t, t * t]
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn frame() -> Frame {
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.4);
        Frame::new(*r.matrix(), Vector3::new(350.0, -120.0, 15.0)).unwrap()
    }

    /// Nine markers on a 600 × 400 grid, touched on a table that bows `bow` mm at its centre,
    /// with a small deterministic touch error.
    fn touched(bow: f64) -> Vec<Point> {
        (0..9)
            .map(|i| {
                let (x, y) = (f64::from(i % 3) * 300.0, f64::from(i / 3) * 200.0);
                let n2 = ((x - 300.0) / 350.0).powi(2) + ((y - 200.0) / 250.0).powi(2);
                // Scattered, not smooth over the grid: a quadratic must not find shape in it.
                let noise = 0.01 * [0.3, -1.1, 0.8, 1.4, -0.2, -0.9, 0.6, -1.3, 0.1][i as usize];
                let on_table = Vector3::new(x, y, bow * (1.0 - n2) + noise);
                Point {
                    name: format!("G{}", i + 1),
                    user: Vector3::new(x, y, 0.0),
                    robot: frame().to_robot(&on_table),
                }
            })
            .collect()
    }

    #[test]
    fn a_bowed_table_is_corrected_where_no_marker_was() {
        let points = touched(0.3);
        let choice = choose_surface(&points, &Limits::default()).unwrap();
        let correction = choice.correction.expect("a bow is chosen");
        let rigid = fit_unchecked(&points);
        // Between the markers, where the table really is against where each frame sends the tip.
        let (mut rigid_err, mut corrected_err) = (0.0f64, 0.0f64);
        for (x, y) in [
            (150.0f64, 100.0f64),
            (450.0, 300.0),
            (150.0, 300.0),
            (450.0, 100.0),
        ] {
            let n2 = ((x - 300.0) / 350.0).powi(2) + ((y - 200.0) / 250.0).powi(2);
            let real = frame().to_robot(&Vector3::new(x, y, 0.3 * (1.0 - n2)));
            let u = Vector3::new(x, y, 0.0);
            rigid_err = rigid_err.max((rigid.to_robot(&u) - real).norm());
            corrected_err = corrected_err.max((correction.to_robot(&rigid, &u) - real).norm());
        }
        assert!(
            corrected_err * 2.0 < rigid_err,
            "{corrected_err} vs {rigid_err}"
        );
    }

    /// A table twisted by `twist` mm at its corners, touched at an n × 3 grid.
    fn twisted(columns: u32, twist: f64) -> Vec<Point> {
        (0..columns * 3)
            .map(|i| {
                let x = f64::from(i % columns) * 600.0 / f64::from(columns - 1);
                let y = f64::from(i / columns) * 200.0;
                let z = twist * (x - 300.0) / 300.0 * (y - 200.0) / 200.0;
                Point {
                    name: format!("G{}", i + 1),
                    user: Vector3::new(x, y, 0.0),
                    robot: frame().to_robot(&Vector3::new(x, y, z)),
                }
            })
            .collect()
    }

    #[test]
    fn a_twist_is_corrected_from_ten_markers_and_never_from_nine() {
        let twist = |points: &[Point]| {
            choose_surface(points, &Limits::default())
                .unwrap()
                .correction
                .map(|c| c.coefficients_mm[4])
        };
        // From twelve markers the s t term takes the twist (0.3 mm · 300 / 300 · 300 / 200).
        let c = twist(&twisted(4, 0.3)).expect("a twist is chosen from twelve markers");
        assert!((c - 0.45).abs() < 1e-6, "{c}");
        // From nine only the bow is judged surely, and it has no twist term.
        assert!(twist(&twisted(3, 0.3)).is_none_or(|c| c == 0.0));
    }

    #[test]
    fn a_flat_table_gets_no_correction_and_too_few_markers_are_refused() {
        let choice = choose_surface(&touched(0.0), &Limits::default()).unwrap();
        assert!(choice.correction.is_none(), "{choice:?}");
        assert!(matches!(
            choose_surface(&touched(0.3)[..8], &Limits::default()),
            Err(CalibError::PointCount { got: 8, .. })
        ));
    }
}
