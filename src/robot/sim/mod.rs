//! The built-in simulator, uframe's default backend: a virtual cobot over a bowed work table
//! with markers and a single-axis proximity probe. It is deterministic for a seed (the same
//! seed and the same sequence of commands give the same readings), so every part of uframe can
//! be demonstrated and tested without a robot, and `uframe simulate` can rerun the study.
//!
//! Two positions are tracked: the *reported* one (what the controller believes and sends) and
//! the *physical* one (where the tip truly is, which the probe and the markers see). Backlash,
//! kinematic errors and hand-guiding errors are the differences between them.

mod bump;
mod camera;
mod config;
mod noise;
mod world;

use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, SystemTime};

use async_trait::async_trait;
use nalgebra::{UnitQuaternion, Vector2, Vector3};
use tokio::sync::watch;
use tokio::time::Instant;

pub use bump::{MAX_BUMP_DEG, MAX_BUMP_MM, SimBump};
pub use config::SimConfig;

use super::{
    BurstSpec, Capabilities, Capture, ConnectionState, RobotBackend, RobotError, RobotState,
    SimControls, SimTruth, TcpReading, saturating_duration,
};
use crate::calib::landmark::{DetectedLandmark, PlacedLandmark};
use noise::Noise;
use world::World;

/// Longest jog step, mm: a jog is for fine alignment, not for travelling.
const MAX_JOG_MM: f64 = 50.0;

/// A linear motion in progress, of both the reported and the physical tip.
#[derive(Clone, Debug)]
struct Motion {
    from_reported: Vector3<f64>,
    from_physical: Vector3<f64>,
    start: Instant,
    duration: Duration,
}

struct Inner {
    world: World,
    noise: Noise,
    /// Where the controller reports the tip once the current motion (if any) has ended.
    reported: Vector3<f64>,
    /// Where the tip physically is once the current motion (if any) has ended.
    physical: Vector3<f64>,
    motion: Option<Motion>,
    /// `None` while connected; otherwise why not.
    disconnected: Option<String>,
}

impl Inner {
    /// Ends a motion whose time is up, even if the future that drove it was dropped.
    fn settle(&mut self, now: Instant) {
        if self
            .motion
            .as_ref()
            .is_some_and(|m| now >= m.start + m.duration)
        {
            self.motion = None;
        }
    }

    /// Fraction of the current motion done at `now` (1.0 when still).
    fn progress(&self, now: Instant) -> Option<(f64, &Motion)> {
        self.motion.as_ref().map(|m| {
            let f = now.saturating_duration_since(m.start).as_secs_f64()
                / m.duration.as_secs_f64().max(f64::MIN_POSITIVE);
            (f.clamp(0.0, 1.0), m)
        })
    }

    fn live_reported(&self, now: Instant) -> Vector3<f64> {
        match self.progress(now) {
            Some((f, m)) => m.from_reported.lerp(&self.reported, f),
            None => self.reported,
        }
    }

    fn live_physical(&self, now: Instant) -> Vector3<f64> {
        match self.progress(now) {
            Some((f, m)) => m.from_physical.lerp(&self.physical, f),
            None => self.physical,
        }
    }
}

/// The simulated cobot. Cheap to share: keep it in an `Arc` and hand out `Arc<dyn RobotBackend>`.
pub struct SimRobot {
    config: SimConfig,
    shared: Arc<Shared>,
}

/// The part that a motion's state ticker shares with the robot.
struct Shared {
    inner: Mutex<Inner>,
    state: watch::Sender<RobotState>,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, Inner> {
        // A panic while holding the lock leaves plain numbers behind, which are still usable.
        self.inner
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    fn publish(&self) {
        let now = Instant::now();
        let state = {
            let mut inner = self.lock();
            inner.settle(now);
            RobotState {
                connection: match &inner.disconnected {
                    None => ConnectionState::Connected,
                    Some(reason) => ConnectionState::Lost {
                        reason: reason.clone(),
                    },
                },
                tcp: Some(reading(inner.live_reported(now))),
                moving: inner.motion.is_some(),
            }
        };
        self.state.send_if_modified(|old| {
            let changed = *old != state;
            *old = state;
            changed
        });
    }
}

/// The tool points straight down: its z axis is the robot's −z (a half turn about x).
fn tool_down() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
}

