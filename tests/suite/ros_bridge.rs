//! The ROS backend over rosbridge v2: roslibrust's real client on a real websocket, against a
//! test server that plays the robot (`common/rosbridge_server.rs`). No ROS installation is
//! needed, so these tests always run.

use std::f64::consts::PI;
use std::time::{Duration, Instant};

use crate::common::api::{Api, capture_refused_offline, create_session, create_token};
use crate::common::rosbridge_server::{
    ArmSetup, FLOAT64_TYPE, POSE_TYPE, RosbridgeServer, goal_orientation,
};
use crate::common::{self, signed_in};
use futures::FutureExt;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use reqwest::StatusCode;
use serde_json::{Value, json};
use uframe::config::{BackendKind, RobotSettings};
use uframe::fleet::Fleet;
use uframe::robot::ros::{RosConfig, RosRobot, RosTransport, RosTuning, RosVersion};
use uframe::robot::{BurstSpec, ConnectionState, RobotBackend, RobotError};

const POSE: &str = "/arm/tcp_pose";
const GOAL: &str = "/arm/goal";
const PROBE: &str = "/arm/probe";
/// Not the default `base`, so a goal with the default frame would not be followed.
const BASE: &str = "ur_base";

/// Short timings so an outage and its recovery fit in a few seconds.
fn tuning() -> RosTuning {
    RosTuning {
        max_pose_age_s: 0.2,
        connect_timeout_s: 0.5,
        reconnect_after_s: 1.0,
        max_backoff_s: 0.5,
        goal_resend_s: 0.1,
        move_timeout_s: 5.0,
        base_frame: BASE.into(),
        ..RosTuning::default()
    }
}

/// The tool points down (180° about X) and is turned 20° about Z: not the identity, so a
/// mangled quaternion shows.
fn tool_down() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 20f64.to_radians())
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI)
}

fn arm(start_m: Vector3<f64>, speed_m_s: f64) -> ArmSetup {
    ArmSetup {
        pose_topic: POSE.into(),
        goal_topic: GOAL.into(),
        probe_topic: PROBE.into(),
        base_frame: BASE.into(),
        start_m,
        orientation: tool_down(),
        speed_m_s,
        probe_m: 0.0123,
    }
}

fn ros_config(url: String) -> RosConfig {
    RosConfig {
        name: "ur-ros".into(),
        transport: RosTransport::Rosbridge {
            url,
            version: RosVersion::Ros1,
        },
        pose_topic: POSE.into(),
        goal_topic: Some(GOAL.into()),
        probe_topic: Some(PROBE.into()),
        landmark_topic: None,
        tuning: tuning(),
    }
}

fn connection(robot: &dyn RobotBackend) -> ConnectionState {
    robot.watch().borrow().connection.clone()
}

