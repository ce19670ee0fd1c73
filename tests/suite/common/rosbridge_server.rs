//! A rosbridge v2 server that plays a robot, so the ROS backend can be tested over a real
//! websocket with roslibrust's real client and no ROS installation.
//!
//! It speaks the part of the protocol roslibrust's client uses: `subscribe` / `unsubscribe`
//! (the pose topic streams `geometry_msgs/PoseStamped` in metres at 50 Hz, the probe topic
//! `std_msgs/Float64` in metres), `advertise` / `unadvertise` and `publish` (goals on the goal
//! topic move the simulated TCP toward them). Like a real new connection can, it loses the
//! first goal of every connection, so the backend's re-send is exercised. It records every
//! op it receives, and can go away (drop every connection, stop listening) and come back on
//! the same port.

use std::collections::{BTreeMap, BTreeSet};
use std::net::SocketAddr;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant, SystemTime};

use futures::{SinkExt, StreamExt};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde_json::{Value, json};
use tokio::net::{TcpListener, TcpSocket, TcpStream};
use tokio::task::{JoinHandle, JoinSet};
use tokio_tungstenite::tungstenite::Message;

pub const POSE_TYPE: &str = "geometry_msgs/PoseStamped";
pub const FLOAT64_TYPE: &str = "std_msgs/Float64";

/// Pose and probe streams: 50 Hz, as a cobot's driver typically publishes.
const STREAM_PERIOD: Duration = Duration::from_millis(20);
/// The simulated TCP's motion is integrated at 100 Hz.
const MOTION_PERIOD: Duration = Duration::from_millis(10);

/// The robot the server plays.
#[derive(Clone, Debug)]
pub struct ArmSetup {
    pub pose_topic: String,
    pub goal_topic: String,
    pub probe_topic: String,
    /// `header.frame_id` of the poses it publishes; goals in any other frame are not followed.
    pub base_frame: String,
    pub start_m: Vector3<f64>,
    pub orientation: UnitQuaternion<f64>,
    /// Speed of the TCP toward a goal, m/s (the robot's controller chooses it, not the goal).
    pub speed_m_s: f64,
    /// The probe's reading, metres.
    pub probe_m: f64,
}

/// One op as a client sent it.
#[derive(Clone, Debug)]
pub struct ReceivedOp {
    /// Which connection sent it: 0 for the first one accepted, and so on.
    pub connection: usize,
    pub json: Value,
}

/// A message received on the goal topic.
#[derive(Clone, Debug)]
pub struct ReceivedGoal {
    pub connection: usize,
    /// The `msg` as received.
    pub msg: Value,
    pub position_m: Vector3<f64>,
    pub frame_id: String,
    /// Whether the robot moves toward it (not the lost first goal of its connection, sent
    /// after advertising the topic with the right type, in the base frame).
    pub followed: bool,
}

struct Arm {
    position_m: Vector3<f64>,
    orientation: UnitQuaternion<f64>,
    target_m: Option<Vector3<f64>>,
    speed_m_s: f64,
    probe_m: f64,
    seq: u32,
}

/// What an open connection asked for.
#[derive(Default)]
struct Connection {
    subscribed: BTreeSet<String>,
    advertised: BTreeMap<String, String>,
    goals: usize,
}

struct Shared {
    setup: ArmSetup,
    arm: Mutex<Arm>,
    ops: Mutex<Vec<ReceivedOp>>,
    goals: Mutex<Vec<ReceivedGoal>>,
    open: Mutex<BTreeMap<usize, Connection>>,
    next_connection: AtomicUsize,
}

fn lock<T>(mutex: &Mutex<T>) -> MutexGuard<'_, T> {
    mutex
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

pub struct RosbridgeServer {
    addr: SocketAddr,
    shared: Arc<Shared>,
    listening: Mutex<Option<JoinHandle<()>>>,
    motion: JoinHandle<()>,
}

impl Drop for RosbridgeServer {
    fn drop(&mut self) {
        self.motion.abort();
        if let Some(listening) = lock(&self.listening).take() {
            listening.abort();
        }
    }
}

impl RosbridgeServer {
    /// Listens on 127.0.0.1 on a free port.
    pub async fn start(setup: ArmSetup) -> Self {
        let listener = bind("127.0.0.1:0".parse().unwrap()).expect("a free port");
        let addr = listener.local_addr().unwrap();
        let shared = Arc::new(Shared {
            arm: Mutex::new(Arm {
                position_m: setup.start_m,
                orientation: setup.orientation,
                target_m: None,
                speed_m_s: setup.speed_m_s,
                probe_m: setup.probe_m,
                seq: 0,
            }),
            setup,
            ops: Mutex::default(),
            goals: Mutex::default(),
            open: Mutex::default(),
            next_connection: AtomicUsize::new(0),
        });
        let motion = tokio::spawn(move_arm(shared.clone()));
        let listening = tokio::spawn(accept(listener, shared.clone()));
        Self {
            addr,
            shared,
            listening: Mutex::new(Some(listening)),
            motion,
        }
    }

    pub fn url(&self) -> String {
        format!("ws://{}", self.addr)
    }

