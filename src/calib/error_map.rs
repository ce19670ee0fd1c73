//! The expected positioning error over the work area, for the heat map before the first
//! capture: the forecast's RP of a re-taught frame ([`prediction`]) at the centre of every cell
//! of a grid over a rectangle of the user frame's plane.
//!
//! The rectangle is the work area the caller gives (for the wizard: the one every layout's
//! markers span with a margin round it, so that layouts compare over the same table), and the
//! map shows both where the markers hold the frame and how the error grows beyond them (a fit
//! is tied down inside its markers and extrapolates outside).

use nalgebra::{Vector2, Vector3};
use serde::Serialize;

use super::prediction::{self, NoisyMarker, RP_PER_SIGMA};
use super::{CalibError, Method};

/// The margin round the markers, as a share of the longer side of their rectangle.
pub const MARGIN_SHARE: f64 = 0.1;
/// Cells along the longer side of the map; the shorter side gets as many as keep them square.
pub const CELLS_ALONG: usize = 24;

/// A rectangle of the user frame's plane, mm.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct WorkArea {
    pub x_min_mm: f64,
    pub x_max_mm: f64,
    pub y_min_mm: f64,
    pub y_max_mm: f64,
}

impl WorkArea {
    /// The rectangle `markers` span, without a margin; none without markers.
    pub fn spanned(markers: &[Vector3<f64>]) -> Option<Self> {
        let (lo, hi) = markers.iter().fold(
            (
                Vector2::repeat(f64::INFINITY),
                Vector2::repeat(f64::NEG_INFINITY),
            ),
            |(lo, hi), m| (lo.inf(&m.xy()), hi.sup(&m.xy())),
        );
        lo.x.is_finite().then_some(Self {
            x_min_mm: lo.x,
            x_max_mm: hi.x,
            y_min_mm: lo.y,
            y_max_mm: hi.y,
        })
    }

    /// The rectangle `markers` span with [`MARGIN_SHARE`] round it; at least 1 mm wide.
    pub fn around(markers: &[Vector3<f64>]) -> Self {
        let Some(spanned) = Self::spanned(markers) else {
            return Self {
                x_min_mm: 0.0,
                x_max_mm: 1.0,
                y_min_mm: 0.0,
                y_max_mm: 1.0,
            };
        };
        let margin = (spanned.size().max() * MARGIN_SHARE).max(0.5);
        Self {
            x_min_mm: spanned.x_min_mm - margin,
            x_max_mm: spanned.x_max_mm + margin,
            y_min_mm: spanned.y_min_mm - margin,
            y_max_mm: spanned.y_max_mm + margin,
        }
    }

    /// Whether `at` (user x, y, mm) lies on the area, edges included; never for NaN.
    pub fn contains(&self, at: Vector2<f64>) -> bool {
        (self.x_min_mm..=self.x_max_mm).contains(&at.x)
            && (self.y_min_mm..=self.y_max_mm).contains(&at.y)
    }

    fn size(&self) -> Vector2<f64> {
        Vector2::new(self.x_max_mm - self.x_min_mm, self.y_max_mm - self.y_min_mm)
    }
}

/// The expected RP of a re-taught frame over a work area, mm.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct ErrorMap {
    pub area: WorkArea,
    /// One row per cell along y (from `y_min_mm` up), one value per cell along x (from
    /// `x_min_mm`), each at the cell's centre, mm.
    pub rp_mm: Vec<Vec<f64>>,
    /// The smallest and largest value of the map, mm.
    pub min_rp_mm: f64,
    pub max_rp_mm: f64,
}