/// Polls `done` every 10 ms; panics with `what` after `limit`.
async fn wait_until(what: &str, limit: Duration, mut done: impl FnMut() -> bool) {
    let deadline = Instant::now() + limit;
    while !done() {
        assert!(Instant::now() < deadline, "timed out waiting until {what}");
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}

async fn connected(robot: &dyn RobotBackend) {
    wait_until("the robot connects", Duration::from_secs(3), || {
        connection(robot) == ConnectionState::Connected
    })
    .await;
}

fn op_on(server: &RosbridgeServer, connection: usize, op: &str, topic: &str) -> Option<Value> {
    server
        .ops_named(op)
        .into_iter()
        .find(|o| o.connection == connection && o.json["topic"] == topic)
        .map(|o| o.json)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_rosbridge_robot_reads_mm_moves_despite_a_lost_goal_and_reads_its_probe() {
    let server = RosbridgeServer::start(arm(Vector3::new(0.4, -0.1, 0.05), 0.2)).await;
    let robot = RosRobot::connect(ros_config(server.url()));
    connected(&robot).await;
    let caps = robot.capabilities();
    assert!(caps.can_move && caps.has_probe && !caps.simulated && !caps.external_3d);

    // What the client asked the server for, on its one connection, with the ROS types. The
    // first pose can arrive before the probe subscription and the advertisement.
    wait_until("the link is set up", Duration::from_secs(1), || {
        op_on(&server, 0, "advertise", GOAL).is_some()
    })
    .await;
    assert_eq!(server.connections_accepted(), 1);
    let pose_sub = op_on(&server, 0, "subscribe", POSE).expect("subscribed to the pose");
    assert_eq!(pose_sub["type"], POSE_TYPE);
    let probe_sub = op_on(&server, 0, "subscribe", PROBE).expect("subscribed to the probe");
    assert_eq!(probe_sub["type"], FLOAT64_TYPE);
    let advert = op_on(&server, 0, "advertise", GOAL).expect("advertised the goal topic");
    assert_eq!(advert["type"], POSE_TYPE);

    // Metres on the wire, millimetres in uframe; the orientation passes through.
    let tcp = robot.tcp().await.unwrap();
    assert!(
        (tcp.position_mm - Vector3::new(400.0, -100.0, 50.0)).norm() < 1e-9,
        "{:?}",
        tcp.position_mm
    );
    assert!(tcp.orientation.angle_to(&tool_down()) < 1e-9);
    assert!(robot.is_still().await.unwrap());
    let capture = robot.capture(BurstSpec::default()).await.unwrap();
    assert_eq!(capture.readings.len(), 10);
    assert!((capture.position_mm - Vector3::new(400.0, -100.0, 50.0)).norm() < 1e-9);
    assert!(capture.spread_mm < 1e-9);

    // The server loses the first goal; the backend re-sends it until the robot moves.
    let target = Vector3::new(450.0, -60.0, 80.0);
    let started = Instant::now();
    robot.move_linear(target, 200.0).await.unwrap();
    let moved_in = started.elapsed();
    assert!(
        (server.position_m() * 1000.0 - target).norm() <= 0.2,
        "{:?}",
        server.position_m()
    );
    assert!((robot.tcp().await.unwrap().position_mm - target).norm() <= 0.2);
    let goals = server.goals();
    assert!(goals.len() >= 2, "the lost goal was sent again: {goals:?}");
    assert!(!goals[0].followed && goals[1].followed, "{goals:?}");
    for goal in &goals {
        assert_eq!(goal.connection, 0);
        assert!(
            (goal.position_m - target / 1000.0).norm() < 1e-12,
            "{goal:?}"
        );
        assert_eq!(goal.frame_id, BASE);
        let stamp = &goal.msg["header"]["stamp"];
        assert!(stamp["secs"].as_u64().unwrap() > 1_600_000_000, "{stamp}");
        assert!(stamp["nsecs"].as_u64().unwrap() < 1_000_000_000, "{stamp}");
        let orientation = goal_orientation(goal).expect("a quaternion");
        assert!(
            orientation.angle_to(&tool_down()) < 1e-9,
            "keeps the orientation"
        );
    }
    let publish = op_on(&server, 0, "publish", GOAL).unwrap();
    assert_eq!(publish["type"], POSE_TYPE);
    // ~71 mm at 200 mm/s plus the re-send and the still window: not the 5 s timeout.
    assert!(moved_in < Duration::from_secs(2), "{moved_in:?}");
    // Arrived: the goal is withdrawn and no longer sent.
    let sent = server.goals().len();
    tokio::time::sleep(Duration::from_millis(400)).await;
    assert_eq!(server.goals().len(), sent);

    assert!((robot.read_probe().await.unwrap() - 12.3).abs() < 1e-9);
    server.set_probe_m(0.0305);
    let deadline = Instant::now() + Duration::from_secs(1);
    let mut probe_mm = robot.read_probe().await.unwrap();
    while (probe_mm - 30.5).abs() > 1e-9 {
        assert!(
            Instant::now() < deadline,
            "the probe still reads {probe_mm} mm"
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
        probe_mm = robot.read_probe().await.unwrap();
    }

    // Dropping the robot ends the ROS node: it unsubscribes, unadvertises and disconnects.
    drop(robot);
    wait_until("the client hangs up", Duration::from_secs(2), || {
        server.open_connections() == 0
    })
    .await;
    assert!(op_on(&server, 0, "unsubscribe", POSE).is_some());
    assert!(op_on(&server, 0, "unsubscribe", PROBE).is_some());
    assert!(op_on(&server, 0, "unadvertise", GOAL).is_some());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn after_an_outage_the_robot_says_why_and_reconnects_by_itself_on_the_same_port() {
    let server = RosbridgeServer::start(arm(Vector3::new(0.3, 0.2, 0.1), 0.2)).await;
    let url = server.url();
    let robot = RosRobot::connect(ros_config(url.clone()));
    connected(&robot).await;
    assert!(robot.capture(BurstSpec::default()).await.is_ok());

    server.outage().await;
    let down_at = Instant::now();
    let mut first = ConnectionState::Connected;
    wait_until("the robot shows the outage", Duration::from_secs(1), || {
        first = connection(&robot);
        first != ConnectionState::Connected
    })
    .await;
    // The closed websocket is what it says, at once, not a silent robot's driver.
    assert!(
        matches!(&first, ConnectionState::Reconnecting { attempt: 1, reason }
            if reason.contains(&url) && reason.contains("websocket")),
        "{first:?}"
    );
    assert!(
        down_at.elapsed() < Duration::from_millis(500),
        "{:?}",
        down_at.elapsed()
    );
    for err in [
        robot.capture(BurstSpec::default()).await.unwrap_err(),
        robot.tcp().await.unwrap_err(),
        robot
            .move_linear(Vector3::new(300.0, 200.0, 120.0), 100.0)
            .await
            .unwrap_err(),
    ] {
        assert!(matches!(err, RobotError::NotConnected { .. }), "{err}");
    }

    // The link retries with backoff and says where.
    wait_until(
        "a reconnection attempt fails on the server that is down",
        Duration::from_secs(4),
        || {
            matches!(connection(&robot), ConnectionState::Reconnecting { attempt, reason }
                if attempt >= 2 && reason.contains(&url))
        },
    )
    .await;
    assert!(matches!(
        robot.capture(BurstSpec::default()).await.unwrap_err(),
        RobotError::NotConnected { .. }
    ));

    let before = server.connections_accepted();
    server.recover().await;
    let back_at = Instant::now();
    connected(&robot).await;
    // The backoff is capped at 0.5 s and each attempt at 0.5 s.
    assert!(
        back_at.elapsed() < Duration::from_secs(2),
        "{:?}",
        back_at.elapsed()
    );
    let capture = robot.capture(BurstSpec::default()).await.unwrap();
    assert!((capture.position_mm - Vector3::new(300.0, 200.0, 100.0)).norm() < 1e-9);
    assert!(server.connections_accepted() > before);
    let renewed = server
        .ops_named("subscribe")
        .into_iter()
        .filter(|o| o.connection >= before && o.json["topic"] == POSE)
        .count();
    assert!(
        renewed >= 1,
        "subscribed to the pose again after the outage"
    );

    // The client the link dropped during the outage does not come back by itself: one pose
    // subscription and one connection remain.
    wait_until("stale clients let go", Duration::from_secs(3), || {
        server.subscribers(POSE) == 1 && server.open_connections() == 1
    })
    .await;
    // And it moves again on the new connection (whose first goal is lost again).
    let target = Vector3::new(320.0, 190.0, 100.0);
    robot.move_linear(target, 200.0).await.unwrap();
    assert!((server.position_m() * 1000.0 - target).norm() <= 0.2);
}

/// p_robot = R · p_user + t, for the frame the test hides from uframe.
struct TrueFrame {
    rotation: Matrix3<f64>,
    translation_mm: Vector3<f64>,
}

impl TrueFrame {
    fn robot_mm(&self, user_mm: Vector3<f64>) -> Vector3<f64> {
        self.rotation * user_mm + self.translation_mm
    }
}

fn vec3(v: &Value) -> Vector3<f64> {
    let a = v.as_array().expect("an [x, y, z] array");
    Vector3::new(
        a[0].as_f64().unwrap(),
        a[1].as_f64().unwrap(),
        a[2].as_f64().unwrap(),
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn five_point_calibration_through_the_api_on_a_rosbridge_robot() {
    // A table turned 30° about the robot's Z and tilted 1.5° about X, away from the base.
    let truth = TrueFrame {
        rotation: *(Rotation3::from_axis_angle(&Vector3::z_axis(), 30f64.to_radians())
            * Rotation3::from_axis_angle(&Vector3::x_axis(), 1.5f64.to_radians()))
        .matrix(),
        translation_mm: Vector3::new(520.0, -140.0, 35.0),
    };
    let server = RosbridgeServer::start(arm(Vector3::new(0.5, -0.1, 0.08), 0.5)).await;

    // Configured as `uframe serve` reads it, built as it builds the fleet.
    let dir = tempfile::tempdir().unwrap();
    let mut settings = common::settings(&common::db_path(&dir));
    settings.robots = vec![RobotSettings {
        name: "ur-ros".into(),
        backend: BackendKind::Rosbridge,
        url: Some(server.url()),
        pose_topic: Some(POSE.into()),
        goal_topic: Some(GOAL.into()),
        probe_topic: Some(PROBE.into()),
        ros: tuning(),
        ..RobotSettings::default_sim()
    }];
    settings.validate().expect("valid settings");
    let fleet = Fleet::from_settings(&settings).expect("the fleet builds");
    let robot = fleet.get("ur-ros").unwrap().backend.clone();
    let web = uframe::server::start(settings, fleet)
        .await
        .expect("server starts");
    let base = format!("http://{}", web.addr);
    let browser = signed_in(&base).await;
    let api = Api::new(&base, Some(&create_token(&browser, "mes", "write").await));
    connected(robot.as_ref()).await;

    let robots = api.get("/api/v1/robots").await;
    assert_eq!(robots.status, StatusCode::OK, "{}", robots.json);
    let view = &robots.json[0];
    assert_eq!(view["name"], "ur-ros");
    assert_eq!(view["backend"], "rosbridge");
    assert_eq!(view["connection"]["state"], "connected", "{view}");
    assert!(view["connection"]["reason"].is_null());
    assert_eq!(view["capabilities"]["can_move"], true);
    assert_eq!(view["capabilities"]["has_probe"], true);
    assert_eq!(view["capabilities"]["simulated"], false);
    assert!((vec3(&view["tcp_mm"]) - Vector3::new(500.0, -100.0, 80.0)).norm() < 1e-6);

    let (id, created) = create_session(&api, "ur-ros", "iso5-close", "table-R").await;
    let markers: Vec<(String, Vector3<f64>)> = created["markers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| (m["name"].as_str().unwrap().to_owned(), vec3(&m["user_mm"])))
        .collect();
    assert_eq!(markers.len(), 5);
    // The simulator's guide route does not exist for a real robot.
    let guide = api
        .post(
            &format!("/api/v1/sessions/{id}/sim/guide"),
            json!({"marker": "P1"}),
        )
        .await;
    assert_eq!(guide.status, StatusCode::NOT_FOUND, "{}", guide.json);

    for (i, (name, user_mm)) in markers.iter().enumerate() {
        let target = truth.robot_mm(*user_mm);
        robot.move_linear(target, 250.0).await.unwrap();
        let captured = api
            .post(
                &format!("/api/v1/sessions/{id}/captures"),
                json!({"marker": name}),
            )
            .await;
        assert_eq!(captured.status, StatusCode::CREATED, "{}", captured.json);
        let capture = &captured.json["markers"][i]["capture"];
        assert_eq!(captured.json["markers"][i]["name"], name.as_str());
        assert_eq!(capture["source"], "backend");
        let robot_mm = vec3(&capture["robot_mm"]);
        assert!(
            (robot_mm - target).norm() <= 0.2,
            "{name}: {robot_mm:?} vs {target:?}"
        );
        assert!(captured.json["wrong_marker"].is_null(), "{}", captured.json);
    }

    let solved = api
        .post(&format!("/api/v1/sessions/{id}/solve"), json!({}))
        .await;
    assert_eq!(solved.status, StatusCode::OK, "{}", solved.json);
    let rms = solved.json["solution"]["quality"]["rms_mm"]
        .as_f64()
        .unwrap();
    assert!(rms < 0.01, "rms {rms} mm");
    let accepted = api
        .post(&format!("/api/v1/sessions/{id}/accept"), json!({}))
        .await;
    assert_eq!(accepted.status, StatusCode::CREATED, "{}", accepted.json);
    let m = &accepted.json["matrix"];
    let at = |r: usize, c: usize| m[r][c].as_f64().unwrap();
    let rotation = Matrix3::from_fn(at);
    let translation = Vector3::new(at(0, 3), at(1, 3), at(2, 3));
    let off_mm = (translation - truth.translation_mm).norm();
    let off_deg = Rotation3::from_matrix_unchecked(rotation.transpose() * truth.rotation)
        .angle()
        .to_degrees();
    assert!(off_mm < 0.01, "origin off by {off_mm} mm");
    assert!(off_deg < 0.001, "axes off by {off_deg}°");

    // The robots list shows an outage, with its reason, and a capture is refused.
    server.outage().await;
    let mut shown = Value::Null;
    let deadline = Instant::now() + Duration::from_secs(2);
    while Instant::now() < deadline {
        shown = api.get("/api/v1/robots").await.json[0]["connection"].clone();
        if shown["state"] != "connected" {
            break;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert!(
        shown["state"] == "lost" || shown["state"] == "reconnecting",
        "{shown}"
    );
    assert!(
        shown["reason"]
            .as_str()
            .is_some_and(|r| r.contains("websocket")),
        "{shown}"
    );
    let (id, _) = create_session(&api, "ur-ros", "iso5-close", "table-R").await;
    capture_refused_offline(&api, id, "P1").await;
    web.stop().await.unwrap();
}

/// A real rosbridge server turns NaN and ±inf into JSON `null`: such a probe reading reads as
/// out of range and such a pose is refused, each saying why, instead of vanishing (which made a
/// verification run end "reading 4.7 s old").
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_null_from_rosbridge_is_a_refused_reading_with_its_reason() {
    let server = RosbridgeServer::start(arm(Vector3::new(0.3, 0.1, 0.02), 0.2)).await;
    let robot = RosRobot::connect(ros_config(server.url()));
    connected(&robot).await;
    wait_until("the probe reads", Duration::from_secs(1), || {
        robot
            .read_probe()
            .now_or_never()
            .is_some_and(|r| r.is_ok_and(|mm| (mm - 12.3).abs() < 1e-9))
    })
    .await;

    server.set_probe_m(f64::NAN);
    let mut refused = None;
    wait_until(
        "the null probe reading arrives",
        Duration::from_secs(1),
        || {
            refused = robot.read_probe().now_or_never().and_then(Result::err);
            refused.is_some()
        },
    )
    .await;
    let refused = refused.unwrap();
    assert!(
        matches!(refused, RobotError::ProbeOutOfRange { .. }),
        "{refused}"
    );
    let said = refused.to_string();
    assert!(
        said.contains(PROBE) && said.contains("data is null") && said.contains("NaN"),
        "{said}"
    );

    server.set_position_m(Vector3::new(f64::NAN, 0.1, 0.02));
    let mut lost = ConnectionState::Connected;
    wait_until(
        "the robot shows the refused poses",
        Duration::from_secs(2),
        || {
            lost = connection(&robot);
            lost != ConnectionState::Connected
        },
    )
    .await;
    assert!(
        matches!(&lost, ConnectionState::Lost { reason }
            if reason.contains("no usable pose") && reason.contains("pose.position.x is null")),
        "{lost:?}"
    );
    let capture = robot.capture(BurstSpec::default()).await.unwrap_err();
    assert!(
        matches!(capture, RobotError::NotConnected { .. }),
        "{capture}"
    );
    assert!(capture.to_string().contains("null"), "{capture}");

    // A number again, and the robot is back without reconnecting.
    server.set_position_m(Vector3::new(0.3, 0.1, 0.02));
    connected(&robot).await;
    assert!(robot.capture(BurstSpec::default()).await.is_ok());
    assert_eq!(server.connections_accepted(), 1);
}
