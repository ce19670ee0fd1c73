//! The simulator through the backend trait: determinism, noise bands, probe range, motion.

use std::time::Duration;

use nalgebra::{Vector2, Vector3};
use uframe::robot::sim::{SimConfig, SimRobot};
use uframe::robot::{BurstSpec, RobotBackend, RobotError};

fn sim(seed: u64, time_scale: f64) -> SimRobot {
    SimRobot::new(SimConfig {
        seed,
        time_scale,
        ..SimConfig::default()
    })
    .unwrap()
}

/// 1-D repeatability of the study (docs/calibration-math.md): D̄ + 3σ of the absolute deviations.
fn rp_1d(d: &[f64]) -> f64 {
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let dev: Vec<f64> = d.iter().map(|v| (v - mean).abs()).collect();
    let dbar = dev.iter().sum::<f64>() / n;
    let s = (dev.iter().map(|v| (v - dbar).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    dbar + 3.0 * s
}

/// Approach from 10 mm above, then read the probe, as the study's check cycle does.
async fn probe_at(robot: &SimRobot, target: Vector3<f64>) -> f64 {
    robot
        .move_linear(target + Vector3::new(0.0, 0.0, 10.0), 200.0)
        .await
        .unwrap();
    robot.move_linear(target, 50.0).await.unwrap();
    robot.read_probe().await.unwrap()
}

async fn session(seed: u64) -> Vec<f64> {
    let robot = sim(seed, 0.0);
    let marker = Vector3::new(100.0, 75.0, 0.0);
    let mut out = Vec::new();
    for _ in 0..3 {
        robot.sim().unwrap().guide_to_marker(marker).await.unwrap();
        let c = robot.capture(BurstSpec::default()).await.unwrap();
        out.extend(c.position_mm.iter());
        out.push(probe_at(&robot, robot.truth_above_marker(&marker, 1.2)).await);
    }
    out
}

#[tokio::test]
async fn same_seed_same_readings_other_seed_other_readings() {
    let a = session(7).await;
    assert_eq!(a, session(7).await);
    assert_ne!(a, session(8).await);
}

#[tokio::test]
async fn reference_repeatability_falls_in_the_expected_band() {
    // At the sweet spot σ = 0.022 mm per axis plus 0.005 mm probe noise: RP ≈ 2.6 σ ≈ 0.059 mm.
    let robot = sim(3, 0.0);
    let sweet = Vector2::new(600.0, 0.0);
    let user = robot.sim().unwrap().truth();
    let user_xy = (user.rotation.transpose()
        * (Vector3::new(sweet.x, sweet.y, 20.0) - user.translation_mm))
        .xy();
    let target = robot.truth_above_marker(&Vector3::new(user_xy.x, user_xy.y, 0.0), 1.2);
    let mut d = Vec::new();
    for _ in 0..400 {
        d.push(probe_at(&robot, target).await);
    }
    let rp = rp_1d(&d);
    assert!((0.050..0.068).contains(&rp), "reference RP {rp:.4} mm");
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    assert!((mean - 1.2).abs() < 0.01, "mean standoff {mean:.4} mm");
}

#[tokio::test]
async fn probe_range_is_enforced() {
    let robot = sim(1, 0.0);
    let marker = Vector3::new(0.0, 0.0, 0.0);
    let above = robot.truth_above_marker(&marker, 0.0);
    for (height, expect) in [(3.0, "> 2.2 mm"), (0.1, "< 0.2 mm")] {
        robot
            .move_linear(above + Vector3::new(0.0, 0.0, height), 100.0)
            .await
            .unwrap();
        match robot.read_probe().await {
            Err(e @ RobotError::ProbeOutOfRange { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains(expect), "{msg}");
                assert!(msg.contains("0.2 to 2.2 mm"), "{msg}");
            }
            other => panic!("expected out of range at {height} mm, got {other:?}"),
        }
    }
    // Beside the marker the probe looks down onto the bare table, 20 mm lower.
    robot
        .move_linear(above + Vector3::new(0.0, 80.0, 1.0), 100.0)
        .await
        .unwrap();
    assert!(matches!(
        robot.read_probe().await,
        Err(RobotError::ProbeOutOfRange { .. })
    ));
    robot
        .move_linear(above + Vector3::new(0.0, 0.0, 1.0), 100.0)
        .await
        .unwrap();
    let d = robot.read_probe().await.unwrap();
    assert!((d - 1.0).abs() < 0.1, "{d}");
}

#[tokio::test(start_paused = true)]
async fn capture_is_refused_while_moving_and_state_shows_motion() {
    let robot = sim(1, 1.0);
    let mut rx = robot.watch();
    let start = robot.tcp().await.unwrap().position_mm;
    let mover = robot.move_linear(start + Vector3::new(100.0, 0.0, 0.0), 100.0);
    let during = async {
        tokio::time::sleep(Duration::from_millis(300)).await;
        assert!(!robot.is_still().await.unwrap());
        assert!(rx.borrow_and_update().moving);
        let x = robot.tcp().await.unwrap().position_mm.x - start.x;
        assert!(
            (20.0..40.0).contains(&x),
            "live position moved {x} mm after 0.3 s"
        );
        robot.capture(BurstSpec::default()).await
    };
    let (moved, captured) = tokio::join!(mover, during);
    moved.unwrap();
    match captured {
        Err(e @ RobotError::Moving { .. }) => assert!(e.to_string().contains("is moving"), "{e}"),
        other => panic!("expected a refused capture, got {other:?}"),
    }
    assert!(robot.is_still().await.unwrap());
    assert!(!rx.borrow_and_update().moving);
    let c = robot.capture(BurstSpec::default()).await.unwrap();
    assert!((c.position_mm - start - Vector3::new(100.0, 0.0, 0.0)).norm() < 0.01);
}

#[tokio::test(start_paused = true)]
async fn moves_take_realistic_time_and_publish_at_about_20_hz() {
    let robot = sim(1, 1.0);
    let mut rx = robot.watch();
    let counter = async {
        let mut updates = 0;
        while rx.changed().await.is_ok() {
            updates += 1;
            if !rx.borrow_and_update().moving {
                break;
            }
        }
        updates
    };
    let t0 = tokio::time::Instant::now();
    let start = robot.tcp().await.unwrap().position_mm;
    let (moved, updates) = tokio::join!(
        robot.move_linear(start + Vector3::new(0.0, 200.0, 0.0), 100.0),
        counter
    );
    moved.unwrap();
    let took = t0.elapsed().as_secs_f64();
    assert!(
        (1.99..2.1).contains(&took),
        "200 mm at 100 mm/s took {took} s"
    );
    assert!((35..=45).contains(&updates), "{updates} updates in 2 s");
}

#[tokio::test]
async fn guiding_puts_the_tip_on_the_marker() {
    let robot = sim(5, 0.0);
    let marker = Vector3::new(200.0, 150.0, 0.0);
    let on_top = robot.truth_above_marker(&marker, 0.0);
    for _ in 0..20 {
        robot.sim().unwrap().guide_to_marker(marker).await.unwrap();
        let c = robot.capture(BurstSpec::default()).await.unwrap();
        // Centering 0.03 mm, backlash ≈ 0.03 mm, kinematic error ≈ 0.2 mm per metre.
        assert!(
            (c.position_mm - on_top).norm() < 0.4,
            "{:?}",
            c.position_mm - on_top
        );
    }
}

#[tokio::test]
async fn disconnect_is_reported_in_operator_language() {
    let robot = std::sync::Arc::new(sim(1, 0.0));
    // The server keeps robots as trait objects; the simulator's extras stay reachable.
    let backend: std::sync::Arc<dyn RobotBackend> = robot.clone();
    assert!(backend.capabilities().simulated && backend.sim().is_some());
    robot.set_connected(false);
    let e = robot.tcp().await.unwrap_err();
    assert_eq!(
        e.to_string(),
        "robot sim-1 is not connected (simulated disconnect)"
    );
    assert!(matches!(
        robot.watch().borrow().connection,
        uframe::robot::ConnectionState::Lost { .. }
    ));
    assert!(robot.capture(BurstSpec::default()).await.is_err());
    robot.set_connected(true);
    robot.tcp().await.unwrap();
}

#[test]
fn config_refuses_unknown_keys_and_fills_defaults() {
    let c: SimConfig = serde_json::from_str(r#"{"name": "bench-2", "seed": 9}"#).unwrap();
    assert_eq!((c.name.as_str(), c.seed, c.time_scale), ("bench-2", 9, 1.0));
    let e = serde_json::from_str::<SimConfig>(r#"{"sede": 9}"#).unwrap_err();
    assert!(e.to_string().contains("unknown field"), "{e}");
    let bad = SimConfig {
        max_speed_mm_s: 0.0,
        ..SimConfig::default()
    };
    assert!(SimRobot::new(bad).is_err());
}

#[tokio::test]
async fn jog_steps_are_small() {
    let robot = sim(1, 0.0);
    let start = robot.tcp().await.unwrap().position_mm;
    robot.jog(Vector3::new(0.0, 0.0, 5.0)).await.unwrap();
    assert!(
        (robot.tcp().await.unwrap().position_mm - start - Vector3::new(0.0, 0.0, 5.0)).norm()
            < 1e-9
    );
    assert!(
        robot
            .jog(Vector3::new(80.0, 0.0, 0.0))
            .await
            .unwrap_err()
            .to_string()
            .contains("at most 50 mm")
    );
}

#[tokio::test(start_paused = true)]
async fn a_cancelled_move_still_ends_for_watchers() {
    let robot = sim(1, 1.0);
    let mut rx = robot.watch();
    let start = robot.tcp().await.unwrap().position_mm;
    let target = start + Vector3::new(0.0, 0.0, 50.0);
    // The caller gives up waiting after 0.1 s of a 1 s move.
    let gave_up =
        tokio::time::timeout(Duration::from_millis(100), robot.move_linear(target, 50.0)).await;
    assert!(gave_up.is_err());
    assert!(rx.borrow_and_update().moving);
    tokio::time::sleep(Duration::from_secs(2)).await;
    let last = rx.borrow_and_update().clone();
    assert!(!last.moving);
    assert!((last.tcp.unwrap().position_mm - target).norm() < 1e-9);
}

#[tokio::test]
async fn hand_guiding_scatter_matches_centering_and_backlash() {
    // At the sweet spot: centering 0.03 mm and backlash 0.022 mm per axis, so σ ≈ 0.037 mm.
    let robot = sim(9, 0.0);
    let t = robot.sim().unwrap().truth();
    let u = t.rotation.transpose() * (Vector3::new(600.0, 0.0, 20.0) - t.translation_mm);
    let marker = Vector3::new(u.x, u.y, 0.0);
    let mut captures = Vec::new();
    for _ in 0..400 {
        robot.sim().unwrap().guide_to_marker(marker).await.unwrap();
        captures.push(
            robot
                .capture(BurstSpec::default())
                .await
                .unwrap()
                .position_mm,
        );
    }
    let mean = captures.iter().sum::<Vector3<f64>>() / captures.len() as f64;
    for axis in 0..3 {
        let var = captures
            .iter()
            .map(|c| (c[axis] - mean[axis]).powi(2))
            .sum::<f64>()
            / (captures.len() - 1) as f64;
        let sigma = var.sqrt();
        assert!(
            (0.032..0.043).contains(&sigma),
            "axis {axis}: σ {sigma:.4} mm"
        );
    }
}