    /// Where the simulated TCP is, metres.
    pub fn position_m(&self) -> Vector3<f64> {
        lock(&self.shared.arm).position_m
    }

    pub fn set_probe_m(&self, probe_m: f64) {
        lock(&self.shared.arm).probe_m = probe_m;
    }

    /// Puts the arm at `position_m`, as a goal would; NaN goes out as `null`, as a real
    /// rosbridge server sends it.
    pub fn set_position_m(&self, position_m: Vector3<f64>) {
        let mut arm = lock(&self.shared.arm);
        arm.position_m = position_m;
        arm.target_m = None;
    }

    /// Every op received so far, in order.
    pub fn ops(&self) -> Vec<ReceivedOp> {
        lock(&self.shared.ops).clone()
    }

    /// The ops named `op` (`subscribe`, `advertise`, …).
    pub fn ops_named(&self, op: &str) -> Vec<ReceivedOp> {
        self.ops()
            .into_iter()
            .filter(|o| o.json["op"] == op)
            .collect()
    }

    /// Every message received on the goal topic, in order.
    pub fn goals(&self) -> Vec<ReceivedGoal> {
        lock(&self.shared.goals).clone()
    }

    /// How many websocket connections are open now.
    pub fn open_connections(&self) -> usize {
        lock(&self.shared.open).len()
    }

    /// How many open connections are subscribed to `topic` now.
    pub fn subscribers(&self, topic: &str) -> usize {
        lock(&self.shared.open)
            .values()
            .filter(|c| c.subscribed.contains(topic))
            .count()
    }

    /// How many connections were accepted so far.
    pub fn connections_accepted(&self) -> usize {
        self.shared.next_connection.load(Ordering::SeqCst)
    }

    /// An outage: stops listening and drops every connection, as when rosbridge dies. The
    /// simulated robot itself stays where it is.
    pub async fn outage(&self) {
        let listening = lock(&self.listening).take();
        if let Some(listening) = listening {
            listening.abort();
            // The aborted task has dropped its listener and every connection task once it
            // has been joined; the connections' sockets go as those tasks unwind.
            let _ = listening.await;
        }
        let deadline = Instant::now() + Duration::from_secs(2);
        while self.open_connections() > 0 {
            assert!(Instant::now() < deadline, "connections still open");
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
    }

    /// Listens again, on the same port.
    pub async fn recover(&self) {
        let deadline = Instant::now() + Duration::from_secs(2);
        let listener = loop {
            match bind(self.addr) {
                Ok(listener) => break listener,
                Err(e) => {
                    assert!(
                        Instant::now() < deadline,
                        "cannot listen on {} again: {e}",
                        self.addr
                    );
                    tokio::time::sleep(Duration::from_millis(20)).await;
                }
            }
        };
        let listening = tokio::spawn(accept(listener, self.shared.clone()));
        let previous = lock(&self.listening).replace(listening);
        assert!(previous.is_none(), "recover() while already listening");
    }
}

/// Binds with SO_REUSEADDR, so the port can be taken again while closed connections linger.
fn bind(addr: SocketAddr) -> std::io::Result<TcpListener> {
    let socket = TcpSocket::new_v4()?;
    socket.set_reuseaddr(true)?;
    socket.bind(addr)?;
    socket.listen(64)
}

async fn accept(listener: TcpListener, shared: Arc<Shared>) {
    let mut connections = JoinSet::new();
    loop {
        tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok((stream, _)) => {
                    connections.spawn(serve(stream, shared.clone()));
                }
                Err(_) => tokio::time::sleep(Duration::from_millis(10)).await,
            },
            // Reaps finished connections; disabled while there are none.
            Some(_) = connections.join_next() => {}
        }
    }
}

/// Removes a connection from the open ones however its task ends (closed, failed, aborted).
struct Registered {
    shared: Arc<Shared>,
    id: usize,
}

impl Drop for Registered {
    fn drop(&mut self) {
        lock(&self.shared.open).remove(&self.id);
    }
}

async fn serve(stream: TcpStream, shared: Arc<Shared>) {
    let Ok(mut ws) = tokio_tungstenite::accept_async(stream).await else {
        return;
    };
    let id = shared.next_connection.fetch_add(1, Ordering::SeqCst);
    lock(&shared.open).insert(id, Connection::default());
    let _registered = Registered {
        shared: shared.clone(),
        id,
    };
    let mut ticker = tokio::time::interval(STREAM_PERIOD);
    ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        let outgoing = tokio::select! {
            incoming = ws.next() => match incoming {
                Some(Ok(Message::Text(text))) => shared.handle(id, &text),
                Some(Ok(Message::Close(_))) | Some(Err(_)) | None => return,
                Some(Ok(_)) => Vec::new(),
            },
            _ = ticker.tick() => shared.streams(id),
        };
        for message in outgoing {
            if ws.send(Message::Text(message.to_string())).await.is_err() {
                return;
            }
        }
    }
}

