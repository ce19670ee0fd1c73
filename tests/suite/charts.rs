//! The SVG charts parse, and have one box per pose per series, the bars, the points and the
//! labels with their units.

use uframe::calib::box_stats::BoxStats;
use uframe::charts::{
    Bar, BarChart, BoxPlot, BoxSeries, LineChart, LineSeries, Threshold, repeatability_axis,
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
