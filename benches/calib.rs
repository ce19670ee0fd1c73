//! Calibration core timings. Targets on the CI machine: best fit N = 5 under 2 µs, the N = 9
//! quality report (with leave-one-out) under 30 µs. The forecast before the first capture
//! (five markers checked at five poses), its heat map over the work area and the noise
//! estimate from the captures are timed too: each is drawn on every Start, placement or
//! capture screen. So is the advice from the fourth touch (a closed-form forecast per
//! candidate touch) and the best fit through repeated touches.

// A panic in a test or a bench is its failure, with the place it failed.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::{Rotation3, Vector3};
use uframe::calib::advice::{self, PlannedMarker};
use uframe::calib::prediction::{self, CheckPose, NoisyMarker};
use uframe::calib::touches::solve_touched;
use uframe::calib::{
    Frame, Limits, Method, Point, best_fit, error_map, noise, repeatability, solve,
};

fn points(n: usize) -> Vec<Point> {
    let truth = Frame::new(
        Rotation3::from_euler_angles(0.01, -0.02, 0.8).into_inner(),
        Vector3::new(450.0, -150.0, 20.0),
    )
    .unwrap();
    let side = (n as f64).sqrt().ceil() as usize;
    (0..n)
        .map(|i| {
            let u = Vector3::new(
                (i % side) as f64 * 600.0 / side as f64,
                (i / side) as f64 * 400.0 / side as f64,
                0.0,
            );
            // Deterministic small "noise" so the fit is not exact.
            let wobble = Vector3::new(
                (i as f64 * 1.3).sin(),
                (i as f64 * 2.1).cos(),
                (i as f64 * 0.7).sin(),
            ) * 0.02;
            Point {
                name: format!("P{}", i + 1),
                user: u,
                robot: truth.to_robot(&u) + wobble,
            }
        })
        .collect()
}

fn bench_best_fit(c: &mut Criterion) {
    let limits = Limits::default();
    let mut group = c.benchmark_group("best_fit");
    for n in [3, 5, 9, 100] {
        let pts = points(n);
        group.bench_with_input(BenchmarkId::from_parameter(n), &pts, |b, pts| {
            b.iter(|| best_fit(black_box(pts), &limits).unwrap())
        });
    }
    group.finish();
}

fn bench_quality(c: &mut Criterion) {
    let limits = Limits::default();
    let pts = points(9);
    c.bench_function("solve_best_fit_with_quality/9", |b| {
        b.iter(|| solve(Method::BestFit, black_box(&pts), &limits).unwrap())
    });
}

fn bench_repeatability(c: &mut Criterion) {
    let poses: Vec<Vec<f64>> = (0..5)
        .map(|p| {
            (0..30)
                .map(|k| 1.2 + ((p * 30 + k) as f64 * 0.37).sin() * 0.03)
                .collect()
        })
        .collect();
    c.bench_function("repeatability_1d/5x30", |b| {
        b.iter(|| {
            let rps: Vec<f64> = poses
                .iter()
                .map(|s| {
                    repeatability::rp_1d("P", black_box(s), Some(1.2))
                        .unwrap()
                        .rp_mm
                })
                .collect();
            repeatability::rp_all(&rps)
        })
    });
}

fn bench_prediction(c: &mut Criterion) {
    let pts = points(5);
    let markers: Vec<NoisyMarker> = pts
        .iter()
        .map(|p| NoisyMarker {
            user: p.user,
            sigma_mm: 0.043,
        })
        .collect();
    let checks: Vec<CheckPose> = pts
        .iter()
        .map(|p| CheckPose {
            user: p.user,
            robot_sigma_mm: 0.031,
        })
        .collect();
    c.bench_function("prediction_forecast/5", |b| {
        b.iter(|| prediction::forecast(Method::BestFit, black_box(&markers), &checks, 0.0).unwrap())
    });
    let users: Vec<_> = pts.iter().map(|p| p.user).collect();
    let area = error_map::WorkArea::around(&users);
    c.bench_function("prediction_error_map/5", |b| {
        b.iter(|| error_map::error_map(Method::BestFit, black_box(&markers), 0.031, area).unwrap())
    });
    let fit = best_fit(&pts, &Limits::default()).unwrap();
    c.bench_function("prediction_noise_estimate/5", |b| {
        b.iter(|| noise::estimate(0.043, &fit, black_box(&pts)).unwrap())
    });
}

fn bench_touches(c: &mut Criterion) {
    let pts = points(9);
    // Nine markers, the first four touched twice.
    let mut touches = pts.clone();
    touches.extend(pts[..4].iter().cloned());
    c.bench_function("solve_touched_with_quality/9+4", |b| {
        b.iter(|| solve_touched(Method::BestFit, black_box(&touches), &Limits::default()).unwrap())
    });
    let plan: Vec<PlannedMarker<'_>> = pts
        .iter()
        .enumerate()
        .map(|(i, p)| PlannedMarker {
            name: &p.name,
            user: p.user,
            touches: usize::from(i < 7),
            added: false,
        })
        .collect();
    let users: Vec<_> = pts.iter().map(|p| p.user).collect();
    let area = error_map::WorkArea::around(&users);
    c.bench_function("advice/9", |b| {
        b.iter(|| {
            advice::advise(
                Method::BestFit,
                black_box(&plan),
                0.043,
                0.031,
                (area, None),
                Some(0.0),
            )
            .unwrap()
        })
    });
    // Every marker of the ISO five over 200 × 150 mm touched, on the built-in layouts' table:
    // the advice also searches the place for a new marker (it finds the far corner).
    let five = [
        (0.0, 0.0),
        (200.0, 0.0),
        (200.0, 150.0),
        (0.0, 150.0),
        (100.0, 75.0),
    ];
    let close: Vec<PlannedMarker<'_>> = five
        .iter()
        .map(|&(x, y)| PlannedMarker {
            name: "P",
            user: Vector3::new(x, y, 0.0),
            touches: 1,
            added: false,
        })
        .collect();
    let table = [(0.0, 0.0), (600.0, 400.0)].map(|(x, y)| Vector3::new(x, y, 0.0));
    let table = (
        error_map::WorkArea::around(&table),
        error_map::WorkArea::spanned(&table),
    );
    c.bench_function("advice_with_new_marker/5", |b| {
        b.iter(|| {
            let a = advice::advise(
                Method::BestFit,
                black_box(&close),
                0.043,
                0.031,
                table,
                None,
            );
            assert!(matches!(
                a.unwrap().action,
                advice::Action::AddMarker { .. }
            ));
        })
    });
}

criterion_group!(
    benches,
    bench_best_fit,
    bench_quality,
    bench_repeatability,
    bench_prediction,
    bench_touches
);
criterion_main!(benches);
