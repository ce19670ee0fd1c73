//! Property tests of the calibration core: random rigid transforms and random non-collinear
//! markers are recovered, frames are always proper rotations, vendor formats round-trip.

use nalgebra::{Rotation3, Vector3};
use proptest::prelude::*;
use uframe::calib::{Formats, Frame, Limits, Method, Point, Vendor, frame_from_vendor, solve};

fn rotation() -> impl Strategy<Value = Rotation3<f64>> {
    // Axis × angle over the whole sphere of rotations, including angles up to π.
    (
        -1.0..1.0f64,
        0.0..std::f64::consts::TAU,
        0.0..=std::f64::consts::PI,
    )
        .prop_map(|(z, phi, angle)| {
            let r = (1.0 - z * z).sqrt();
            let axis = Vector3::new(r * phi.cos(), r * phi.sin(), z);
            Rotation3::from_scaled_axis(axis * angle)
        })
}

fn frame() -> impl Strategy<Value = Frame> {
    (rotation(), prop::array::uniform3(-1500.0..1500.0f64))
        .prop_map(|(r, t)| Frame::new(r.into_inner(), Vector3::from(t)).unwrap())
}

/// 4 to 9 markers on a table (z = 0), spread over at least 100 × 100 mm.
fn table_layout() -> impl Strategy<Value = Vec<Vector3<f64>>> {
    prop::collection::vec((0.0..600.0f64, 0.0..400.0f64), 2..7).prop_map(|extra| {
        let mut pts = vec![
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(300.0, 0.0, 0.0),
            Vector3::new(0.0, 200.0, 0.0),
        ];
        for (x, y) in extra {
            let p = Vector3::new(x, y, 0.0);
            if pts.iter().all(|q| (q - p).norm() > 20.0) {
                pts.push(p);
            }
        }
        pts
    })
}

fn captured(frame: &Frame, users: &[Vector3<f64>], noise: &[Vector3<f64>]) -> Vec<Point> {
    users
        .iter()
        .enumerate()
        .map(|(i, u)| Point {
            name: format!("P{}", i + 1),
            user: *u,
            robot: frame.to_robot(u) + noise.get(i).copied().unwrap_or_default(),
        })
        .collect()
}

fn assert_proper(f: &Frame) {
    let r = f.rotation;
    assert!((r.transpose() * r - nalgebra::Matrix3::identity()).amax() < 1e-9);
    assert!((r.determinant() - 1.0).abs() < 1e-9);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn best_fit_recovers_exact_frames(truth in frame(), users in table_layout()) {
        let s = solve(Method::BestFit, &captured(&truth, &users, &[]), &Limits::default()).unwrap();
        assert_proper(&s.frame);
        prop_assert!((s.frame.rotation - truth.rotation).amax() < 1e-9);
        prop_assert!((s.frame.translation - truth.translation).amax() < 1e-6);
        prop_assert!(s.quality.rms_mm < 1e-6);
    }

    #[test]
    fn best_fit_with_noise_stays_close(
        truth in frame(),
        users in table_layout(),
        noise in prop::collection::vec(prop::array::uniform3(-0.05..0.05f64), 9),
    ) {
        let noise: Vec<Vector3<f64>> = noise.into_iter().map(Vector3::from).collect();
        let s = solve(Method::BestFit, &captured(&truth, &users, &noise), &Limits::default()).unwrap();
        assert_proper(&s.frame);
        // Every marker is predicted within the noise bound (|noise| ≤ 0.087 mm) plus slack.
        for u in &users {
            prop_assert!((s.frame.to_robot(u) - truth.to_robot(u)).norm() < 0.2);
        }
        prop_assert!(s.quality.max_mm < 0.2);
    }

    #[test]
    fn three_point_recovers_exact_frames(truth in frame(), x in 50.0..600.0f64, y in 50.0..400.0f64, yx in -100.0..100.0f64) {
        let users = [Vector3::zeros(), Vector3::new(x, 0.0, 0.0), Vector3::new(yx, y, 0.0)];
        let s = solve(Method::ThreePoint, &captured(&truth, &users, &[]), &Limits::default()).unwrap();
        assert_proper(&s.frame);
        prop_assert!((s.frame.rotation - truth.rotation).amax() < 1e-9);
        prop_assert!((s.frame.translation - truth.translation).amax() < 1e-6);
    }

    #[test]
    fn vendor_formats_round_trip(truth in frame()) {
        let formats = Formats::from_frame(&truth);
        for vendor in Vendor::ALL {
            let back = frame_from_vendor(vendor, &formats.values(vendor)).unwrap();
            prop_assert!((back.rotation - truth.rotation).amax() < 1e-9, "{:?}", vendor);
            prop_assert!((back.translation - truth.translation).amax() < 1e-9, "{:?}", vendor);
        }
        let [_, _, _, q1, ..] = formats.abb;
        prop_assert!(q1 >= 0.0);
        let b = formats.kuka[4];
        prop_assert!((-90.0..=90.0).contains(&b));
    }

    #[test]
    fn euler_singularities_round_trip(a in -180.0..180.0f64, c in -180.0..180.0f64, sign in prop::bool::ANY, eps in 0.0..1e-7f64) {
        let b = if sign { 90.0 - eps } else { -90.0 + eps };
        let truth = frame_from_vendor(Vendor::Kuka, &[1.0, 2.0, 3.0, a, b, c]).unwrap();
        let formats = Formats::from_frame(&truth);
        for vendor in [Vendor::Kuka, Vendor::Fanuc] {
            let back = frame_from_vendor(vendor, &formats.values(vendor)).unwrap();
            prop_assert!((back.rotation - truth.rotation).amax() < 1e-9, "{:?}", vendor);
        }
    }

    #[test]
    fn frame_difference_is_the_applied_change(truth in frame(), shift in prop::array::uniform3(-5.0..5.0f64), angle_deg in 0.0..10.0f64) {
        let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), angle_deg.to_radians()).into_inner();
        let moved = Frame::new(truth.rotation * turn, truth.translation + Vector3::from(shift)).unwrap();
        let d = truth.difference(&moved);
        prop_assert!((d.translation_mm - Vector3::from(shift).norm()).abs() < 1e-9);
        prop_assert!((d.rotation_deg - angle_deg).abs() < 1e-6);
    }
}

