//! Where a marker the layout does not have would help most ("add a marker near (x, y)"): the
//! place on the work area whose one touch lowers the expected mean RP of a plane fit the most.
//! Candidates are the heat map's cell centres rounded to [`ROUND_MM`], so the operator measures
//! a round figure on the drawing, kept [`MIN_SPACING_MM`] from every marker the session has.
//! Each candidate costs one rank-one update and one pass over the cells
//! ([`PlaneTouches::with`]).

use nalgebra::Vector2;

use super::advice::ExpectedRp;
use super::error_map::WorkArea;
use super::plane_forecast::PlaneTouches;

/// The closest a new marker may be to a marker of the session, mm: a touch probe's marker is
/// about 20 mm across, and two markers closer than this would be one touch taken twice.
pub const MIN_SPACING_MM: f64 = 30.0;

/// A new marker's position is rounded to this, mm.
pub const ROUND_MM: f64 = 10.0;

/// Placing a new marker costs the operator more than touching one that is on the table: it is
/// advised only when its touch lowers the expected mean RP this many times more than the best
/// touch of a marker the session has.
pub const GAIN_OVER_A_TOUCH: f64 = 2.0;

/// The most markers one session may add: beyond a dozen the advice has long since said
/// "compute", and each marker costs the operator a placement.
pub const MAX_ADDED: usize = 12;

/// The name of the `k`-th marker a session adds (from 1): A1, A2, …
pub fn added_name(k: usize) -> String {
    format!("A{k}")
}

/// Why a position cannot take a new marker.
#[derive(Clone, Debug, PartialEq)]
pub enum PlaceError {
    /// Outside the rectangle a new marker may lie on (the wizard's: the one every layout's
    /// markers span).
    Outside { area: WorkArea },
    /// Nearer than [`MIN_SPACING_MM`] to marker `near` (its index in `markers`).
    TooClose { near: usize, distance_mm: f64 },
}

/// Whether `at` (user x, y, mm) may take a new marker beside `markers` on `area`.
pub fn check_place(
    at: Vector2<f64>,
    markers: &[Vector2<f64>],
    area: WorkArea,
) -> Result<(), PlaceError> {
    if !area.contains(at) {
        return Err(PlaceError::Outside { area });
    }
    let nearest = markers
        .iter()
        .map(|m| (m - at).norm())
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(&b.1));
    match nearest {
        Some((near, distance_mm)) if distance_mm < MIN_SPACING_MM => {
            Err(PlaceError::TooClose { near, distance_mm })
        }
        _ => Ok(()),
    }
}

