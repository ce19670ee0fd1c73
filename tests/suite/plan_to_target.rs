//! Reach a target, then stop, on the simulator: for a target of 1.2 × the robot's reference
//! repeatability, follow the capture screen's advice until it says "target reached", then
//! verify by an ISO 9283 run that re-teaches that plan of touches every cycle; a close layout
//! over the wide table gets there by adding markers.

use uframe::calib::Method;
use uframe::study::{Layout, Marker, NewMarkers, PlanReport, reach_target};

use crate::common::simulator::seeded;

const TARGET_RATIO: f64 = 1.2;
const CYCLES: usize = 100;
/// More touches than any procedure here needs; reaching it means the advice never said compute.
const MAX_TOUCHES: usize = 150;
/// A measured RP_all ratio at 100 cycles scatters by about ±5 % (±10 % at 30 cycles, README);
/// the target is a promise for the worst point of the work area, so the check poses inside it
/// come in under it, and the tolerance only has to cover that scatter.
const TOLERANCE: f64 = 0.1;

fn procedures(layout: Layout) -> [(&'static str, Method, Vec<Marker>); 3] {
    [
        ("three-point", Method::ThreePoint, layout.three()),
        ("five-point best fit", Method::BestFit, layout.five()),
        ("nine-point best fit", Method::BestFit, layout.nine()),
    ]
}

fn line(name: &str, r: &PlanReport) -> String {
    let per_marker: Vec<String> = r.touches.iter().map(|(m, k)| format!("{m}×{k}")).collect();
    format!(
        "| {} | {name} | {} | {} | {:.3} | {:.3} | {:.2} |",
        r.layout.name(),
        r.total_touches,
        per_marker.join(" "),
        r.expected_worst_mm.unwrap_or(f64::NAN),
        r.rp_all_mm,
        r.ratio_to_reference.unwrap_or(f64::NAN),
    )
}

/// The close five checked over the wide table (its five poses and work area), from the wide
/// five's P1 as the built-in `iso5-close` and `iso5-wide` share it: its own markers extrapolate
/// to the far corner, where no touch of them helps much, so the advice adds markers there
/// (A1, A2, …) and reaches the wide table's target with them in fewer touches than the
/// same advice held to the layout's markers takes.
#[tokio::test]
async fn a_close_layout_reaches_a_wide_tables_target_sooner_by_adding_markers() {
    let shift = Layout::Wide.five()[0].user - Layout::Close.five()[0].user;
    let close: Vec<Marker> = Layout::Close
        .five()
        .into_iter()
        .map(|m| Marker {
            user: m.user + shift,
            ..m
        })
        .collect();
    let mut runs = Vec::new();
    for new_markers in [NewMarkers::Allowed, NewMarkers::None] {
        let r = reach_target(
            &seeded(1),
            Layout::Wide,
            (Method::BestFit, &close, new_markers),
            TARGET_RATIO,
            MAX_TOUCHES,
            CYCLES,
        )
        .await
        .unwrap();
        eprintln!(
            "{}",
            line(&format!("close five, new markers {new_markers:?}"), &r)
        );
        runs.push(r);
    }
    let (added, held) = (&runs[0], &runs[1]);
    let new = added
        .touches
        .iter()
        .filter(|(m, _)| m.starts_with('A'))
        .count();
    assert!(new >= 1, "{added:?}");
    assert_eq!(held.markers, 5, "{held:?}");
    let ratio = added.ratio_to_reference.unwrap();
    assert!(
        added.reached && ratio <= TARGET_RATIO * (1.0 + TOLERANCE),
        "{added:?}"
    );
    assert!(
        added.total_touches + new < held.total_touches,
        "touches and placements {} + {new} against {}",
        added.total_touches,
        held.total_touches
    );
}

#[tokio::test]
async fn following_the_advice_reaches_1_2_times_the_reference_on_every_layout() {
    let mut table = vec![
        "| layout | procedure | touches | per marker | expected worst (mm) | RP_all (mm) | ratio |"
            .to_string(),
    ];
    let mut failures = Vec::new();
    for layout in [Layout::Close, Layout::Wide] {
        for (name, method, markers) in procedures(layout) {
            let robot = seeded(1);
            let r = reach_target(
                &robot,
                layout,
                (method, &markers, NewMarkers::Allowed),
                TARGET_RATIO,
                MAX_TOUCHES,
                CYCLES,
            )
            .await
            .unwrap();
            table.push(line(name, &r));
            let ratio = r.ratio_to_reference.unwrap();
            if !r.reached || ratio > TARGET_RATIO * (1.0 + TOLERANCE) {
                failures.push(format!("{} {name}: {r:?}", layout.name()));
            }
        }
    }
    eprintln!(
        "target {TARGET_RATIO} × the reference, seed 1, {CYCLES} cycles:\n{}",
        table.join("\n")
    );
    assert!(failures.is_empty(), "{failures:#?}");
}
