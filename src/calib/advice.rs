//! What to do next during capture (docs/calibration-math.md, "Advice from the fourth
//! touch"): compute now, when a frame from the touches so far is expected to reach the
//! station's target everywhere on the work area (its **worst** expected RP, since a target is a
//! promise for every point of the table); else the one touch (a marker not touched yet, or one
//! touched again) that lowers the **mean** expected RP over the work area the most. Ranked by
//! the worst, the corners of a symmetric layout tie: one touch lowers one corner, the worst
//! stays at another, and only the centre ever helps, so a worst-first advice keeps touching
//! the centre and never gets there (measured on the simulator: 146 touches of P5). Each
//! candidate is the first-order forecast ([`super::error_map`]) of the plan with that touch
//! added, for the plane fits in closed form ([`super::plane_forecast`]). For a plane fit a
//! marker the session does not have may be advised instead ([`super::new_marker`]): where its
//! touch lowers the mean [`GAIN_OVER_A_TOUCH`] times more than the best touch of a marker the
//! session has, touched or not.

use nalgebra::{Vector2, Vector3};
use serde::Serialize;

use super::error_map::{self, WorkArea};
use super::new_marker::{GAIN_OVER_A_TOUCH, MAX_ADDED, best_new_marker};
use super::plane_forecast::PlaneTouches;
use super::touches::noisy_touches;
use super::{CalibError, Method};

/// A marker of the session with how many touches it has so far (0: not touched yet).
#[derive(Clone, Debug)]
pub struct PlannedMarker<'a> {
    pub name: &'a str,
    /// Where the layout puts it, user frame, mm.
    pub user: Vector3<f64>,
    pub touches: usize,
    /// Added to the session on an earlier advice, not the layout's.
    pub added: bool,
}

/// The advised next step.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
#[serde(tag = "action", rename_all = "snake_case")]
pub enum Action {
    /// The touches so far reach the target: compute the frame now.
    Compute,
    /// Touch a marker that has no touch yet, at (x, y) mm on the table.
    Touch {
        marker: String,
        x_mm: f64,
        y_mm: f64,
    },
    /// Touch a marker once more (it has `touches` so far).
    TouchAgain { marker: String, touches: usize },
    /// Place a marker the layout does not have near (x, y) mm on the table and touch it.
    AddMarker { x_mm: f64, y_mm: f64 },
}

/// The expected RP of a plan over the work area: its worst and its mean cell, mm.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct ExpectedRp {
    pub worst_mm: f64,
    pub mean_mm: f64,
}

/// The advice with the figures it rests on.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Advice {
    #[serde(flatten)]
    pub action: Action,
    /// Over the work area, of a frame computed from the touches so far; null while they cannot
    /// define one.
    pub now: Option<ExpectedRp>,
    /// The same after the advised touch (for `compute`: now).
    pub after: Option<ExpectedRp>,
    /// The station's target, mm, when one is set: compared with the worst.
    pub target_mm: Option<f64>,
}

