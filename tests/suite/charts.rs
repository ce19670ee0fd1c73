//! The SVG charts parse, and have one box per pose per series, the bars, the points and the
//! labels with their units.

use uframe::calib::Method;
use uframe::calib::box_stats::BoxStats;
use uframe::calib::error_map::{WorkArea, error_map};
use uframe::calib::prediction::NoisyMarker;
use uframe::charts::{
    Bar, BarChart, BoxPlot, BoxSeries, HeatMap, LineChart, LineSeries, MapPoint, Threshold,
    repeatability_axis,
};
use uframe::iso9283::{Measurement, RunResult};

use crate::common::simulator::{complete, reference_spec, seeded};

/// Every `<text>` content of the document.
fn texts(doc: &roxmltree::Document) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or_default().trim().to_string())
        .collect()
}

/// Elements `tag` whose attribute `key` is `value`.
fn count(doc: &roxmltree::Document, tag: &str, key: &str, value: &str) -> usize {
    doc.descendants()
        .filter(|n| n.has_tag_name(tag) && n.attribute(key) == Some(value))
        .count()
}

/// Filled box rectangles (q1 to q3) of a series colour; its legend swatch is opaque.
fn boxes(doc: &roxmltree::Document, colour: &str) -> usize {
    doc.descendants()
        .filter(|n| {
            n.has_tag_name("rect")
                && n.attribute("fill") == Some(colour)
                && n.attribute("opacity").is_some_and(|o| o != "1")
        })
        .count()
}

async fn reference_run(seed: u64) -> RunResult {
    let robot = seeded(seed);
    let spec = reference_spec(&robot, 30, Measurement::Probe1d);
    RunResult::compute(&spec, &complete(&robot, &spec).await, None).unwrap()
}

fn save(name: &str, svg: &str) {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    std::fs::write(dir.join(name), svg).unwrap();
}

#[tokio::test]
async fn a_box_plot_has_one_box_per_pose_per_series() {
    let (reference, frame) = (reference_run(1).await, reference_run(2).await);
    let plot = BoxPlot {
        title: "Repeatability per pose".into(),
        y_label: repeatability_axis(Measurement::Probe1d).into(),
        poses: reference.poses.iter().map(|p| p.name.clone()).collect(),
        series: vec![
            BoxSeries::of_run("reference", &reference),
            BoxSeries::of_run("this frame", &frame),
        ],
    };
    let svg = plot.svg().unwrap();
    save("boxplot.svg", &svg);
    let doc = roxmltree::Document::parse(&svg).unwrap();
    assert_eq!(boxes(&doc, "#7F7F7F"), 5, "reference");
    assert_eq!(boxes(&doc, "#1F77B4"), 5, "this frame");
    let t = texts(&doc);
    for label in [
        "P1",
        "P5",
        "pose",
        "probe reading (mm)",
        "reference",
        "this frame",
        "median",
        "mean (dashed)",
        "Repeatability per pose",
    ] {
        assert!(t.iter().any(|x| x == label), "{label} missing in {t:?}");
    }
}

#[test]
fn outliers_are_dots_and_bad_data_is_refused() {
    let b = BoxStats::of(&[1.0, 2.0, 2.0, 3.0, 3.0, 4.0, 50.0]);
    let mut plot = BoxPlot {
        title: "t".into(),
        y_label: "mm".into(),
        poses: vec!["P1".into()],
        series: vec![BoxSeries {
            name: "s".into(),
            boxes: vec![b],
        }],
    };
    let svg = plot.svg().unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    assert_eq!(count(&doc, "circle", "fill", "#7F7F7F"), 1);
    plot.poses.push("P2".into());
    let e = plot.svg().unwrap_err().to_string();
    assert_eq!(e, "chart \"t\": series s has 1 boxes for 2 poses");
}

#[test]
fn a_bar_chart_has_its_bars_error_bars_and_labels() {
    let chart = BarChart {
        title: "Calibration time per method".into(),
        x_label: "method".into(),
        y_label: "calibration time (s)".into(),
        bars: vec![
            Bar {
                label: "three-point".into(),
                mean: 95.0,
                sd: 12.0,
            },
            Bar {
                label: "5-point best fit".into(),
                mean: 160.0,
                sd: 20.0,
            },
            Bar {
                label: "9-point best fit".into(),
                mean: 290.0,
                sd: 0.0,
            },
        ],
    };
    let svg = chart.svg().unwrap();
    save("bars.svg", &svg);
    let doc = roxmltree::Document::parse(&svg).unwrap();
    assert_eq!(count(&doc, "rect", "fill", "#1F77B4"), 3);
    let t = texts(&doc);
    for label in [
        "three-point",
        "9-point best fit",
        "calibration time (s)",
        "method",
    ] {
        assert!(t.iter().any(|x| x == label), "{label} missing in {t:?}");
    }
    let bad = BarChart {
        bars: vec![Bar {
            label: "x".into(),
            mean: f64::NAN,
            sd: 1.0,
        }],
        ..chart
    };
    assert!(
        bad.svg()
            .unwrap_err()
            .to_string()
            .contains("the mean of x is not a finite number"),
    );
}