impl SimRobot {
    /// Builds the simulator with the tip parked 100 mm above the user origin.
    pub fn new(config: SimConfig) -> Result<Self, RobotError> {
        config.validate().map_err(|e| RobotError::Invalid {
            robot: config.name.clone(),
            message: e.to_string(),
        })?;
        let world = World::new(&config);
        let physical = world.user_to_robot(&Vector3::new(0.0, 0.0, 100.0));
        let reported = world.reported(&physical);
        let inner = Inner {
            world,
            noise: Noise::new(config.seed),
            reported,
            physical,
            motion: None,
            disconnected: None,
        };
        let (state, _) = watch::channel(RobotState {
            connection: ConnectionState::Connected,
            tcp: Some(reading(reported)),
            moving: false,
        });
        Ok(Self {
            config,
            shared: Arc::new(Shared {
                inner: Mutex::new(inner),
                state,
            }),
        })
    }

    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// Simulates losing (`false`) or regaining (`true`) the connection to the controller, so
    /// the rest of uframe can be tested against "robot sim-1 is not connected".
    pub fn set_connected(&self, connected: bool) {
        self.lock().disconnected = (!connected).then(|| "simulated disconnect".to_string());
        self.publish();
    }

    /// **Sim truth.** Where the tip physically goes, without scatter, when commanded to
    /// `commanded_mm` (robot frame): the arm's absolute-accuracy error applied.
    pub fn truth_reached(&self, commanded_mm: &Vector3<f64>) -> Vector3<f64> {
        self.lock().world.reached(commanded_mm)
    }

    /// **Sim truth.** The robot-frame point on the real (bowed) marker-top surface above user
    /// coordinates `user_xy_mm` plus `height_mm` (user z): where an operator wants the tip
    /// when they command that user point.
    pub fn truth_surface_point(&self, user_xy_mm: &Vector2<f64>, height_mm: f64) -> Vector3<f64> {
        let inner = self.lock();
        let world = &inner.world;
        let z = world.table_bow(user_xy_mm) + height_mm;
        world.user_to_robot(&Vector3::new(user_xy_mm.x, user_xy_mm.y, z))
    }

    /// **Sim truth.** The arm's per-axis repeatability σ at robot position `robot_mm`, mm.
    pub fn truth_repeatability_sigma(&self, robot_mm: &Vector3<f64>) -> f64 {
        self.lock().world.repeatability_sigma(robot_mm)
    }

    /// **Sim truth.** The robot-frame point `standoff_mm` above the top of the marker at user
    /// coordinates `marker_user_mm` (placing the marker there if it is new).
    pub fn truth_above_marker(
        &self,
        marker_user_mm: &Vector3<f64>,
        standoff_mm: f64,
    ) -> Vector3<f64> {
        let mut inner = self.lock();
        let top = inner.world.marker_top(&marker_user_mm.xy()) + marker_user_mm.z;
        inner.world.user_to_robot(&Vector3::new(
            marker_user_mm.x,
            marker_user_mm.y,
            top + standoff_mm,
        ))
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        self.shared.lock()
    }

    fn publish(&self) {
        self.shared.publish();
    }

    fn check_connected(&self, inner: &Inner) -> Result<(), RobotError> {
        match &inner.disconnected {
            None => Ok(()),
            Some(reason) => Err(RobotError::NotConnected {
                robot: self.config.name.clone(),
                reason: reason.clone(),
            }),
        }
    }

    fn scaled(&self, seconds: f64) -> Duration {
        saturating_duration(seconds * self.config.time_scale)
    }

    /// Starts a motion of both tips to their new end points; refuses when one is in progress.
    fn start_motion(
        &self,
        inner: &mut Inner,
        reported: Vector3<f64>,
        physical: Vector3<f64>,
        seconds: f64,
    ) -> Result<Duration, RobotError> {
        let now = Instant::now();
        inner.settle(now);
        if inner.motion.is_some() {
            return Err(RobotError::Invalid {
                robot: self.config.name.clone(),
                message: "a motion is in progress; wait until the robot stands still".into(),
            });
        }
        let duration = self.scaled(seconds);
        if !duration.is_zero() {
            inner.motion = Some(Motion {
                from_reported: inner.reported,
                from_physical: inner.physical,
                start: now,
                duration,
            });
        }
        inner.reported = reported;
        inner.physical = physical;
        Ok(duration)
    }

    /// Lets a started motion run, publishing the live position at the configured rate.
    async fn run_motion(&self, duration: Duration) {
        self.publish();
        if duration.is_zero() {
            return;
        }
        let end = Instant::now() + duration;
        let interval = saturating_duration(self.config.state_interval_s);
        let shared = Arc::clone(&self.shared);
        // The ticker is a task of its own: when the caller stops waiting (a cancelled request)
        // the arm still completes its motion, and watchers still see it move and stop.
        let ticker = tokio::spawn(async move {
            loop {
                let now = Instant::now();
                if now >= end {
                    break;
                }
                tokio::time::sleep_until(end.min(now + interval)).await;
                shared.publish();
            }
        });
        // It fails only when the runtime shuts down, and then nobody is left to tell.
        let _ = ticker.await;
    }

