//! The ROS backend on roslibrust's mock transport: no ROS needed. A fake robot task plays the
//! robot's driver on the mock graph.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

use nalgebra::{UnitQuaternion, Vector3};
use roslibrust::mock::MockRos;
use roslibrust::{Publish, RosMessageType, Subscribe, TopicProvider};
use tokio::sync::Mutex;

use super::msgs::{geometry_msgs, std_msgs};
use super::*;

const POSE: &str = "/arm/tcp_pose";
const GOAL: &str = "/arm/goal";
const PROBE: &str = "/arm/probe";
const LANDMARK: &str = "/arm/landmark_pose";

struct Mock(MockRos);

impl Transport for Mock {
    type Ros = MockRos;
    async fn connect(&self) -> Result<MockRos, transport::ConnectError> {
        Ok(self.0.clone())
    }
}

/// A transport whose every attempt fails, counting them.
struct Refusing(Arc<AtomicUsize>);

impl Transport for Refusing {
    type Ros = MockRos;
    async fn connect(&self) -> Result<MockRos, transport::ConnectError> {
        self.0.fetch_add(1, Ordering::SeqCst);
        Err(transport::ConnectError::Bridge {
            url: "ws://127.0.0.1:9".into(),
            source: tokio_tungstenite::tungstenite::Error::Io(
                std::io::ErrorKind::ConnectionRefused.into(),
            ),
        })
    }
}

/// A transport that never answers, like rosbridge's client on a silent server.
struct Silent;

impl Transport for Silent {
    type Ros = MockRos;
    async fn connect(&self) -> Result<MockRos, transport::ConnectError> {
        std::future::pending().await
    }
}

fn config(goal: bool, probe: bool) -> RosConfig {
    RosConfig {
        name: "arm".into(),
        transport: RosTransport::Ros1 {
            master_uri: "http://127.0.0.1:11311".into(),
        },
        pose_topic: POSE.into(),
        goal_topic: goal.then(|| GOAL.into()),
        probe_topic: probe.then(|| PROBE.into()),
        landmark_topic: None,
        tuning: RosTuning {
            max_pose_age_s: 0.2,
            connect_timeout_s: 0.3,
            reconnect_after_s: 1.0,
            max_backoff_s: 0.5,
            goal_resend_s: 0.1,
            move_timeout_s: 3.0,
            ..RosTuning::default()
        },
    }
}

fn pose_m(position_m: Vector3<f64>) -> geometry_msgs::PoseStamped {
    convert::goal_msg(
        &(position_m * 1000.0),
        &UnitQuaternion::identity(),
        "base",
        0,
    )
}

/// The robot's driver: publishes its pose at 100 Hz, moves to each goal at 200 mm/s, and
/// (like a real new ROS connection can) loses the first goal it is sent.
struct FakeDriver {
    position_m: Arc<Mutex<Vector3<f64>>>,
    publishing: Arc<AtomicBool>,
    goals_seen: Arc<AtomicUsize>,
}

impl FakeDriver {
    async fn start(ros: &MockRos, start_m: Vector3<f64>) -> Self {
        let driver = Self {
            position_m: Arc::new(Mutex::new(start_m)),
            publishing: Arc::new(AtomicBool::new(true)),
            goals_seen: Arc::new(AtomicUsize::new(0)),
        };
        let publisher = ros
            .advertise::<geometry_msgs::PoseStamped>(POSE)
            .await
            .unwrap();
        let mut goals = ros
            .subscribe::<geometry_msgs::PoseStamped>(GOAL)
            .await
            .unwrap();
        let target = Arc::new(Mutex::new(None::<Vector3<f64>>));
        let (seen, goal_target) = (driver.goals_seen.clone(), target.clone());
        tokio::spawn(async move {
            while let Ok(goal) = goals.next().await {
                if seen.fetch_add(1, Ordering::SeqCst) == 0 {
                    continue; // the lost first message
                }
                let p = goal.pose.position;
                *goal_target.lock().await = Some(Vector3::new(p.x, p.y, p.z));
            }
        });
        let (position, publishing) = (driver.position_m.clone(), driver.publishing.clone());
        tokio::spawn(async move {
            let step_m = 0.2 * 0.01;
            loop {
                tokio::time::sleep(Duration::from_millis(10)).await;
                let mut here = position.lock().await;
                if let Some(goal) = *target.lock().await {
                    let to_go = goal - *here;
                    *here += if to_go.norm() <= step_m {
                        to_go
                    } else {
                        to_go.normalize() * step_m
                    };
                }
                if publishing.load(Ordering::SeqCst) {
                    let _ = publisher.publish(&pose_m(*here)).await;
                }
            }
        });
        driver
    }
}