#[test]
fn a_drift_chart_flags_the_points_beyond_its_threshold() {
    let chart = LineChart {
        title: "Drift of frame table-1".into(),
        x_label: "frame version".into(),
        y_label: "change from previous version (mm)".into(),
        x_labels: (1..=6).map(|v| format!("v{v}")).collect(),
        series: vec![LineSeries {
            name: "translation".into(),
            values: vec![0.0, 0.2, 0.1, 1.6, 0.3, 1.1],
        }],
        threshold: Some(Threshold {
            value: 1.0,
            label: "moved: 1.0 mm".into(),
        }),
    };
    let svg = chart.svg().unwrap();
    save("drift.svg", &svg);
    let doc = roxmltree::Document::parse(&svg).unwrap();
    assert_eq!(count(&doc, "circle", "fill", "#D62728"), 2, "flagged");
    assert_eq!(count(&doc, "circle", "fill", "#1F77B4"), 4, "normal");
    let t = texts(&doc);
    for label in ["v1", "v6", "moved: 1.0 mm", "translation", "frame version"] {
        assert!(t.iter().any(|x| x == label), "{label} missing in {t:?}");
    }
}

#[test]
fn a_heat_map_has_a_cell_per_value_the_markers_and_a_scale_in_mm() {
    let markers: Vec<NoisyMarker> = [(0.0, 0.0), (200.0, 0.0), (200.0, 150.0), (0.0, 150.0)]
        .iter()
        .chain(&[(100.0, 75.0)])
        .map(|&(x, y)| NoisyMarker {
            user: nalgebra::Vector3::new(x, y, 0.0),
            sigma_mm: 0.04,
        })
        .collect();
    let users: Vec<_> = markers.iter().map(|m| m.user).collect();
    let map = error_map(Method::BestFit, &markers, 0.03, WorkArea::around(&users)).unwrap();
    let chart = HeatMap {
        title: "Expected error over the table".into(),
        x_label: "user X (mm)".into(),
        y_label: "user Y (mm)".into(),
        x: map.area.x_min_mm..map.area.x_max_mm,
        y: map.area.y_min_mm..map.area.y_max_mm,
        values: map.rp_mm.clone(),
        scale: map.min_rp_mm..map.max_rp_mm,
        scale_label: "expected RP (mm)".into(),
        points: (1..=5)
            .zip(&markers)
            .map(|(i, m)| MapPoint {
                label: format!("P{i}"),
                x: m.user.x,
                y: m.user.y,
            })
            .collect(),
    };
    let svg = chart.svg().unwrap();
    save("heatmap.svg", &svg);
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let cells = map.rp_mm.len() * map.rp_mm[0].len();
    let filled = doc
        .descendants()
        .filter(|n| n.has_tag_name("rect") && n.attribute("fill").is_some())
        .count();
    // The cells, the scale's 48 steps, the five labels' backgrounds and the white page.
    assert_eq!(filled, cells + 48 + 5 + 1, "{cells} cells");
    // The best cell takes the scale's palest colour, the worst its darkest.
    assert!(count(&doc, "rect", "fill", "#FFFFCC") >= 1);
    assert!(count(&doc, "rect", "fill", "#800026") >= 2);
    let t = texts(&doc);
    for label in ["P1", "P5", "user X (mm)", "user Y (mm)", "expected RP (mm)"] {
        assert!(t.iter().any(|x| x == label), "{label} missing in {t:?}");
    }
    // The scale's ticks follow its label: distinct, in mm, within the map's values.
    let ticks: Vec<f64> = t
        .iter()
        .skip_while(|x| *x != "expected RP (mm)")
        .skip(1)
        .map(|x| x.parse().unwrap())
        .collect();
    assert!(ticks.len() >= 3, "{t:?}");
    assert!(ticks.windows(2).all(|w| w[0] < w[1]), "{t:?}");
    let (lo, hi) = (map.min_rp_mm - 1e-3, map.max_rp_mm + 1e-3);
    assert!(ticks.iter().all(|v| (lo..=hi).contains(v)), "{t:?}");
}