    /// Stands in for the operator guiding the arm by hand to the user point `to` chooses
    /// (with its own placing error): backlash shows up between the physical tip and the report.
    async fn hand_guide(
        &self,
        to: impl FnOnce(&mut Inner) -> Vector3<f64>,
    ) -> Result<(), RobotError> {
        let duration = {
            let mut inner = self.lock();
            self.check_connected(&inner)?;
            let inner = &mut *inner;
            let user = to(inner);
            let physical = inner.world.user_to_robot(&user);
            let sigma = inner.world.repeatability_sigma(&physical);
            let reported =
                inner.world.reported(&physical) + inner.noise.normal3(&Vector3::repeat(sigma));
            self.start_motion(inner, reported, physical, self.config.guide_time_s)?
        };
        self.run_motion(duration).await;
        Ok(())
    }

    /// The state, connected, with any motion whose time is up ended, and the time it is for.
    fn settled(&self) -> Result<(MutexGuard<'_, Inner>, Instant), RobotError> {
        let mut inner = self.lock();
        self.check_connected(&inner)?;
        let now = Instant::now();
        inner.settle(now);
        Ok((inner, now))
    }

    /// A refusal for a device the simulated robot is configured without.
    fn not_fitted(&self, action: &str, why: &str) -> RobotError {
        RobotError::Unsupported {
            robot: self.config.name.clone(),
            action: action.into(),
            why: why.into(),
        }
    }

    fn invalid(&self, message: String) -> RobotError {
        RobotError::Invalid {
            robot: self.config.name.clone(),
            message,
        }
    }
}

fn reading(position_mm: Vector3<f64>) -> TcpReading {
    TcpReading {
        position_mm,
        orientation: tool_down(),
        at: SystemTime::now(),
    }
}

#[async_trait]
impl RobotBackend for SimRobot {
    fn name(&self) -> &str {
        &self.config.name
    }

    fn capabilities(&self) -> Capabilities {
        Capabilities {
            can_move: true,
            has_probe: self.config.has_probe,
            external_3d: self.config.external_3d,
            simulated: true,
            landmarks: self.config.has_camera,
        }
    }

    fn watch(&self) -> watch::Receiver<RobotState> {
        self.shared.state.subscribe()
    }

    async fn tcp(&self) -> Result<TcpReading, RobotError> {
        let mut inner = self.lock();
        self.check_connected(&inner)?;
        let now = Instant::now();
        inner.settle(now);
        Ok(reading(inner.live_reported(now)))
    }

    async fn is_still(&self) -> Result<bool, RobotError> {
        let mut inner = self.lock();
        self.check_connected(&inner)?;
        inner.settle(Instant::now());
        Ok(inner.motion.is_none())
    }

    async fn capture(&self, burst: BurstSpec) -> Result<Capture, RobotError> {
        if burst.samples == 0 {
            return Err(self.invalid("a capture needs at least one reading".into()));
        }
        let gap = self.scaled(burst.duration.as_secs_f64() / burst.samples as f64);
        let mut readings = Vec::with_capacity(burst.samples);
        let mut saw_motion = false;
        for i in 0..burst.samples {
            if i > 0 && !gap.is_zero() {
                tokio::time::sleep(gap).await;
            }
            let mut inner = self.lock();
            self.check_connected(&inner)?;
            let now = Instant::now();
            inner.settle(now);
            saw_motion |= inner.motion.is_some();
            let sigma = Vector3::repeat(self.config.reading_noise_mm);
            let position = inner.live_reported(now) + inner.noise.normal3(&sigma);
            readings.push(reading(position));
        }
        Capture::from_burst(&self.config.name, readings, saw_motion, &burst)
    }

    async fn move_linear(
        &self,
        target_mm: Vector3<f64>,
        speed_mm_s: f64,
    ) -> Result<(), RobotError> {
        if !target_mm.iter().all(|v| v.is_finite()) {
            return Err(self.invalid("the move target is not a finite position".into()));
        }
        if !(speed_mm_s.is_finite() && speed_mm_s > 0.0) {
            return Err(self.invalid(format!(
                "the move speed must be above 0 mm/s, got {speed_mm_s} mm/s"
            )));
        }
        let speed = speed_mm_s.min(self.config.max_speed_mm_s);
        let duration = {
            let mut inner = self.lock();
            self.check_connected(&inner)?;
            let inner = &mut *inner;
            let sigma = inner.world.repeatability_sigma(&target_mm);
            let physical =
                inner.world.reached(&target_mm) + inner.noise.normal3(&Vector3::repeat(sigma));
            let distance = (target_mm - inner.reported).norm();
            self.start_motion(inner, target_mm, physical, distance / speed)?
        };
        self.run_motion(duration).await;
        Ok(())
    }

