//! A tiny in-test robot: a known true frame, guide-to-marker, and a switch for "moving".

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::SystemTime;

use async_trait::async_trait;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use tokio::sync::watch;
use uframe::robot::{
    BurstSpec, Capabilities, Capture, ConnectionState, MotionSign, RobotBackend, RobotError,
    RobotState, SimControls, SimTruth, TcpReading,
};

pub struct FakeRobot {
    rotation: Matrix3<f64>,
    translation: Vector3<f64>,
    position: Mutex<Vector3<f64>>,
    moving: AtomicBool,
    guides: AtomicU64,
    state: watch::Sender<RobotState>,
}

impl FakeRobot {
    pub fn new() -> Self {
        let rotation = *Rotation3::from_euler_angles(0.002, -0.003, 0.5).matrix();
        let (state, _) = watch::channel(RobotState {
            connection: ConnectionState::Connected,
            tcp: None,
            moving: false,
        });
        Self {
            rotation,
            translation: Vector3::new(420.0, -180.0, 95.0),
            position: Mutex::new(Vector3::new(300.0, 0.0, 300.0)),
            moving: AtomicBool::new(false),
            guides: AtomicU64::new(0),
            state,
        }
    }

    /// How many receivers the robot's one state channel has: the live streams watching it.
    pub fn watchers(&self) -> usize {
        self.state.receiver_count()
    }

    pub fn set_moving(&self, moving: bool) {
        self.moving.store(moving, Ordering::SeqCst);
        self.publish();
    }

    fn reading(&self) -> TcpReading {
        TcpReading {
            position_mm: *self.position.lock().unwrap(),
            orientation: UnitQuaternion::identity(),
            at: SystemTime::now(),
        }
    }

    fn publish(&self) {
        self.state.send_replace(RobotState {
            connection: ConnectionState::Connected,
            tcp: Some(self.reading()),
            moving: self.moving.load(Ordering::SeqCst),
        });
    }
}

#[async_trait]
impl RobotBackend for FakeRobot {
    fn name(&self) -> &str {
        "sim-1"
    }
    fn capabilities(&self) -> Capabilities {
        Capabilities {
            can_move: true,
            has_probe: false,
            external_3d: false,
            simulated: true,
            landmarks: false,
        }
    }
    fn watch(&self) -> watch::Receiver<RobotState> {
        self.state.subscribe()
    }
    async fn tcp(&self) -> Result<TcpReading, RobotError> {
        Ok(self.reading())
    }
    async fn is_still(&self) -> Result<bool, RobotError> {
        Ok(!self.moving.load(Ordering::SeqCst))
    }
    async fn capture(&self, burst: BurstSpec) -> Result<Capture, RobotError> {
        if self.moving.load(Ordering::SeqCst) {
            return Err(RobotError::Moving {
                robot: "sim-1".into(),
                why: MotionSign::Spread {
                    spread_mm: 3.0,
                    limit_mm: burst.max_spread_mm,
                },
            });
        }
        let reading = self.reading();
        Ok(Capture {
            position_mm: reading.position_mm,
            spread_mm: 0.01,
            readings: vec![reading],
        })
    }
    async fn move_linear(&self, target_mm: Vector3<f64>, _speed: f64) -> Result<(), RobotError> {
        *self.position.lock().unwrap() = target_mm;
        self.publish();
        Ok(())
    }
    async fn jog(&self, delta_mm: Vector3<f64>) -> Result<(), RobotError> {
        *self.position.lock().unwrap() += delta_mm;
        self.publish();
        Ok(())
    }
    async fn read_probe(&self) -> Result<f64, RobotError> {
        Err(RobotError::Unsupported {
            robot: "sim-1".into(),
            action: "read a probe".into(),
            why: "no probe".into(),
        })
    }
    fn sim(&self) -> Option<&dyn SimControls> {
        Some(self)
    }
}

#[async_trait]
impl SimControls for FakeRobot {
    async fn guide_to_marker(&self, marker_user_mm: Vector3<f64>) -> Result<(), RobotError> {
        // A small, deterministic centering error of a few hundredths of a millimetre.
        let n = self.guides.fetch_add(1, Ordering::SeqCst) as f64;
        let error = Vector3::new((n * 1.7).sin(), (n * 2.3).cos(), (n * 0.9).sin()) * 0.03;
        *self.position.lock().unwrap() = self.rotation * marker_user_mm + self.translation + error;
        self.publish();
        Ok(())
    }
    fn truth(&self) -> SimTruth {
        SimTruth {
            rotation: self.rotation,
            translation_mm: self.translation,
        }
    }
    /// The fake robot has no table: nothing to put back.
    fn place_marker(&self, _marker_user_mm: Vector3<f64>) {}
    /// The fake robot's frame is fixed; bumps are the simulator's.
    fn bump(&self, _bump: &uframe::robot::SimBump) {}
    /// The fake robot has no camera, so no landmarks either.
    fn place_landmark(&self, _landmark: &uframe::calib::landmark::PlacedLandmark) {}
    async fn guide_camera_above(&self, _landmark_user_mm: Vector3<f64>) -> Result<(), RobotError> {
        Err(RobotError::Unsupported {
            robot: "sim-1".into(),
            action: "guide a camera".into(),
            why: "the fake robot has no camera".into(),
        })
    }
}