/// The place for one new marker, touched once, that lowers the expected mean RP over `cells`
/// the most, with that expected RP; none when no candidate may take a marker or the touches
/// cannot define a plane with it. The cell centres first, then round the best so far on a grid
/// of half the spacing each time, down to [`ROUND_MM`] (the mean is smooth over the table): a
/// few dozen candidates more, whatever the table's size.
pub fn best_new_marker(
    touches: &PlaneTouches,
    cells: &[Vector2<f64>],
    area: WorkArea,
    markers: &[Vector2<f64>],
    sigma_mm: f64,
    robot_sigma_mm: f64,
) -> Option<(Vector2<f64>, ExpectedRp)> {
    let best = |candidates: &mut dyn Iterator<Item = Vector2<f64>>| {
        candidates
            .map(|c| (c / ROUND_MM).map(f64::round) * ROUND_MM)
            .filter(|&at| check_place(at, markers, area).is_ok())
            .filter_map(|at| {
                let rp = touches
                    .with(at, 1)
                    .expected_rp(cells, sigma_mm, robot_sigma_mm)?;
                Some((at, rp))
            })
            .min_by(|a, b| a.1.mean_mm.total_cmp(&b.1.mean_mm))
    };
    let mut found = best(&mut cells.iter().copied())?;
    // The cells' spacing: the nearest other centre along x or y.
    let mut step = cells
        .iter()
        .map(|c| (c - cells[0]).abs().max())
        .filter(|&d| d > 0.0)
        .fold(f64::INFINITY, f64::min)
        / 2.0;
    while step.is_finite() && step >= ROUND_MM / 2.0 {
        let centre = found.0;
        let mut near = (-1..=1).flat_map(|i| {
            (-1..=1).map(move |j| centre + Vector2::new(f64::from(i), f64::from(j)) * step)
        });
        if let Some(better) = best(&mut near).filter(|b| b.1.mean_mm < found.1.mean_mm) {
            found = better;
        }
        step /= 2.0;
    }
    Some(found)
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;

    use super::*;
    use crate::calib::error_map;

    /// The ISO five over 200 × 150 mm, each touched once, on a work area of 600 × 400 mm.
    fn close_five() -> (PlaneTouches, Vec<Vector2<f64>>, WorkArea) {
        let users = [
            (0.0, 0.0),
            (200.0, 0.0),
            (200.0, 150.0),
            (0.0, 150.0),
            (100.0, 75.0),
        ]
        .map(|(x, y)| Vector2::new(x, y));
        let plan: Vec<(Vector3<f64>, usize)> = users
            .iter()
            .map(|u| (Vector3::new(u.x, u.y, 0.0), 1))
            .collect();
        (
            PlaneTouches::of(&plan),
            users.to_vec(),
            WorkArea {
                x_min_mm: 0.0,
                x_max_mm: 600.0,
                y_min_mm: 0.0,
                y_max_mm: 400.0,
            },
        )
    }

    #[test]
    fn a_close_layout_on_a_wide_table_gets_a_marker_at_the_far_corner() {
        let (touches, markers, area) = close_five();
        let cells: Vec<Vector2<f64>> = error_map::cell_centres(area)
            .into_iter()
            .flatten()
            .collect();
        let (at, after) = best_new_marker(&touches, &cells, area, &markers, 0.04, 0.03).unwrap();
        assert!(at.x > 500.0 && at.y > 300.0, "{at:?}");
        assert_eq!(at, (at / ROUND_MM).map(f64::round) * ROUND_MM, "rounded");
        let now = touches.expected_rp(&cells, 0.04, 0.03).unwrap();
        assert!(after.mean_mm < now.mean_mm && after.worst_mm < now.worst_mm);
        // It is the best of every place on a 10 mm grid that may take a marker.
        for i in 0..=60 {
            for j in 0..=40 {
                let p = Vector2::new(f64::from(i) * 10.0, f64::from(j) * 10.0);
                if check_place(p, &markers, area).is_ok() {
                    let other = touches.with(p, 1).expected_rp(&cells, 0.04, 0.03).unwrap();
                    assert!(after.mean_mm <= other.mean_mm + 1e-12, "{p:?}");
                }
            }
        }
    }

    #[test]
    fn places_outside_the_area_or_on_a_marker_are_refused() {
        let (_, markers, area) = close_five();
        assert_eq!(
            check_place(Vector2::new(300.0, 200.0), &markers, area),
            Ok(())
        );
        assert_eq!(
            check_place(Vector2::new(-1.0, 200.0), &markers, area),
            Err(PlaceError::Outside { area })
        );
        assert_eq!(
            check_place(Vector2::new(f64::NAN, 200.0), &markers, area),
            Err(PlaceError::Outside { area })
        );
        let Err(PlaceError::TooClose { near, distance_mm }) =
            check_place(Vector2::new(210.0, 150.0), &markers, area)
        else {
            panic!("next to P3");
        };
        assert_eq!((near, distance_mm), (2, 10.0));
    }

    #[test]
    fn no_place_is_offered_when_every_candidate_is_too_close() {
        let (touches, _, area) = close_five();
        let cells = [Vector2::new(100.0, 100.0)];
        let markers = [Vector2::new(105.0, 100.0)];
        assert_eq!(
            best_new_marker(&touches, &cells, area, &markers, 0.04, 0.03),
            None
        );
    }
}
