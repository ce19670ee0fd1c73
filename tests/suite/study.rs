//! `uframe simulate`'s procedure: the study's ordering must come out for several seeds.

use uframe::calib::Method;
use uframe::calib::landmark::LandmarkMethod;
use uframe::robot::sim::{SimConfig, SimRobot};
use uframe::study::{self, Layout, MethodReport, StudyMethod, StudyReport};

use crate::common::simulator::seeded;

async fn run(layout: Layout, seed: u64, cycles: usize) -> StudyReport {
    study::run(&seeded(seed), layout, cycles).await.unwrap()
}

fn method(r: &StudyReport, m: Method, points: usize) -> &MethodReport {
    by(r, StudyMethod::Touched(m), points)
}

fn by(r: &StudyReport, m: StudyMethod, points: usize) -> &MethodReport {
    r.methods
        .iter()
        .find(|x| x.method == m && x.points == points)
        .unwrap()
}

/// The study's first row: one landmark is clearly worst, worst far from it (P1, P2) and best
/// next to it (P3, P4); four landmarks fitted together do at least as well as three touched
/// points, with no hand guiding.
#[tokio::test]
async fn landmarks_take_the_studys_place_in_the_ordering() {
    for seed in 1..=4 {
        let r = run(Layout::Close, seed, 30).await;
        let three = method(&r, Method::ThreePoint, 3).rp_all_mm.unwrap();
        let five = method(&r, Method::BestFit, 5).rp_all_mm.unwrap();
        let single = by(&r, StudyMethod::Seen(LandmarkMethod::SingleLandmark), 1);
        let four = by(&r, StudyMethod::Seen(LandmarkMethod::MultiLandmark), 4)
            .rp_all_mm
            .unwrap();
        let one = single.rp_all_mm.unwrap();
        let rp = single.rp_mm.as_ref().unwrap();
        let ctx = format!(
            "seed {seed}: 1 landmark {one:.3} {rp:.2?}, 4 landmarks {four:.3}, 3-pt {three:.3}, \
             5-pt {five:.3}"
        );
        assert!(one >= 3.0 * three && three > five, "{ctx}");
        assert!(rp[0].max(rp[1]) > rp[2].max(rp[3]), "{ctx}");
        assert!(four <= three, "{ctx}");
    }
}

#[tokio::test]
async fn the_studys_ordering_comes_out_for_several_seeds() {
    for layout in [Layout::Close, Layout::Wide] {
        for seed in 1..=4 {
            let r = run(layout, seed, 30).await;
            let three = method(&r, Method::ThreePoint, 3);
            let five = method(&r, Method::BestFit, 5);
            let nine = method(&r, Method::BestFit, 9);
            let (t, f, n) = (
                three.rp_all_mm.unwrap(),
                five.rp_all_mm.unwrap(),
                nine.rp_all_mm.unwrap(),
            );
            let reference = r.reference.rp_all_mm;
            let ctx = format!(
                "{layout:?} seed {seed}: 3-pt {t:.3}, 5-pt {f:.3}, 9-pt {n:.3}, ref {reference:.3}"
            );
            assert!(t > f && f > reference, "{ctx}");
            // More points plateau near the reference instead of improving without end.
            assert!(n < t && n > reference * 0.9, "{ctx}");
            // Taught once, the best fit also sits closer to the truth than three points.
            assert!(
                five.accuracy_mean_mm.unwrap() < three.accuracy_mean_mm.unwrap(),
                "{ctx}"
            );
        }
    }
}

#[tokio::test]
async fn figures_are_in_the_studys_neighbourhood() {
    // Study: close 0.33 / 0.12 / 0.08 mm, wide 0.53 / 0.36 / 0.24 mm (3-point / 5-point / ref).
    let close = run(Layout::Close, 11, 30).await;
    assert!((0.06..0.11).contains(&close.reference.rp_all_mm), "{close}");
    assert!(
        (0.09..0.16).contains(&method(&close, Method::BestFit, 5).rp_all_mm.unwrap()),
        "{close}"
    );
    let wide = run(Layout::Wide, 11, 30).await;
    assert!((0.18..0.33).contains(&wide.reference.rp_all_mm), "{wide}");
    assert!(
        (0.30..0.60).contains(&method(&wide, Method::ThreePoint, 3).rp_all_mm.unwrap()),
        "{wide}"
    );
}

#[tokio::test]
async fn same_seed_same_report() {
    assert_eq!(
        run(Layout::Close, 5, 5).await,
        run(Layout::Close, 5, 5).await
    );
    assert_ne!(
        run(Layout::Close, 5, 5).await,
        run(Layout::Close, 6, 5).await
    );
}

#[tokio::test]
async fn affine_on_a_table_is_unavailable_and_says_why() {
    let r = run(Layout::Wide, 1, 3).await;
    let affine = method(&r, Method::Affine, 5);
    assert!(affine.rp_all_mm.is_none() && affine.accuracy_mean_mm.is_none());
    let why = affine.unavailable.as_deref().unwrap();
    assert!(why.contains("plane"), "{why}");
    let text = r.to_string();
    assert!(
        text.contains("5-point affine") && text.contains("not available"),
        "{text}"
    );
    assert!(text.contains("reference repeatability"), "{text}");
}

#[tokio::test]
async fn out_of_range_check_poses_are_offset_as_in_eq_15() {
    // A strongly bowed table puts the centre pose of the corner-taught frames too close to
    // the marker for the probe; the study's offset FF still gets a reading there.
    let config = SimConfig {
        table_bow_mm: 0.8,
        time_scale: 0.0,
        ..SimConfig::default()
    };
    let robot = SimRobot::new(config).unwrap();
    let r = study::run(&robot, Layout::Wide, 4).await.unwrap();
    assert!(
        method(&r, Method::ThreePoint, 3).rp_all_mm.unwrap() < 1.0,
        "{r}"
    );
    let strong = SimConfig {
        table_bow_mm: 3.0,
        time_scale: 0.0,
        ..SimConfig::default()
    };
    let e = study::run(&SimRobot::new(strong).unwrap(), Layout::Wide, 2)
        .await
        .unwrap_err();
    assert!(e.to_string().contains("out of range"), "{e}");
}

/// The first-order forecast (`calib::prediction`) of every procedure on both layouts lies
/// within ±15 % of what the simulator measures, over enough cycles that the measurement's own
/// scatter is small (at 30 cycles a single RP_all scatters by about ±10 %).
#[tokio::test]
async fn the_forecast_is_within_15_percent_of_the_measured_ratio() {
    for layout in [Layout::Close, Layout::Wide] {
        let report = run(layout, 1, 300).await;
        // The model is of touched fits; the landmark methods have no forecast.
        for m in report
            .methods
            .iter()
            .filter(|m| m.predicted_ratio.is_some())
        {
            let measured = m.ratio_to_reference.unwrap();
            let predicted = m.predicted_ratio.unwrap();
            let off = predicted / measured - 1.0;
            println!(
                "{} {:?} {} points: predicted {predicted:.2}, measured {measured:.2} ({:+.1} %)",
                layout.name(),
                m.method,
                m.points,
                off * 100.0
            );
            assert!(
                off.abs() <= 0.15,
                "{} {:?} {}: predicted {predicted:.2}, measured {measured:.2}",
                layout.name(),
                m.method,
                m.points
            );
        }
    }
}
