//! The connection to a ROS robot, written once against roslibrust's generic topic traits.
//!
//! One task per robot owns the node handle (dropping it would shut the ROS node down), keeps
//! the connection up, and reconnects with backoff when it fails. Each subscription drains in
//! its own task into a "latest value" channel, so a slow reader never stalls the stream and
//! a `Lagged` error is only a warning. Motion goals are re-sent until the pose shows the robot
//! took them, because the first message on a new ROS connection can be lost.

use std::collections::VecDeque;
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};

use nalgebra::{UnitQuaternion, Vector3};
use roslibrust::{Publish, RosMessageType, Subscribe, TopicProvider};
use tokio::sync::watch;
use tokio::task::JoinSet;

use super::config::RosConfig;
use super::convert;
use super::msgs::{geometry_msgs, std_msgs};
use super::transport::Transport;
use crate::calib::landmark::DetectedLandmark;
use crate::robot::{ConnectionState, RobotState, TcpReading};

/// How far back the pose history reaches when deciding whether the robot moves.
const STILL_WINDOW: Duration = Duration::from_millis(250);
/// How often the link checks staleness and re-sends goals.
const TICK: Duration = Duration::from_millis(100);
/// A failing subscription is retried after this pause rather than in a busy loop.
const ERROR_PAUSE: Duration = Duration::from_millis(20);
/// Repeated warnings of one kind are logged at most this often.
const WARN_EVERY: Duration = Duration::from_secs(5);

/// The latest TCP pose, with when it arrived.
#[derive(Clone, Debug)]
pub struct PoseSample {
    pub reading: TcpReading,
    pub received: Instant,
    /// The pose moved more than the still tolerance over the last 0.25 s.
    pub moving: bool,
}

/// The latest probe reading, mm, with when it arrived.
#[derive(Clone, Debug)]
pub struct ProbeSample {
    /// The reading, or why the message carried none (rosbridge's `null` for NaN).
    pub mm: Result<f64, String>,
    pub received: Instant,
}

/// The latest pose message that was refused, and why: while no usable pose follows it, the
/// robot's reason says this rather than only that poses stopped.
#[derive(Clone, Debug)]
pub struct Refusal {
    pub why: String,
    pub received: Instant,
}

/// The latest landmark the camera saw, with when it arrived.
#[derive(Clone, Debug)]
pub struct LandmarkSample {
    /// The detection, or why it cannot be used (so the operator hears why, not "nothing").
    pub landmark: Result<DetectedLandmark, String>,
    pub received: Instant,
}

/// The motion goal in force, if any.
#[derive(Clone, Debug)]
pub struct Goal {
    pub id: u64,
    pub target_mm: Vector3<f64>,
    pub orientation: UnitQuaternion<f64>,
    /// The pose shows the robot took the goal: it is not re-sent any more.
    pub taken: bool,
}

/// What the backend and the link share: the link writes the readings, the backend the goal.
pub struct Shared {
    pub config: RosConfig,
    pub state: watch::Sender<RobotState>,
    pub pose: watch::Sender<Option<PoseSample>>,
    pub pose_refused: watch::Sender<Option<Refusal>>,
    pub probe: watch::Sender<Option<ProbeSample>>,
    pub landmark: watch::Sender<Option<LandmarkSample>>,
    pub goal: watch::Sender<Option<Goal>>,
}

impl Shared {
    pub fn new(config: RosConfig) -> Self {
        let reason = format!("connecting to {}", config.transport.describe());
        Self {
            config,
            state: watch::Sender::new(RobotState {
                connection: ConnectionState::Lost { reason },
                tcp: None,
                moving: false,
            }),
            pose: watch::Sender::new(None),
            pose_refused: watch::Sender::new(None),
            probe: watch::Sender::new(None),
            landmark: watch::Sender::new(None),
            goal: watch::Sender::new(None),
        }
    }

    /// Why the latest pose message was refused, if it came after the latest usable pose.
    pub fn pose_refusal(&self) -> Option<String> {
        let refused = self.pose_refused.borrow().clone()?;
        let usable = self.pose.borrow().as_ref().map(|p| p.received);
        usable
            .is_none_or(|at| refused.received > at)
            .then_some(refused.why)
    }

    fn set_connection(&self, connection: ConnectionState) {
        self.state.send_if_modified(|state| {
            let changed = state.connection != connection;
            state.connection = connection.clone();
            changed
        });
    }
}

/// Keeps the robot connected for as long as the backend lives (the backend aborts it).
pub async fn run<T: Transport>(transport: T, shared: Arc<Shared>) {
    let tuning = shared.config.tuning.clone();
    let mut attempt = 0;
    loop {
        let connected = tokio::time::timeout(tuning.connect_timeout(), transport.connect()).await;
        let reason = match connected {
            Err(_) => format!(
                "{} did not answer within {:.1} s",
                shared.config.transport.describe(),
                tuning.connect_timeout_s
            ),
            Ok(Err(refused)) => refused.to_string(),
            Ok(Ok(ros)) => {
                let (reason, had_poses) = serve::<T>(&ros, &shared).await;
                if had_poses {
                    attempt = 0;
                }
                reason
            }
        };
        attempt += 1;
        tracing::warn!(robot = %shared.config.name, attempt, %reason, "ROS link down; retrying");
        shared.set_connection(ConnectionState::Reconnecting {
            attempt,
            reason: reason.clone(),
        });
        tokio::time::sleep(tuning.backoff(attempt)).await;
    }
}