/// The map over `area` of `method` fitted over `markers` on a robot whose own σ is
/// `robot_sigma_mm` (the same everywhere: the reference gives one figure for the robot).
pub fn error_map(
    method: Method,
    markers: &[NoisyMarker],
    robot_sigma_mm: f64,
    area: WorkArea,
) -> Result<ErrorMap, CalibError> {
    let mut rp_mm = Vec::new();
    for row_centres in cell_centres(area) {
        let mut row = Vec::with_capacity(row_centres.len());
        for at in row_centres {
            let frame_sigma =
                prediction::frame_sigma_at(method, markers, &Vector3::new(at.x, at.y, 0.0))?;
            row.push(RP_PER_SIGMA * robot_sigma_mm.hypot(frame_sigma));
        }
        rp_mm.push(row);
    }
    let values = || rp_mm.iter().flatten().copied();
    let min_rp_mm = values().fold(f64::INFINITY, f64::min);
    let max_rp_mm = values().fold(f64::NEG_INFINITY, f64::max);
    Ok(ErrorMap {
        area,
        rp_mm,
        min_rp_mm,
        max_rp_mm,
    })
}

/// The centre of every cell of the map over `area`: one row per cell along y (from
/// `y_min_mm` up), one centre per cell along x, mm.
pub fn cell_centres(area: WorkArea) -> Vec<Vec<Vector2<f64>>> {
    let size = area.size();
    let cell = size.max() / CELLS_ALONG as f64;
    let (nx, ny) = (cells(size.x, cell), cells(size.y, cell));
    let (dx, dy) = (size.x / nx as f64, size.y / ny as f64);
    (0..ny)
        .map(|j| {
            let y = area.y_min_mm + (j as f64 + 0.5) * dy;
            (0..nx)
                .map(|i| Vector2::new(area.x_min_mm + (i as f64 + 0.5) * dx, y))
                .collect()
        })
        .collect()
}

/// How many cells of side `cell` cover `length`: at least one.
fn cells(length: f64, cell: f64) -> usize {
    ((length / cell).round() as usize).clamp(1, CELLS_ALONG)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map_of(markers: &[NoisyMarker], robot_sigma_mm: f64) -> ErrorMap {
        let users: Vec<Vector3<f64>> = markers.iter().map(|m| m.user).collect();
        error_map(
            Method::BestFit,
            markers,
            robot_sigma_mm,
            WorkArea::around(&users),
        )
        .unwrap()
    }

    fn five(sigma_mm: f64) -> Vec<NoisyMarker> {
        [
            (0.0, 0.0),
            (200.0, 0.0),
            (200.0, 100.0),
            (0.0, 100.0),
            (100.0, 50.0),
        ]
        .iter()
        .map(|&(x, y)| NoisyMarker {
            user: Vector3::new(x, y, 0.0),
            sigma_mm,
        })
        .collect()
    }

    #[test]
    fn the_map_covers_the_markers_with_a_margin_in_square_cells() {
        let map = map_of(&five(0.04), 0.03);
        assert_eq!(
            map.area,
            WorkArea {
                x_min_mm: -20.0,
                x_max_mm: 220.0,
                y_min_mm: -20.0,
                y_max_mm: 120.0,
            }
        );
        assert_eq!(map.rp_mm.len(), 14);
        assert!(map.rp_mm.iter().all(|row| row.len() == CELLS_ALONG));
    }

    #[test]
    fn the_error_is_least_at_the_markers_centre_and_grows_beyond_them() {
        let map = map_of(&five(0.04), 0.03);
        let centre = map.rp_mm[7][12];
        let corner = map.rp_mm[0][0];
        assert!(
            (centre - map.min_rp_mm).abs() < 1e-3,
            "{centre} vs {}",
            map.min_rp_mm
        );
        assert_eq!(corner, map.max_rp_mm);
        // At the centre the plane fit weighs each of the five captures 1/5.
        let expected = RP_PER_SIGMA * (0.03f64.powi(2) + 0.04f64.powi(2) / 5.0).sqrt();
        assert!((centre - expected).abs() < 2e-3, "{centre} vs {expected}");
    }

    #[test]
    fn noiseless_captures_map_the_robot_alone() {
        let map = map_of(&five(0.0), 0.03);
        assert!((map.max_rp_mm - map.min_rp_mm).abs() < 1e-12);
        assert!((map.max_rp_mm - RP_PER_SIGMA * 0.03).abs() < 1e-12);
    }
}
