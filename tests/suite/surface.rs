//! Surface compensation on the simulator (issue 17, point 3): nine markers touched on the
//! default table, which bows 0.3 mm, mostly get a height correction, and every one chosen sends
//! the tip at least 2 × closer to the real table (along its normal) between the markers than
//! the rigid frame does; on a flat table a correction is rare and harmless.

use nalgebra::{Vector2, Vector3};
use uframe::calib::surface::choose_surface;
use uframe::calib::{Limits, Point, best_fit};
use uframe::robot::sim::{SimConfig, SimRobot};
use uframe::robot::{BurstSpec, RobotBackend};
use uframe::study::Layout;

use crate::common::simulator::sim;

/// Markers per side: nine in all, the fewest a surface is fitted from.
const GRID: u32 = 3;

/// An n × n grid of markers over the wide layout's rectangle, guided onto and captured.
async fn touched(robot: &SimRobot, n: u32) -> Vec<Point> {
    let [w, h] = Layout::Wide.size_mm();
    let grid = (0..n * n).map(|i| {
        let (fx, fy) = (
            f64::from(i % n) / f64::from(n - 1),
            f64::from(i / n) / f64::from(n - 1),
        );
        uframe::study::Marker {
            name: format!("G{}", i + 1),
            user: Vector3::new(300.0 + (fx - 0.5) * w, 200.0 + (fy - 0.5) * h, 0.0),
        }
    });
    let mut points = Vec::new();
    for marker in grid {
        robot
            .sim()
            .unwrap()
            .guide_to_marker(marker.user)
            .await
            .unwrap();
        let capture = robot.capture(BurstSpec::default()).await.unwrap();
        points.push(Point {
            name: marker.name,
            user: marker.user,
            robot: capture.position_mm,
        });
    }
    points
}

/// What nine markers on the simulator with `seed` and `table_bow_mm` lead to: whether a
/// correction is chosen, and the mean error between the markers along the table's normal of
/// the rigid frame and of the compensated one (the rigid one again if none is chosen), mm.
async fn judged(seed: u64, table_bow_mm: f64) -> (bool, f64, f64) {
    let robot = sim(SimConfig {
        seed,
        table_bow_mm,
        ..SimConfig::default()
    });
    let points = touched(&robot, GRID).await;
    let choice = choose_surface(&points, &Limits::default()).unwrap();
    let frame = best_fit(&points, &Limits::default()).unwrap();
    // Where no marker was: the accuracy grid without the marker positions. The correction
    // moves the tip along the table's normal only, so that is where it is judged: the sideways
    // error (the touches' own scatter in x and y, 0.04-0.06 mm here) is the same for both
    // frames, and folded into a 3-D distance it hid the gain (seed 2: 1.5 x in 3-D, 2.1 x
    // along the normal).
    let markers: Vec<Vector3<f64>> = points.iter().map(|p| p.user).collect();
    let (mut rigid, mut compensated, mut n) = (0.0, 0.0, 0.0);
    for u in Layout::Wide.accuracy_grid() {
        if markers.iter().any(|m| (m - u).norm() < 1.0) {
            continue;
        }
        let at = Vector2::new(u.x, u.y);
        let real = robot.truth_surface_point(&at, 0.0);
        let normal = robot.truth_surface_point(&at, 1.0) - real;
        let height =
            |commanded: Vector3<f64>| (robot.truth_reached(&commanded) - real).dot(&normal).abs();
        let rigid_here = height(frame.to_robot(&u));
        rigid += rigid_here;
        compensated += choice
            .correction
            .as_ref()
            .map_or(rigid_here, |c| height(c.to_robot(&frame, &u)));
        n += 1.0;
    }
    println!(
        "seed {seed}, bow {table_bow_mm} mm: chosen {}, mean height error between the markers \
         rigid {:.3} mm, compensated {:.3} mm ({:.2} x); leave-one-out heights rigid {:.3} mm, \
         bow {:.3} mm",
        choice.correction.is_some(),
        rigid / n,
        compensated / n,
        rigid / compensated,
        choice.leave_one_out_rigid_mm,
        choice.leave_one_out_bow_mm
    );
    (choice.correction.is_some(), rigid / n, compensated / n)
}