/// What to do next with `markers` fitted by `method`, each touch with height σ `sigma_mm` on
/// a robot of σ `robot_sigma_mm`, over `area`, against `target_mm`; a new marker may lie on
/// `places` (none: the session's markers only).
pub fn advise(
    method: Method,
    markers: &[PlannedMarker<'_>],
    sigma_mm: f64,
    robot_sigma_mm: f64,
    (area, places): (WorkArea, Option<WorkArea>),
    target_mm: Option<f64>,
) -> Result<Advice, CalibError> {
    let forecast = Forecaster::new(method, markers, sigma_mm, robot_sigma_mm, area);
    let now = forecast.now();
    if let (Some(now), Some(target)) = (now, target_mm)
        && now.worst_mm <= target
    {
        return Ok(Advice {
            action: Action::Compute,
            now: Some(now),
            after: Some(now),
            target_mm,
        });
    }
    let best = (0..markers.len())
        .filter_map(|i| forecast.with_touch_of(i).map(|e| (i, e)))
        .min_by(|a, b| a.1.mean_mm.total_cmp(&b.1.mean_mm));
    let Some((i, after)) = best else {
        return Err(CalibError::PointCount {
            method: method.name(),
            expected: "markers that define a frame with one more touch".into(),
            got: markers.iter().filter(|m| m.touches > 0).count(),
        });
    };
    let m = &markers[i];
    let added = markers.iter().filter(|m| m.added).count();
    let new_marker = now
        .filter(|_| added < MAX_ADDED)
        .zip(places)
        .and_then(|(now, places)| {
            forecast
                .with_new_marker(places)
                .map(|(at, rp)| (now, at, rp))
        })
        .filter(|(now, _, rp)| {
            now.mean_mm - rp.mean_mm > GAIN_OVER_A_TOUCH * (now.mean_mm - after.mean_mm)
        });
    if let Some((_, at, after)) = new_marker {
        return Ok(Advice {
            action: Action::AddMarker {
                x_mm: at.x,
                y_mm: at.y,
            },
            now,
            after: Some(after),
            target_mm,
        });
    }
    let action = if m.touches == 0 {
        Action::Touch {
            marker: m.name.to_owned(),
            x_mm: m.user.x,
            y_mm: m.user.y,
        }
    } else {
        Action::TouchAgain {
            marker: m.name.to_owned(),
            touches: m.touches,
        }
    };
    Ok(Advice {
        action,
        now,
        after: Some(after),
        target_mm,
    })
}

/// The expected RP of the session's touches and of each candidate touch. The plane fits take
/// the closed form with a rank-one update per candidate ([`PlaneTouches`]: one pass over the
/// cells instead of a heat map, whose every cell refits the plane's weights); three points and
/// the landmark methods, with three candidates or none, the heat map.
struct Forecaster<'a> {
    method: Method,
    markers: &'a [PlannedMarker<'a>],
    sigma_mm: f64,
    robot_sigma_mm: f64,
    area: WorkArea,
    /// For the plane fits: the touches so far and the map's cell centres.
    plane: Option<(PlaneTouches, Vec<Vector2<f64>>)>,
}

impl<'a> Forecaster<'a> {
    fn new(
        method: Method,
        markers: &'a [PlannedMarker<'a>],
        sigma_mm: f64,
        robot_sigma_mm: f64,
        area: WorkArea,
    ) -> Self {
        let plane = matches!(method, Method::BestFit | Method::Affine).then(|| {
            let cells = error_map::cell_centres(area)
                .into_iter()
                .flatten()
                .collect();
            (PlaneTouches::of(&plan_of(markers, None)), cells)
        });
        Self {
            method,
            markers,
            sigma_mm,
            robot_sigma_mm,
            area,
            plane,
        }
    }

    fn now(&self) -> Option<ExpectedRp> {
        match &self.plane {
            Some((touches, cells)) => {
                touches.expected_rp(cells, self.sigma_mm, self.robot_sigma_mm)
            }
            None => self.by_map(None),
        }
    }

    /// With one more touch of marker `i`.
    fn with_touch_of(&self, i: usize) -> Option<ExpectedRp> {
        match &self.plane {
            Some((touches, cells)) => touches.with(self.markers[i].user.xy(), 1).expected_rp(
                cells,
                self.sigma_mm,
                self.robot_sigma_mm,
            ),
            None => self.by_map(Some(i)),
        }
    }

    /// The best place on `places` for a marker the session does not have, with the expected RP once it is
    /// touched; plane fits only (three points take exactly three markers, and a landmark is
    /// not touched).
    fn with_new_marker(&self, places: WorkArea) -> Option<(Vector2<f64>, ExpectedRp)> {
        let (touches, cells) = self.plane.as_ref()?;
        let markers: Vec<Vector2<f64>> = self.markers.iter().map(|m| m.user.xy()).collect();
        best_new_marker(
            touches,
            cells,
            places,
            &markers,
            self.sigma_mm,
            self.robot_sigma_mm,
        )
    }

    fn by_map(&self, extra: Option<usize>) -> Option<ExpectedRp> {
        expected_rp(
            self.method,
            &plan_of(self.markers, extra),
            self.sigma_mm,
            self.robot_sigma_mm,
            self.area,
        )
    }
}