    async fn jog(&self, delta_mm: Vector3<f64>) -> Result<(), RobotError> {
        let step = delta_mm.norm();
        if !(step.is_finite() && step <= MAX_JOG_MM) {
            return Err(self.invalid(format!(
                "a jog step is at most {MAX_JOG_MM:.0} mm, got {step:.1} mm; use a move instead"
            )));
        }
        let target = {
            let mut inner = self.lock();
            self.check_connected(&inner)?;
            inner.settle(Instant::now());
            inner.reported + delta_mm
        };
        self.move_linear(target, self.config.jog_speed_mm_s).await
    }

    async fn read_probe(&self) -> Result<f64, RobotError> {
        if !self.config.has_probe {
            return Err(self.not_fitted(
                "read the probe",
                "no proximity probe is fitted (sim config has_probe = false)",
            ));
        }
        let (mut inner, now) = self.settled()?;
        let tip = inner.live_physical(now);
        let d = inner.world.distance_down(&tip) + inner.noise.normal(self.config.probe_noise_mm);
        let (min_mm, max_mm) = (self.config.probe_min_mm, self.config.probe_max_mm);
        let reading = if d < min_mm {
            Some(format!("< {min_mm:.1} mm"))
        } else if d > max_mm {
            Some(format!("> {max_mm:.1} mm"))
        } else {
            None
        };
        match reading {
            Some(reading) => Err(RobotError::ProbeOutOfRange {
                reading,
                min_mm,
                max_mm,
            }),
            None => Ok(d),
        }
    }

    async fn read_external_3d(&self) -> Result<Vector3<f64>, RobotError> {
        if !self.config.external_3d {
            return Err(self.not_fitted(
                "measure the tip's 3-D position",
                "no external 3-D sensor is configured (sim config external_3d = false)",
            ));
        }
        let (mut inner, now) = self.settled()?;
        let sigma = Vector3::repeat(self.config.reading_noise_mm);
        Ok(inner.live_physical(now) + inner.noise.normal3(&sigma))
    }

    async fn detect_landmark(&self) -> Result<DetectedLandmark, RobotError> {
        if !self.config.has_camera {
            return Err(self.not_fitted(
                "detect a landmark",
                "no wrist camera is fitted (sim config has_camera = false)",
            ));
        }
        let (mut inner, _) = self.settled()?;
        if inner.motion.is_some() {
            return Err(self.invalid(
                "the camera is moving: wait until the robot stands still, then detect again".into(),
            ));
        }
        let inner = &mut *inner;
        let offset = inner.reported - inner.physical;
        camera::detect(
            &self.config,
            &inner.physical,
            &offset,
            inner.world.landmarks(),
            &mut inner.noise,
        )
        .map_err(|unseen| self.invalid(unseen.to_string()))
    }

    fn sim(&self) -> Option<&dyn SimControls> {
        Some(self)
    }
}

#[async_trait]
impl SimControls for SimRobot {
    async fn guide_to_marker(&self, marker_user_mm: Vector3<f64>) -> Result<(), RobotError> {
        if !marker_user_mm.iter().all(|v| v.is_finite()) {
            return Err(self.invalid("the marker position is not a finite position".into()));
        }
        self.hand_guide(|inner| {
            let top = inner.world.marker_top(&marker_user_mm.xy()) + marker_user_mm.z;
            let c = self.config.centering_sigma_mm;
            let error = inner
                .noise
                .normal3(&Vector3::new(c, c, self.config.contact_sigma_mm));
            Vector3::new(marker_user_mm.x, marker_user_mm.y, top) + error
        })
        .await
    }

    fn place_marker(&self, marker_user_mm: Vector3<f64>) {
        if marker_user_mm.iter().all(|v| v.is_finite()) {
            self.lock().world.marker_top(&marker_user_mm.xy());
        }
    }

    fn bump(&self, bump: &SimBump) {
        self.lock().world.bump(bump);
    }

    fn place_landmark(&self, landmark: &PlacedLandmark) {
        if landmark.user_mm.iter().all(|v| v.is_finite()) && landmark.yaw_deg.is_finite() {
            self.lock()
                .world
                .place_landmark(&landmark.id, landmark.user_mm, landmark.yaw_deg);
        }
    }

    async fn guide_camera_above(&self, landmark_user_mm: Vector3<f64>) -> Result<(), RobotError> {
        if !landmark_user_mm.iter().all(|v| v.is_finite()) {
            return Err(self.invalid("the landmark position is not a finite position".into()));
        }
        self.hand_guide(|inner| {
            // Guided by eye over a printed landmark: centred within a few millimetres.
            let error = inner.noise.normal3(&Vector3::new(2.0, 2.0, 2.0));
            landmark_user_mm + Vector3::new(0.0, 0.0, self.config.camera_standoff_mm) + error
        })
        .await
    }

    fn truth(&self) -> SimTruth {
        let (rotation, translation_mm) = self.lock().world.frame();
        SimTruth {
            rotation,
            translation_mm,
        }
    }
}