/// Seeds 1-8 (docs/calibration-math.md has 1-20): nine markers cannot tell a bow from noise
/// on every seed, so the test holds the rate measured there, not a clean sweep.
#[tokio::test]
async fn a_bowed_table_is_compensated_and_a_flat_one_is_not() {
    let mut chosen_bowed = 0;
    let mut chosen_flat = 0;
    for seed in 1..=8 {
        let (chosen, rigid, compensated) = judged(seed, 0.3).await;
        if chosen {
            chosen_bowed += 1;
            assert!(
                compensated * 2.0 <= rigid,
                "seed {seed}: {compensated} vs {rigid}"
            );
        }
        let (chosen, rigid, compensated) = judged(seed, 0.0).await;
        if chosen {
            chosen_flat += 1;
            // Noise that happened to look like a bow: the correction it gets must not hurt.
            assert!(
                compensated <= 1.1 * rigid,
                "flat seed {seed}: {compensated} vs {rigid}"
            );
        }
    }
    assert!(chosen_bowed >= 6, "bowed: chosen on {chosen_bowed} of 8");
    assert!(chosen_flat <= 1, "flat: chosen on {chosen_flat} of 8");
}

/// Over the API: `"compensated": true` maps through the correction the version's nine markers
/// call for, both ways; a five-point frame has none and says why.
#[tokio::test]
async fn the_api_transforms_through_the_correction_and_refuses_a_frame_without_one() {
    let dir = tempfile::tempdir().unwrap();
    let mut settings = crate::common::settings(&crate::common::db_path(&dir));
    settings.robots[0].sim.time_scale = 0.0;
    settings.robots[0].sim.table_bow_mm = 0.6;
    let (server, base, _fleet) = crate::common::start_with(settings).await;
    let api = crate::common::api::writer(&base).await;
    let nine = crate::common::api::accept_guided(&api, "grid9", "table-A").await;
    let path = format!("/api/v1/frames/{nine}/transform");
    let centre = serde_json::json!({"from": "user", "points": [[200.0, 150.0, 0.0]]});
    let rigid = api.post(&path, centre.clone()).await;
    assert_eq!(rigid.status, reqwest::StatusCode::OK, "{}", rigid.json);
    assert!(rigid.json.get("surface").is_none());
    let mut asked = centre;
    asked["compensated"] = serde_json::json!(true);
    let compensated = api.post(&path, asked).await;
    assert_eq!(
        compensated.status,
        reqwest::StatusCode::OK,
        "{}",
        compensated.json
    );
    assert!(
        compensated.json["surface"].is_object(),
        "{}",
        compensated.json
    );
    let z = |reply: &crate::common::api::Reply| reply.json["points"][0][2].as_f64().unwrap();
    // The table bows up in the middle: the compensated point is higher there.
    assert!(
        z(&compensated) - z(&rigid) > 0.1,
        "{} vs {}",
        z(&compensated),
        z(&rigid)
    );
    let back = api
        .post(
            &path,
            serde_json::json!({"from": "robot", "points": compensated.json["points"], "compensated": true}),
        )
        .await;
    let user = back.json["points"][0].as_array().unwrap();
    let u: Vec<f64> = user.iter().map(|v| v.as_f64().unwrap()).collect();
    assert!(
        (u[0] - 200.0).abs() < 1e-9 && (u[1] - 150.0).abs() < 1e-9 && u[2].abs() < 1e-9,
        "{u:?}"
    );

    let five = crate::common::api::accept_guided(&api, "iso5-close", "table-B").await;
    let refused = api
        .post(
            &format!("/api/v1/frames/{five}/transform"),
            serde_json::json!({"from": "user", "points": [[0.0, 0.0, 0.0]], "compensated": true}),
        )
        .await;
    crate::common::api::assert_problem(
        &refused,
        reqwest::StatusCode::UNPROCESSABLE_ENTITY,
        "no_surface",
    );
    let detail = refused.json["detail"].as_str().unwrap();
    assert!(detail.contains("at least 9"), "{detail}");
    server.stop().await.unwrap();
}