#[test]
fn affine_with_a_3d_layout_recovers_a_rigid_frame_and_reports_no_shear() {
    let truth = Frame::new(
        Rotation3::from_euler_angles(0.02, -0.01, 0.7).into_inner(),
        Vector3::new(500.0, -100.0, 30.0),
    )
    .unwrap();
    let users = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(200.0, 0.0, 0.0),
        Vector3::new(200.0, 150.0, 50.0),
        Vector3::new(0.0, 150.0, 0.0),
        Vector3::new(100.0, 75.0, 100.0),
    ];
    let s = solve(
        Method::Affine,
        &captured(&truth, &users, &[]),
        &Limits::default(),
    )
    .unwrap();
    let affine = s.affine.unwrap();
    assert!(affine.rotation_deviation < 1e-9);
    assert!((s.frame.rotation - truth.rotation).amax() < 1e-9);
    assert!((s.frame.translation - truth.translation).amax() < 1e-6);
    assert!(s.quality.loo_mm.is_some());
}

#[test]
fn a_displaced_marker_is_flagged_as_the_outlier() {
    let truth = Frame::new(
        Rotation3::from_euler_angles(0.0, 0.0, 0.3).into_inner(),
        Vector3::new(400.0, 0.0, 10.0),
    )
    .unwrap();
    let users: Vec<Vector3<f64>> = (0..9)
        .map(|i| Vector3::new((i % 3) as f64 * 150.0, (i / 3) as f64 * 100.0, 0.0))
        .collect();
    let mut noise = vec![Vector3::new(0.01, -0.01, 0.005); 9];
    noise[4] = Vector3::new(0.0, 0.0, 0.8); // P5 touched 0.8 mm high
    let s = solve(
        Method::BestFit,
        &captured(&truth, &users, &noise),
        &Limits::default(),
    )
    .unwrap();
    let outlier = s.quality.outlier.expect("P5 should be flagged");
    assert_eq!(outlier.name, "P5");
    assert!((outlier.loo_mm - 0.795).abs() < 0.01, "{}", outlier.loo_mm);
    // A clean capture flags nothing.
    let clean = solve(
        Method::BestFit,
        &captured(&truth, &users, &[]),
        &Limits::default(),
    )
    .unwrap();
    assert!(clean.quality.outlier.is_none());
}

#[test]
fn three_point_quality_says_nothing_checks_the_frame() {
    let users = [
        Vector3::zeros(),
        Vector3::new(200.0, 0.0, 0.0),
        Vector3::new(0.0, 150.0, 0.0),
    ];
    let s = solve(
        Method::ThreePoint,
        &captured(&Frame::identity(), &users, &[]),
        &Limits::default(),
    )
    .unwrap();
    assert!(s.quality.loo_mm.is_none());
    let note = &s.quality.notes[0];
    assert!(note.contains("define the frame exactly"), "{note}");
    assert!(note.contains("no RMS or expected error judges"), "{note}");
}

#[test]
fn non_finite_numbers_are_rejected_by_name() {
    let mut pts = captured(
        &Frame::identity(),
        &[
            Vector3::zeros(),
            Vector3::new(200.0, 0.0, 0.0),
            Vector3::new(0.0, 150.0, 0.0),
        ],
        &[],
    );
    pts[2].robot.y = f64::NAN;
    let err = solve(Method::BestFit, &pts, &Limits::default()).unwrap_err();
    assert_eq!(err.code(), "not_finite");
    assert!(
        err.to_string()
            .starts_with("P3 robot y is not a finite number (NaN)"),
        "{err}"
    );
}