async fn wait_until(what: &str, mut done: impl FnMut() -> bool) {
    for _ in 0..300 {
        if done() {
            return;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    panic!("timed out waiting until {what}");
}

fn connected(robot: &RosRobot) -> bool {
    robot.watch().borrow().connection == ConnectionState::Connected
}

#[test]
fn generated_messages_carry_ros1_md5_sums() {
    // The sums ROS 1's own rospy computes for these types.
    assert_eq!(
        geometry_msgs::PoseStamped::DESCRIPTION.md5sum,
        "d3812c3cbc69362b77dc0b19b345f8f5"
    );
    assert_eq!(
        std_msgs::Float64::DESCRIPTION.md5sum,
        "fdb28210bfa9d7c91146260178d9a584"
    );
}

#[tokio::test]
async fn poses_in_metres_are_captured_in_millimetres() {
    let ros = MockRos::new();
    let robot = RosRobot::with_transport(config(false, false), Mock(ros.clone()));
    let _driver = FakeDriver::start(&ros, Vector3::new(0.4, -0.1, 0.05)).await;
    wait_until("the robot connects", || connected(&robot)).await;

    let tcp = robot.tcp().await.unwrap();
    assert!((tcp.position_mm - Vector3::new(400.0, -100.0, 50.0)).norm() < 1e-9);
    assert!(robot.is_still().await.unwrap());
    let capture = robot.capture(BurstSpec::default()).await.unwrap();
    assert_eq!(capture.readings.len(), 10);
    assert!((capture.position_mm - Vector3::new(400.0, -100.0, 50.0)).norm() < 1e-9);
    // Ten distinct messages, not one reading ten times.
    let times: std::collections::BTreeSet<_> = capture.readings.iter().map(|r| r.at).collect();
    assert_eq!(times.len(), 10);
    let caps = robot.capabilities();
    assert!(!caps.can_move && !caps.has_probe && !caps.simulated);
}

#[tokio::test]
async fn a_stale_pose_is_not_captured_and_the_robot_shows_as_lost() {
    let ros = MockRos::new();
    let robot = RosRobot::with_transport(config(false, false), Mock(ros.clone()));
    let driver = FakeDriver::start(&ros, Vector3::new(0.4, 0.0, 0.0)).await;
    wait_until("the robot connects", || connected(&robot)).await;

    driver.publishing.store(false, Ordering::SeqCst);
    tokio::time::sleep(Duration::from_millis(400)).await;
    let err = robot.capture(BurstSpec::default()).await.unwrap_err();
    assert!(matches!(err, RobotError::NotConnected { .. }), "{err}");
    assert!(err.to_string().contains("s old (limit 0.20 s)"), "{err}");
    let state = robot.watch().borrow().connection.clone();
    assert!(
        matches!(&state, ConnectionState::Lost { reason } if reason.contains(POSE)),
        "{state:?}"
    );

    // The stream comes back: so does the robot, on the same link.
    driver.publishing.store(true, Ordering::SeqCst);
    wait_until("the robot is back", || connected(&robot)).await;
    assert!(robot.capture(BurstSpec::default()).await.is_ok());
}

/// A NaN pose on native ROS is refused, and the robot says so rather than only that the
/// poses stopped; a stale good pose is not captured meanwhile.
#[tokio::test]
async fn a_nan_pose_is_refused_and_the_robot_says_why() {
    let ros = MockRos::new();
    let robot = RosRobot::with_transport(config(false, false), Mock(ros.clone()));
    let driver = FakeDriver::start(&ros, Vector3::new(0.4, 0.0, 0.0)).await;
    wait_until("the robot connects", || connected(&robot)).await;

    *driver.position_m.lock().await = Vector3::new(0.4, f64::NAN, 0.0);
    wait_until("the robot shows the refused poses", || !connected(&robot)).await;
    let shown = robot.watch().borrow().connection.clone();
    assert!(
        matches!(&shown, ConnectionState::Lost { reason }
            if reason.contains("no usable pose") && reason.contains("non-finite")),
        "{shown:?}"
    );
    let err = robot.capture(BurstSpec::default()).await.unwrap_err();
    assert!(
        matches!(&err, RobotError::NotConnected { reason, .. } if reason.contains("refused")),
        "{err}"
    );
}

#[tokio::test]
async fn a_lost_first_goal_is_sent_again_until_the_robot_takes_it() {
    let ros = MockRos::new();
    let robot = RosRobot::with_transport(config(true, false), Mock(ros.clone()));
    let driver = FakeDriver::start(&ros, Vector3::new(0.4, 0.0, 0.1)).await;
    wait_until("the robot connects", || connected(&robot)).await;
    assert!(robot.capabilities().can_move);

    let target = Vector3::new(420.0, 10.0, 95.0);
    robot.move_linear(target, 100.0).await.unwrap();
    assert!((robot.tcp().await.unwrap().position_mm - target).norm() <= 0.2);
    assert!(
        driver.goals_seen.load(Ordering::SeqCst) >= 2,
        "the goal was re-sent"
    );
    // Arrived: the goal is withdrawn, so it is not sent any more.
    assert!(robot.shared.goal.borrow().is_none());

    robot.jog(Vector3::new(0.0, 0.0, 5.0)).await.unwrap();
    assert!((robot.tcp().await.unwrap().position_mm.z - 100.0).abs() <= 0.2);
}

#[tokio::test]
async fn a_goal_the_robot_never_takes_times_out_with_the_topic_named() {
    let ros = MockRos::new();
    let mut config = config(true, false);
    config.tuning.move_timeout_s = 0.5;
    let robot = RosRobot::with_transport(config, Mock(ros.clone()));
    // A driver that publishes poses but follows no goals.
    let publisher = ros
        .advertise::<geometry_msgs::PoseStamped>(POSE)
        .await
        .unwrap();
    tokio::spawn(async move {
        loop {
            let _ = publisher
                .publish(&pose_m(Vector3::new(0.4, 0.0, 0.1)))
                .await;
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    });
    wait_until("the robot connects", || connected(&robot)).await;
    let err = robot
        .move_linear(Vector3::new(450.0, 0.0, 100.0), 100.0)
        .await
        .unwrap_err();
    assert!(matches!(err, RobotError::Timeout { .. }), "{err}");
    assert!(err.to_string().contains(GOAL), "{err}");
    assert!(robot.shared.goal.borrow().is_none());
}

#[tokio::test]
async fn without_a_goal_topic_the_robot_cannot_be_moved() {
    let robot = RosRobot::with_transport(config(false, false), Mock(MockRos::new()));
    let err = robot
        .move_linear(Vector3::new(1.0, 2.0, 3.0), 50.0)
        .await
        .unwrap_err();
    assert!(matches!(err, RobotError::Unsupported { .. }), "{err}");
    assert!(err.to_string().contains("goal_topic"));
}

#[tokio::test]
async fn a_lagging_subscription_warns_and_reads_on() {
    let ros = MockRos::new();
    let robot = RosRobot::with_transport(config(false, false), Mock(ros.clone()));
    let publisher = ros
        .advertise::<geometry_msgs::PoseStamped>(POSE)
        .await
        .unwrap();
    while !connected(&robot) {
        publisher
            .publish(&pose_m(Vector3::new(0.1, 0.0, 0.0)))
            .await
            .unwrap();
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    // Far more messages than the mock's channel holds, with no pause for the reader.
    for i in 0..200 {
        publisher
            .publish(&pose_m(Vector3::new(0.1, 0.0, i as f64 * 1e-6)))
            .await
            .unwrap();
    }
    tokio::task::yield_now().await;
    publisher
        .publish(&pose_m(Vector3::new(0.3, 0.0, 0.0)))
        .await
        .unwrap();
    wait_until("the last pose arrives", || {
        robot
            .watch()
            .borrow()
            .tcp
            .as_ref()
            .is_some_and(|t| (t.position_mm.x - 300.0).abs() < 1e-9)
    })
    .await;
}

#[tokio::test]
async fn a_landmark_pose_in_the_base_frame_is_detected_in_millimetres() {
    let ros = MockRos::new();
    let with_camera = RosConfig {
        landmark_topic: Some(LANDMARK.into()),
        ..config(false, false)
    };
    let robot = RosRobot::with_transport(with_camera, Mock(ros.clone()));
    let _driver = FakeDriver::start(&ros, Vector3::new(0.4, 0.0, 0.2)).await;
    let detector = ros
        .advertise::<geometry_msgs::PoseStamped>(LANDMARK)
        .await
        .unwrap();
    wait_until("the robot connects", || connected(&robot)).await;
    assert!(robot.capabilities().landmarks);
    let none = robot.detect_landmark().await.unwrap_err();
    assert!(
        none.to_string().contains("no landmark has been seen"),
        "{none}"
    );

    let turned = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.5);
    let seen = convert::goal_msg(&Vector3::new(420.0, 15.0, 1.5), &turned, "base", 0);
    detector.publish(&seen).await.unwrap();
    wait_until("the landmark is seen", || {
        robot.shared.landmark.borrow().is_some()
    })
    .await;
    let landmark = robot.detect_landmark().await.unwrap();
    assert!((landmark.position_mm - Vector3::new(420.0, 15.0, 1.5)).norm() < 1e-9);
    assert!((landmark.rotation - turned.to_rotation_matrix().matrix()).norm() < 1e-12);
    assert_eq!(landmark.id, None);

    // A detection in the camera's frame would be silently wrong as the base frame's.
    let in_camera = convert::goal_msg(&Vector3::new(0.0, 0.0, 200.0), &turned, "camera", 0);
    detector.publish(&in_camera).await.unwrap();
    wait_until("the camera-frame pose arrives", || {
        robot
            .shared
            .landmark
            .borrow()
            .as_ref()
            .is_some_and(|l| l.landmark.is_err())
    })
    .await;
    let wrong = robot.detect_landmark().await.unwrap_err().to_string();
    assert!(
        wrong.contains("not the robot's base frame \"base\""),
        "{wrong}"
    );

    // The detector stops publishing when the landmark leaves the view.
    tokio::time::sleep(Duration::from_millis(300)).await;
    let stale = robot.detect_landmark().await.unwrap_err().to_string();
    assert!(stale.contains("has not seen a landmark for"), "{stale}");

    let without = RosRobot::with_transport(config(false, false), Mock(MockRos::new()));
    assert!(matches!(
        without.detect_landmark().await.unwrap_err(),
        RobotError::Unsupported { .. }
    ));
}

#[tokio::test]
async fn probe_readings_are_millimetres_and_out_of_range_is_said() {
    let ros = MockRos::new();
    let robot = RosRobot::with_transport(config(false, true), Mock(ros.clone()));
    let _driver = FakeDriver::start(&ros, Vector3::new(0.4, 0.0, 0.0)).await;
    let probe = ros.advertise::<std_msgs::Float64>(PROBE).await.unwrap();
    wait_until("the robot connects", || connected(&robot)).await;
    assert!(robot.capabilities().has_probe);
    probe
        .publish(&std_msgs::Float64 { data: 0.0012 })
        .await
        .unwrap();
    wait_until("the probe reads", || robot.shared.probe.borrow().is_some()).await;
    assert!((robot.read_probe().await.unwrap() - 1.2).abs() < 1e-12);

    probe
        .publish(&std_msgs::Float64 {
            data: f64::INFINITY,
        })
        .await
        .unwrap();
    wait_until("the probe reads inf", || {
        robot
            .shared
            .probe
            .borrow()
            .as_ref()
            .is_some_and(|p| p.mm.as_ref().is_ok_and(|mm| mm.is_infinite()))
    })
    .await;
    let err = robot.read_probe().await.unwrap_err();
    assert!(matches!(err, RobotError::ProbeOutOfRange { .. }), "{err}");

    let without = RosRobot::with_transport(config(false, false), Mock(MockRos::new()));
    assert!(matches!(
        without.read_probe().await.unwrap_err(),
        RobotError::Unsupported { .. }
    ));
}

#[tokio::test]
async fn an_unreachable_robot_shows_why_and_is_retried_with_backoff() {
    let attempts = Arc::new(AtomicUsize::new(0));
    let robot = RosRobot::with_transport(config(false, false), Refusing(attempts.clone()));
    wait_until("three attempts", || attempts.load(Ordering::SeqCst) >= 3).await;
    let state = robot.watch().borrow().connection.clone();
    assert!(
        matches!(&state, ConnectionState::Reconnecting { attempt, reason }
            if *attempt >= 2 && reason.contains("connection refused")),
        "{state:?}"
    );
    let err = robot.tcp().await.unwrap_err();
    assert!(err.to_string().contains("connection refused"), "{err}");
}

#[tokio::test]
async fn connecting_times_out_instead_of_waiting_for_ever() {
    let robot = RosRobot::with_transport(config(false, false), Silent);
    wait_until("the connect attempt times out", || {
        matches!(
            &robot.watch().borrow().connection,
            ConnectionState::Reconnecting { reason, .. } if reason.contains("did not answer within 0.3 s")
        )
    })
    .await;
}