/// The markers' plan of touches (user position, count), with one more of marker `extra`.
fn plan_of(markers: &[PlannedMarker<'_>], extra: Option<usize>) -> Vec<(Vector3<f64>, usize)> {
    markers
        .iter()
        .enumerate()
        .map(|(i, m)| (m.user, m.touches + usize::from(extra == Some(i))))
        .collect()
}

/// The expected RP over `area` of a plan of touches (user position, touch count; a count of 0
/// is left out), mm; none while the touched markers cannot define a frame.
pub fn expected_rp(
    method: Method,
    plan: &[(Vector3<f64>, usize)],
    sigma_mm: f64,
    robot_sigma_mm: f64,
    area: WorkArea,
) -> Option<ExpectedRp> {
    let touched: Vec<(Vector3<f64>, usize)> =
        plan.iter().copied().filter(|&(_, k)| k > 0).collect();
    let noisy = noisy_touches(method, &touched, sigma_mm);
    let map = error_map::error_map(method, &noisy, robot_sigma_mm, area).ok()?;
    let cells = map.rp_mm.iter().map(Vec::len).sum::<usize>().max(1);
    Some(ExpectedRp {
        worst_mm: map.max_rp_mm,
        mean_mm: map.rp_mm.iter().flatten().sum::<f64>() / cells as f64,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const FIVE: [(&str, f64, f64); 5] = [
        ("P1", 0.0, 0.0),
        ("P2", 200.0, 0.0),
        ("P3", 200.0, 150.0),
        ("P4", 0.0, 150.0),
        ("P5", 100.0, 75.0),
    ];

    fn plan(touches: [usize; 5]) -> Vec<PlannedMarker<'static>> {
        FIVE.iter()
            .zip(touches)
            .map(|(&(name, x, y), touches)| PlannedMarker {
                name,
                user: Vector3::new(x, y, 0.0),
                touches,
                added: false,
            })
            .collect()
    }

    /// The work area round the ISO five, and the rectangle they span for a new marker.
    fn area() -> (WorkArea, Option<WorkArea>) {
        let users: Vec<Vector3<f64>> = FIVE
            .iter()
            .map(|&(_, x, y)| Vector3::new(x, y, 0.0))
            .collect();
        (WorkArea::around(&users), WorkArea::spanned(&users))
    }

    fn advice(touches: [usize; 5], target_mm: Option<f64>) -> Advice {
        advise(
            Method::BestFit,
            &plan(touches),
            0.04,
            0.03,
            area(),
            target_mm,
        )
        .unwrap()
    }

    #[test]
    fn a_missing_corner_is_touched_before_anything_is_touched_again() {
        // Four touched, P3 (a corner) missing: the fit extrapolates to P3's corner.
        let a = advice([1, 1, 0, 1, 1], None);
        assert_eq!(
            a.action,
            Action::Touch {
                marker: "P3".into(),
                x_mm: 200.0,
                y_mm: 150.0
            }
        );
        let (now, after) = (a.now.unwrap(), a.after.unwrap());
        assert!(after.worst_mm < now.worst_mm && after.mean_mm < now.mean_mm);
    }

    #[test]
    fn with_every_marker_touched_the_touch_that_lowers_the_mean_most_is_repeated() {
        let a = advice([1; 5], None);
        let Action::TouchAgain { touches, .. } = &a.action else {
            panic!("{a:?}");
        };
        assert_eq!(*touches, 1);
        // The chosen touch is the best of all five.
        let after = a.after.unwrap().mean_mm;
        for i in 0..5 {
            let mut t = [1; 5];
            t[i] = 2;
            let other = advice(t, None).now.unwrap().mean_mm;
            assert!(after <= other + 1e-12, "{after} vs {other} for P{}", i + 1);
        }
    }

    #[test]
    fn the_advice_balances_the_touches_instead_of_piling_them_on_one_marker() {
        // Followed for 20 touches of the ISO five, no marker gets more than half of them.
        let mut touches = [1; 5];
        for _ in 0..15 {
            let a = advice(touches, None);
            let (Action::TouchAgain { marker, .. } | Action::Touch { marker, .. }) = &a.action
            else {
                panic!("{a:?}");
            };
            touches[FIVE.iter().position(|(n, ..)| n == marker).unwrap()] += 1;
        }
        assert!(touches.iter().all(|&k| k <= 10), "{touches:?}");
        assert!(
            touches[..4].iter().all(|&k| k >= 2),
            "every corner again: {touches:?}"
        );
    }

    #[test]
    fn the_closed_form_forecast_equals_the_heat_map_on_several_layouts() {
        let layouts: [&[(f64, f64)]; 3] = [
            &[(0.0, 0.0), (200.0, 0.0), (0.0, 150.0)],
            &[
                (0.0, 0.0),
                (300.0, 20.0),
                (280.0, 200.0),
                (10.0, 180.0),
                (150.0, 90.0),
            ],
            &[
                (0.0, 0.0),
                (100.0, 0.0),
                (200.0, 0.0),
                (0.0, 100.0),
                (100.0, 100.0),
                (200.0, 100.0),
            ],
        ];
        for layout in layouts {
            let users: Vec<Vector3<f64>> = layout
                .iter()
                .map(|&(x, y)| Vector3::new(x, y, 0.0))
                .collect();
            let area = WorkArea::around(&users);
            let markers: Vec<PlannedMarker<'_>> = users
                .iter()
                .enumerate()
                .map(|(i, &user)| PlannedMarker {
                    name: "P",
                    user,
                    touches: 1 + i % 2,
                    added: false,
                })
                .collect();
            let forecast = Forecaster::new(Method::BestFit, &markers, 0.04, 0.03, area);
            for extra in [None, Some(0), Some(users.len() - 1)] {
                let fast = match extra {
                    None => forecast.now(),
                    Some(i) => forecast.with_touch_of(i),
                }
                .unwrap();
                let map = forecast.by_map(extra).unwrap();
                assert!(
                    (fast.worst_mm - map.worst_mm).abs() < 1e-9,
                    "{fast:?} vs {map:?}"
                );
                assert!(
                    (fast.mean_mm - map.mean_mm).abs() < 1e-9,
                    "{fast:?} vs {map:?}"
                );
            }
        }
    }

    #[test]
    fn a_reached_target_says_compute_even_with_a_marker_untouched() {
        let now = advice([1, 1, 1, 1, 0], None).now.unwrap().worst_mm;
        let a = advice([1, 1, 1, 1, 0], Some(now + 1e-6));
        assert_eq!(a.action, Action::Compute);
        let b = advice([1, 1, 1, 1, 0], Some(now - 1e-6));
        assert_ne!(b.action, Action::Compute);
    }

    /// The table the built-in layouts span, 600 × 400 mm from the ISO five's P1, as `area`.
    fn wide() -> (WorkArea, Option<WorkArea>) {
        let corners = [(0.0, 0.0), (600.0, 400.0)].map(|(x, y)| Vector3::new(x, y, 0.0));
        (WorkArea::around(&corners), WorkArea::spanned(&corners))
    }

    #[test]
    fn a_close_layout_on_a_wide_table_is_advised_a_new_marker_at_the_far_corner() {
        let a = advise(Method::BestFit, &plan([1; 5]), 0.04, 0.03, wide(), None).unwrap();
        let Action::AddMarker { x_mm, y_mm } = a.action else {
            panic!("{a:?}");
        };
        assert!(x_mm > 500.0 && y_mm > 300.0, "the far corner: {a:?}");
        // Its gain is over twice that of the best touch of a marker on the table.
        let (now, after) = (a.now.unwrap().mean_mm, a.after.unwrap().mean_mm);
        let best_touch = (0..5)
            .map(|i| {
                let mut t = [1; 5];
                t[i] = 2;
                advise(Method::BestFit, &plan(t), 0.04, 0.03, wide(), None)
                    .unwrap()
                    .now
                    .unwrap()
                    .mean_mm
            })
            .fold(f64::INFINITY, f64::min);
        assert!(
            now - after > GAIN_OVER_A_TOUCH * (now - best_touch),
            "{a:?}"
        );
        // A missing corner of the layout helps more than a new marker: it is touched first.
        let b = advise(
            Method::BestFit,
            &plan([1, 1, 0, 1, 1]),
            0.04,
            0.03,
            wide(),
            None,
        );
        assert!(matches!(b.unwrap().action, Action::Touch { .. }));
    }

    #[test]
    fn no_new_marker_on_the_layouts_own_area_or_for_three_points() {
        // The ISO five over its own area: touches of its markers always do as well.
        let mut touches = [1; 5];
        for _ in 0..10 {
            let a = advice(touches, None);
            let Action::TouchAgain { marker, .. } = &a.action else {
                panic!("{a:?}");
            };
            touches[FIVE.iter().position(|(n, ..)| n == marker).unwrap()] += 1;
        }
        // Three points are exactly three markers, whatever the table.
        let three = &plan([1; 5])[..3];
        let a = advise(Method::ThreePoint, three, 0.04, 0.03, wide(), None).unwrap();
        assert!(matches!(a.action, Action::TouchAgain { .. }), "{a:?}");
    }

    #[test]
    fn touches_that_cannot_define_a_frame_yet_still_get_advice() {
        // Two markers, each twice: a line, no frame now; a third marker makes one.
        let a = advice([2, 2, 0, 0, 0], Some(0.1));
        assert_eq!(a.now, None);
        assert!(matches!(a.action, Action::Touch { .. }), "{a:?}");
    }
}