/// Serves one connection until it fails; returns why, and whether any pose arrived.
async fn serve<T: Transport>(ros: &T::Ros, shared: &Arc<Shared>) -> (String, bool) {
    let config = &shared.config;
    let tuning = &config.tuning;
    let mut drains = JoinSet::new();

    let poses = match subscribe::<T::Ros, geometry_msgs::PoseStamped>(
        ros,
        shared,
        &config.pose_topic,
    )
    .await
    {
        Ok(subscriber) => subscriber,
        Err(reason) => return (reason, false),
    };
    let pose_shared = shared.clone();
    let mut history = VecDeque::new();
    drains.spawn(drain(
        poses,
        shared.clone(),
        config.pose_topic.clone(),
        move |msg| record_pose(&pose_shared, &mut history, msg),
    ));

    if let Some(topic) = &config.probe_topic {
        let probes = match subscribe::<T::Ros, std_msgs::Float64>(ros, shared, topic).await {
            Ok(subscriber) => subscriber,
            Err(reason) => return (reason, false),
        };
        let probe_shared = shared.clone();
        drains.spawn(drain(probes, shared.clone(), topic.clone(), move |msg| {
            let mm = msg.map(|msg| convert::probe_from_msg(&msg));
            probe_shared.probe.send_replace(Some(ProbeSample {
                mm: mm.clone(),
                received: Instant::now(),
            }));
            // Kept as the latest reading, so reading the probe says why; logged too.
            mm.map(|_| ())
        }));
    }

    if let Some(topic) = &config.landmark_topic {
        let landmarks =
            match subscribe::<T::Ros, geometry_msgs::PoseStamped>(ros, shared, topic).await {
                Ok(subscriber) => subscriber,
                Err(reason) => return (reason, false),
            };
        let landmark_shared = shared.clone();
        drains.spawn(drain(
            landmarks,
            shared.clone(),
            topic.clone(),
            move |msg| {
                let base = &landmark_shared.config.tuning.base_frame;
                let landmark = msg.and_then(|msg| {
                    convert::landmark_from_msg(&msg, base).map_err(|e| e.to_string())
                });
                landmark_shared.landmark.send_replace(Some(LandmarkSample {
                    landmark: landmark.clone(),
                    received: Instant::now(),
                }));
                landmark.map(|_| ())
            },
        ));
    }

    let goals = match &config.goal_topic {
        Some(topic) => {
            let advertised = tokio::time::timeout(
                tuning.connect_timeout(),
                ros.advertise::<geometry_msgs::PoseStamped>(topic.as_str()),
            )
            .await;
            match advertised {
                Ok(Ok(publisher)) => Some((publisher, topic)),
                Ok(Err(e)) => return (format!("cannot advertise {topic}: {e}"), false),
                Err(_) => return (format!("advertising {topic} timed out"), false),
            }
        }
        None => None,
    };

    let linked_at = Instant::now();
    let mut goal_changes = shared.goal.subscribe();
    let mut sent: Option<(u64, Instant)> = None;
    let mut seq = 0u32;
    let mut ticker = tokio::time::interval(TICK);
    loop {
        tokio::select! {
            _ = ticker.tick() => {}
            _ = goal_changes.changed() => {}
        }
        let had_poses = || {
            shared
                .pose
                .borrow()
                .as_ref()
                .is_some_and(|p| p.received >= linked_at)
        };
        if let Some(reason) = T::lost(ros) {
            return (reason, had_poses());
        }
        let last_pose = shared.pose.borrow().as_ref().map(|p| p.received);
        // Whether to rebuild the link counts only poses of this connection; the operator is
        // told how long the robot has been silent across reconnections.
        let link_silent_for = last_pose
            .filter(|at| *at >= linked_at)
            .unwrap_or(linked_at)
            .elapsed();
        let silent_s = last_pose.unwrap_or(linked_at).elapsed().as_secs_f64();
        // A refused pose is why there is none; without one, the driver may be gone.
        let silence = match shared.pose_refusal() {
            Some(why) => Err(format!(
                "no usable pose on {} for {silent_s:.1} s: {why}",
                config.pose_topic
            )),
            None => Ok(format!(
                "no pose on {} for {silent_s:.1} s",
                config.pose_topic
            )),
        };
        if link_silent_for > tuning.reconnect_after() {
            let reason = match silence {
                Err(refused) => refused,
                Ok(silent) => format!(
                    "{silent}: is the robot's driver running and publishing \
                     geometry_msgs/PoseStamped there?"
                ),
            };
            return (reason, had_poses());
        }
        if link_silent_for > tuning.max_pose_age() {
            let (Ok(reason) | Err(reason)) = silence;
            shared.set_connection(ConnectionState::Lost { reason });
        }

        let goal = shared.goal.borrow().clone();
        if let (Some((publisher, topic)), Some(goal)) = (&goals, goal) {
            let due = match sent {
                Some((id, at)) => id != goal.id || at.elapsed() >= tuning.goal_resend(),
                None => true,
            };
            if !goal.taken && due {
                seq = seq.wrapping_add(1);
                let msg =
                    convert::goal_msg(&goal.target_mm, &goal.orientation, &tuning.base_frame, seq);
                // roslibrust's publish has no timeout of its own and can wait out an outage.
                let published =
                    tokio::time::timeout(tuning.connect_timeout(), publisher.publish(&msg)).await;
                let failure = match published {
                    Ok(Ok(())) => None,
                    Ok(Err(e)) => Some(e.to_string()),
                    Err(_) => Some("timed out".to_string()),
                };
                if let Some(error) = failure {
                    tracing::warn!(robot = %config.name, %topic, %error, "publishing a motion goal failed; will re-send");
                }
                sent = Some((goal.id, Instant::now()));
            }
        }
    }
}