/// Moves the TCP toward its goal at the configured speed, along a straight line.
async fn move_arm(shared: Arc<Shared>) {
    let mut ticker = tokio::time::interval(MOTION_PERIOD);
    loop {
        ticker.tick().await;
        let mut arm = lock(&shared.arm);
        let Some(target) = arm.target_m else {
            continue;
        };
        let step = arm.speed_m_s * MOTION_PERIOD.as_secs_f64();
        let to_go = target - arm.position_m;
        if to_go.norm() <= step {
            arm.position_m = target;
            arm.target_m = None;
        } else {
            arm.position_m += to_go.normalize() * step;
        }
    }
}

fn stamp() -> Value {
    let since = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .unwrap();
    json!({"secs": since.as_secs(), "nsecs": since.subsec_nanos()})
}

impl Shared {
    /// Handles one op from connection `id`; returns what to answer.
    fn handle(&self, id: usize, text: &str) -> Vec<Value> {
        let Ok(op) = serde_json::from_str::<Value>(text) else {
            return vec![status("error", format!("not JSON: {text}"))];
        };
        lock(&self.ops).push(ReceivedOp {
            connection: id,
            json: op.clone(),
        });
        let topic = op["topic"].as_str().unwrap_or_default().to_string();
        let setup = &self.setup;
        let mut open = lock(&self.open);
        let Some(connection) = open.get_mut(&id) else {
            return Vec::new();
        };
        match op["op"].as_str().unwrap_or_default() {
            "subscribe" => {
                let expected = if topic == setup.pose_topic {
                    Some(POSE_TYPE)
                } else if topic == setup.probe_topic {
                    Some(FLOAT64_TYPE)
                } else {
                    None
                };
                let asked = op["type"].as_str();
                match (expected, asked) {
                    // Like rosbridge: a subscription with another type than the topic's fails.
                    (Some(expected), Some(asked)) if asked != expected => {
                        return vec![status(
                            "error",
                            format!("{topic} is {expected}, not {asked}"),
                        )];
                    }
                    _ => {
                        connection.subscribed.insert(topic);
                    }
                }
            }
            "unsubscribe" => {
                connection.subscribed.remove(&topic);
            }
            "advertise" => {
                let kind = op["type"].as_str().unwrap_or_default().to_string();
                connection.advertised.insert(topic, kind);
            }
            "unadvertise" => {
                connection.advertised.remove(&topic);
            }
            "publish" if topic == setup.goal_topic => {
                let advertised = connection.advertised.get(&topic).map(String::as_str);
                let followable = advertised == Some(POSE_TYPE) && connection.goals > 0;
                connection.goals += 1;
                drop(open);
                self.goal(id, &op["msg"], followable);
            }
            _ => {}
        }
        Vec::new()
    }

    /// A goal: followed when `followable` and it is a finite position in the base frame.
    fn goal(&self, id: usize, msg: &Value, followable: bool) {
        let p = &msg["pose"]["position"];
        let position_m = Vector3::new(
            p["x"].as_f64().unwrap_or(f64::NAN),
            p["y"].as_f64().unwrap_or(f64::NAN),
            p["z"].as_f64().unwrap_or(f64::NAN),
        );
        let frame_id = msg["header"]["frame_id"]
            .as_str()
            .unwrap_or_default()
            .to_string();
        let followed = followable
            && frame_id == self.setup.base_frame
            && position_m.iter().all(|v| v.is_finite());
        if followed {
            lock(&self.arm).target_m = Some(position_m);
        }
        lock(&self.goals).push(ReceivedGoal {
            connection: id,
            msg: msg.clone(),
            position_m,
            frame_id,
            followed,
        });
    }

    /// One message for each topic connection `id` is subscribed to.
    fn streams(&self, id: usize) -> Vec<Value> {
        let subscribed = match lock(&self.open).get(&id) {
            Some(connection) => connection.subscribed.clone(),
            None => return Vec::new(),
        };
        let setup = &self.setup;
        let mut arm = lock(&self.arm);
        let mut out = Vec::new();
        if subscribed.contains(&setup.pose_topic) {
            arm.seq = arm.seq.wrapping_add(1);
            let (p, q) = (arm.position_m, arm.orientation);
            out.push(json!({
                "op": "publish",
                "topic": setup.pose_topic,
                "msg": {
                    "header": {"seq": arm.seq, "stamp": stamp(), "frame_id": setup.base_frame},
                    "pose": {
                        "position": {"x": p.x, "y": p.y, "z": p.z},
                        "orientation": {"x": q.i, "y": q.j, "z": q.k, "w": q.w},
                    },
                },
            }));
        }
        if subscribed.contains(&setup.probe_topic) {
            out.push(json!({
                "op": "publish",
                "topic": setup.probe_topic,
                "msg": {"data": arm.probe_m},
            }));
        }
        out
    }
}

fn status(level: &str, msg: String) -> Value {
    json!({"op": "status", "level": level, "msg": msg})
}

/// The orientation a goal asks for.
pub fn goal_orientation(goal: &ReceivedGoal) -> Option<UnitQuaternion<f64>> {
    let q = &goal.msg["pose"]["orientation"];
    let w = q["w"].as_f64()?;
    let (x, y, z) = (q["x"].as_f64()?, q["y"].as_f64()?, q["z"].as_f64()?);
    Some(UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)))
}
