//! What to do next during capture (docs/calibration-math.md, "Advice from the fourth
//! touch"): compute now, when a frame from the touches so far is expected to reach the
//! station's target everywhere on the work area; else the one touch (a marker not touched yet,
//! or one touched again) that lowers the expected **worst** RP over the work area the most,
//! since a target is a promise for every point of the table, not for its average. Each
//! candidate is the first-order forecast ([`super::error_map`]) of the plan with that touch
//! added, so the advice costs one heat map per marker: tens of microseconds.

use nalgebra::Vector3;
use serde::Serialize;

use super::error_map::{self, WorkArea};
use super::touches::noisy_touches;
use super::{CalibError, Method};

/// A marker of the session with how many touches it has so far (0: not touched yet).
#[derive(Clone, Debug)]
pub struct PlannedMarker<'a> {
    pub name: &'a str,
    /// Where the layout puts it, user frame, mm.
    pub user: Vector3<f64>,
    pub touches: usize,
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
}

/// The advice with the figures it rests on.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Advice {
    #[serde(flatten)]
    pub action: Action,
    /// The expected worst RP over the work area of a frame computed from the touches so far,
    /// mm; null while they cannot define one.
    pub worst_now_mm: Option<f64>,
    /// The same after the advised touch, mm (for `compute`: now).
    pub worst_after_mm: Option<f64>,
    /// The station's target, mm, when one is set.
    pub target_mm: Option<f64>,
}

/// What to do next with `markers` fitted by `method`, each touch with height σ `sigma_mm` on
/// a robot of σ `robot_sigma_mm`, over `area`, against `target_mm`.
pub fn advise(
    method: Method,
    markers: &[PlannedMarker<'_>],
    sigma_mm: f64,
    robot_sigma_mm: f64,
    area: WorkArea,
    target_mm: Option<f64>,
) -> Result<Advice, CalibError> {
    let worst = |extra: Option<usize>| -> Option<f64> {
        let plan: Vec<(Vector3<f64>, usize)> = markers
            .iter()
            .enumerate()
            .map(|(i, m)| (m.user, m.touches + usize::from(extra == Some(i))))
            .filter(|&(_, k)| k > 0)
            .collect();
        let noisy = noisy_touches(method, &plan, sigma_mm);
        error_map::error_map(method, &noisy, robot_sigma_mm, area)
            .ok()
            .map(|map| map.max_rp_mm)
    };
    let worst_now_mm = worst(None);
    if let (Some(now), Some(target)) = (worst_now_mm, target_mm)
        && now <= target
    {
        return Ok(Advice {
            action: Action::Compute,
            worst_now_mm,
            worst_after_mm: worst_now_mm,
            target_mm,
        });
    }
    let best = (0..markers.len())
        .filter_map(|i| worst(Some(i)).map(|w| (i, w)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    let Some((i, after)) = best else {
        return Err(CalibError::PointCount {
            method: method.name(),
            expected: "markers that define a frame with one more touch".into(),
            got: markers.iter().filter(|m| m.touches > 0).count(),
        });
    };
    let m = &markers[i];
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
        worst_now_mm,
        worst_after_mm: Some(after),
        target_mm,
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
            })
            .collect()
    }

    fn area() -> WorkArea {
        let users: Vec<Vector3<f64>> = FIVE
            .iter()
            .map(|&(_, x, y)| Vector3::new(x, y, 0.0))
            .collect();
        WorkArea::around(&users)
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
        assert!(a.worst_after_mm.unwrap() < a.worst_now_mm.unwrap());
    }

    #[test]
    fn with_every_marker_touched_the_touch_that_lowers_the_worst_most_is_repeated() {
        let a = advice([1; 5], None);
        let Action::TouchAgain { marker, touches } = &a.action else {
            panic!("{a:?}");
        };
        // On the symmetric five a corner touched again helps its own corner, not the worst
        // of the other three; the centre lowers the height under every corner at once.
        assert_eq!(marker, "P5");
        assert_eq!(*touches, 1);
        // The chosen touch is the best of all five.
        let after = a.worst_after_mm.unwrap();
        for i in 0..5 {
            let mut t = [1; 5];
            t[i] = 2;
            let other = advise(Method::BestFit, &plan(t), 0.04, 0.03, area(), Some(0.0))
                .unwrap()
                .worst_now_mm
                .unwrap();
            assert!(after <= other + 1e-12, "{after} vs {other} for P{}", i + 1);
        }
    }

    #[test]
    fn a_reached_target_says_compute_even_with_a_marker_untouched() {
        let now = advice([1, 1, 1, 1, 0], None).worst_now_mm.unwrap();
        let a = advice([1, 1, 1, 1, 0], Some(now + 1e-6));
        assert_eq!(a.action, Action::Compute);
        let b = advice([1, 1, 1, 1, 0], Some(now - 1e-6));
        assert_ne!(b.action, Action::Compute);
    }

    #[test]
    fn touches_that_cannot_define_a_frame_yet_still_get_advice() {
        // Two markers, each twice: a line, no frame now; a third marker makes one.
        let a = advice([2, 2, 0, 0, 0], Some(0.1));
        assert_eq!(a.worst_now_mm, None);
        assert!(matches!(a.action, Action::Touch { .. }), "{a:?}");
    }
}