/// Next to the vendors' rigid frame the frame page offers the correction as a grid (JSON, CSV,
/// 10 mm step) and as a URScript function, the same correction the API's transform uses, and
/// the API the same document; a frame without one gets files that say none was chosen and why.
#[tokio::test]
async fn the_frame_page_exports_the_correction_as_a_grid_and_a_urscript_function() {
    let dir = tempfile::tempdir().unwrap();
    let mut settings = crate::common::settings(&crate::common::db_path(&dir));
    settings.robots[0].sim.time_scale = 0.0;
    settings.robots[0].sim.table_bow_mm = 0.6;
    let (server, base, _fleet) = crate::common::start_with(settings).await;
    let browser = crate::common::signed_in(&base).await;
    let api = crate::common::api::Api::of_browser(&browser).await;
    let nine = crate::common::api::accept_guided(&api, "grid9", "table-A").await;
    let page = browser.get(&format!("/frames/{nine}")).await;
    for file in ["surface.json", "surface.csv", "surface.script"] {
        assert!(
            page.html
                .contains(&format!("data-testid=\"download-{file}\"")),
            "{file}: {}",
            page.html
        );
    }
    let surface = api
        .post(
            &format!("/api/v1/frames/{nine}/transform"),
            serde_json::json!({"from": "user", "points": [[0.0, 0.0, 0.0]], "compensated": true}),
        )
        .await
        .json["surface"]
        .clone();
    let c: Vec<f64> = serde_json::from_value(surface["coefficients_mm"].clone()).unwrap();
    let [cx, cy] = [0, 1].map(|k| surface["centre_mm"][k].as_f64().unwrap());
    let scale = surface["scale_mm"].as_f64().unwrap();
    let dz = |x: f64, y: f64| {
        let (s, t) = ((x - cx) / scale, (y - cy) / scale);
        c[0] + c[1] * s + c[2] * t + c[3] * s * s + c[4] * s * t + c[5] * t * t
    };

    let json = browser
        .get(&format!("/frames/{nine}/download/surface.json"))
        .await;
    let grid: serde_json::Value = serde_json::from_str(&json.html).unwrap();
    assert_eq!(grid["grid_step_mm"], 10.0, "{grid}");
    assert_eq!(grid["units"], "mm");
    let (xs, ys) = (
        grid["x_mm"].as_array().unwrap(),
        grid["y_mm"].as_array().unwrap(),
    );
    let (x, y) = (xs[3].as_f64().unwrap(), ys[5].as_f64().unwrap());
    assert!((xs[1].as_f64().unwrap() - xs[0].as_f64().unwrap() - 10.0).abs() < 1e-9);
    assert!(
        (grid["dz_mm"][5][3].as_f64().unwrap() - dz(x, y)).abs() < 1e-9,
        "{grid}"
    );

    let csv = browser
        .get(&format!("/frames/{nine}/download/surface.csv"))
        .await
        .html;
    assert!(
        csv.contains("# grid step 10 mm\nx_mm,y_mm,dz_mm\n"),
        "{csv}"
    );
    let row = format!("{x:.1},{y:.1},{:.4}", dz(x, y));
    assert!(csv.lines().any(|l| l == row), "{row}: {csv}");

    let script = browser
        .get(&format!("/frames/{nine}/download/surface.script"))
        .await
        .html;
    assert!(
        script.contains("def uframe_surface_dz(x_mm, y_mm):"),
        "{script}"
    );
    assert!(
        script.contains(&format!("return {:.9} +", c[0])),
        "{script}"
    );
    assert!(script.is_ascii(), "{script}");

    // The API gives the same document as the JSON file.
    let over_api = api.get(&format!("/api/v1/frames/{nine}/surface")).await;
    assert_eq!(
        over_api.status,
        reqwest::StatusCode::OK,
        "{}",
        over_api.json
    );
    assert_eq!(over_api.json, grid);

    let five = crate::common::api::accept_guided(&api, "iso5-close", "table-B").await;
    let none = api.get(&format!("/api/v1/frames/{five}/surface")).await;
    assert_eq!(
        none.json["surface"],
        serde_json::Value::Null,
        "{}",
        none.json
    );
    assert!(
        none.json["why"].as_str().unwrap().contains("at least 9"),
        "{}",
        none.json
    );
    for file in ["surface.json", "surface.csv", "surface.script"] {
        let none = browser
            .get(&format!("/frames/{five}/download/{file}"))
            .await;
        assert_eq!(none.status, reqwest::StatusCode::OK, "{file}");
        assert!(
            none.html
                .to_lowercase()
                .contains("no surface correction was chosen")
                && none.html.contains("at least 9"),
            "{file}: {}",
            none.html
        );
    }
    server.stop().await.unwrap();
}