async fn subscribe<R: TopicProvider, M: RosMessageType>(
    ros: &R,
    shared: &Shared,
    topic: &str,
) -> Result<R::Subscriber<M>, String> {
    match tokio::time::timeout(
        shared.config.tuning.connect_timeout(),
        ros.subscribe::<M>(topic),
    )
    .await
    {
        Ok(Ok(subscriber)) => Ok(subscriber),
        Ok(Err(e)) => Err(format!("cannot subscribe to {topic}: {e}")),
        Err(_) => Err(format!("subscribing to {topic} timed out")),
    }
}

/// Reads a subscription for as long as the connection lives, handing each message to
/// `accept`, or why it could not be read (a `null` where a number belongs): such a reading is
/// refused with its reason, never silently dropped. Other errors (a lagging reader) and the
/// refusals `accept` returns are warnings.
async fn drain<M, S, F>(mut subscriber: S, shared: Arc<Shared>, topic: String, mut accept: F)
where
    M: RosMessageType,
    S: Subscribe<M>,
    F: FnMut(Result<M, String>) -> Result<(), String>,
{
    let mut last_warning: Option<Instant> = None;
    let mut warn = |what: String| {
        if last_warning.is_none_or(|at| at.elapsed() >= WARN_EVERY) {
            tracing::warn!(robot = %shared.config.name, %topic, "{what}; reading on");
            last_warning = Some(Instant::now());
        }
    };
    loop {
        let read = match subscriber.next().await {
            Ok(msg) => Ok(msg),
            Err(roslibrust::Error::SerializationError(why)) => Err(why),
            Err(e) => {
                warn(format!("subscription error: {e}"));
                tokio::time::sleep(ERROR_PAUSE).await;
                continue;
            }
        };
        if let Err(why) = accept(read) {
            warn(format!("refused a message: {why}"));
        }
    }
}

/// Stores a pose as the latest one and updates the live state: connected, where, moving.
/// A pose that cannot be used is kept as the latest refusal.
fn record_pose(
    shared: &Shared,
    history: &mut VecDeque<(Instant, Vector3<f64>)>,
    msg: Result<geometry_msgs::PoseStamped, String>,
) -> Result<(), String> {
    let now = Instant::now();
    let pose = msg.and_then(|msg| convert::pose_from_msg(&msg).map_err(|e| e.to_string()));
    let (position_mm, orientation) = match pose {
        Ok(pose) => pose,
        Err(why) => {
            shared.pose_refused.send_replace(Some(Refusal {
                why: why.clone(),
                received: now,
            }));
            return Err(why);
        }
    };
    while history
        .front()
        .is_some_and(|(at, _)| now.duration_since(*at) > STILL_WINDOW)
    {
        history.pop_front();
    }
    history.push_back((now, position_mm));
    // The same measure as a capture burst's spread, so reading noise alone is not motion.
    let mean = history.iter().map(|(_, p)| p).sum::<Vector3<f64>>() / history.len() as f64;
    let moving = history
        .iter()
        .any(|(_, p)| (p - mean).norm() > shared.config.tuning.still_tolerance_mm);
    // Reception time, not the header stamp: the robot's clock need not agree with ours.
    let reading = TcpReading {
        position_mm,
        orientation,
        at: SystemTime::now(),
    };
    shared.pose.send_replace(Some(PoseSample {
        reading: reading.clone(),
        received: now,
        moving,
    }));
    shared.state.send_modify(|state| {
        state.connection = ConnectionState::Connected;
        state.tcp = Some(reading);
        state.moving = moving;
    });
    Ok(())
}
