//! A robot driven through ROS: natively on ROS 1 (TCPROS to a ROS master) or ROS 2 (DDS), or
//! over rosbridge's websocket to a ROS 1 or ROS 2 graph, chosen per robot in the config. The wizard, verification runs and the API use
//! it through [`RobotBackend`] exactly as they use the simulator.
//!
//! Topics: `pose_topic` (`geometry_msgs/PoseStamped`, the TCP in the robot base frame),
//! optional `goal_topic` (`geometry_msgs/PoseStamped`, a motion target), `probe_topic`
//! (`std_msgs/Float64`) and `landmark_topic` (`geometry_msgs/PoseStamped`, the landmark the
//! wrist camera sees, in the base frame). ROS is in metres (REP 103); `convert.rs` turns them into the mm
//! used everywhere else.

mod bridge;
pub mod config;
mod convert;
mod dds;
mod dialect;
mod link;
pub mod msgs;
mod ros2_msgs;
mod transport;

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use async_trait::async_trait;
use nalgebra::Vector3;
use tokio::sync::watch;

pub use config::{RosConfig, RosTransport, RosTuning, RosVersion};
use link::{Goal, PoseSample, Shared};
pub use transport::Transport;

use super::{
    BurstSpec, Capabilities, Capture, ConnectionState, RobotBackend, RobotError, RobotState,
    TcpReading,
};
use crate::calib::landmark::DetectedLandmark;

/// Speed of a jog step, mm/s. ROS goals carry no speed: the robot's controller sets it.
const JOG_SPEED_MM_S: f64 = 20.0;
/// How often a move checks the pose while waiting for arrival.
const MOVE_POLL: Duration = Duration::from_millis(50);

/// A ROS robot. Owns the connection task: dropping the robot ends it and the ROS node.
pub struct RosRobot {
    shared: Arc<Shared>,
    next_goal: AtomicU64,
    link: tokio::task::JoinHandle<()>,
}

impl Drop for RosRobot {
    fn drop(&mut self) {
        self.link.abort();
    }
}

impl RosRobot {
    /// Starts connecting in the background (needs a Tokio runtime); the robot shows as not
    /// connected, with the reason, until poses arrive.
    pub fn connect(config: RosConfig) -> Self {
        match transport::Configured::from_config(&config) {
            transport::Configured::Ros1(t) => Self::with_transport(config, t),
            transport::Configured::Ros2(t) => Self::with_transport(config, t),
            transport::Configured::Rosbridge(t) => Self::with_transport(config, t),
        }
    }

    /// A robot on any transport: tests use roslibrust's mock.
    pub fn with_transport<T: Transport>(config: RosConfig, transport: T) -> Self {
        let shared = Arc::new(Shared::new(config));
        let link = tokio::spawn(link::run(transport, shared.clone()));
        Self {
            shared,
            next_goal: AtomicU64::new(1),
            link,
        }
    }

    fn config(&self) -> &RosConfig {
        &self.shared.config
    }

    fn not_connected(&self, reason: String) -> RobotError {
        RobotError::NotConnected {
            robot: self.config().name.clone(),
            reason,
        }
    }

    /// Why there is no usable pose: the link's own reason when it is down.
    fn link_reason(&self) -> String {
        match &self.shared.state.borrow().connection {
            ConnectionState::Connected => format!("no pose yet on {}", self.config().pose_topic),
            ConnectionState::Lost { reason } | ConnectionState::Reconnecting { reason, .. } => {
                reason.clone()
            }
        }
    }

    /// The latest pose if it is recent enough to trust.
    fn fresh_pose(&self) -> Result<PoseSample, RobotError> {
        let latest = self.shared.pose.borrow().clone();
        match latest {
            None => Err(self.not_connected(self.link_reason())),
            Some(sample) => self.check_age(sample),
        }
    }

    fn check_age(&self, sample: PoseSample) -> Result<PoseSample, RobotError> {
        let age = sample.received.elapsed();
        let limit = self.config().tuning.max_pose_age();
        if age > limit
            && let Some(why) = self.shared.pose_refusal()
        {
            return Err(self.not_connected(format!(
                "the poses on {} are refused ({why}), the latest usable one is {:.2} s old",
                self.config().pose_topic,
                age.as_secs_f64(),
            )));
        }
        if age > limit {
            return Err(self.not_connected(format!(
                "the latest pose on {} is {:.2} s old (limit {:.2} s), so it is not captured",
                self.config().pose_topic,
                age.as_secs_f64(),
                limit.as_secs_f64()
            )));
        }
        Ok(sample)
    }

    /// Waits for a fresh pose newer than `after`.
    async fn next_pose(
        &self,
        poses: &mut watch::Receiver<Option<PoseSample>>,
        after: Option<Instant>,
    ) -> Result<PoseSample, RobotError> {
        loop {
            let latest = poses.borrow_and_update().clone();
            if let Some(sample) = latest.filter(|s| after.is_none_or(|t| s.received > t)) {
                return self.check_age(sample);
            }
            let wait = self.config().tuning.max_pose_age();
            if tokio::time::timeout(wait, poses.changed()).await.is_err() {
                return self.fresh_pose();
            }
        }
    }

    fn unsupported(&self, action: &str, why: String) -> RobotError {
        RobotError::Unsupported {
            robot: self.config().name.clone(),
            action: action.into(),
            why,
        }
    }

    fn invalid(&self, message: String) -> RobotError {
        RobotError::Invalid {
            robot: self.config().name.clone(),
            message,
        }
    }
}

/// Withdraws a goal when its move ends, however it ends (arrived, timed out, cancelled), so
/// the link stops sending it.
struct GoalGuard<'a> {
    goal: &'a watch::Sender<Option<Goal>>,
    id: u64,
}

impl GoalGuard<'_> {
    fn mark_taken(&self) {
        self.goal.send_modify(|goal| {
            if let Some(goal) = goal.as_mut().filter(|g| g.id == self.id) {
                goal.taken = true;
            }
        });
    }
}

impl Drop for GoalGuard<'_> {
    fn drop(&mut self) {
        self.goal.send_if_modified(|goal| {
            let ours = goal.as_ref().is_some_and(|g| g.id == self.id);
            if ours {
                *goal = None;
            }
            ours
        });
    }
}

#[async_trait]
impl RobotBackend for RosRobot {
    fn name(&self) -> &str {
        &self.config().name
    }

    fn capabilities(&self) -> Capabilities {
        Capabilities {
            can_move: self.config().goal_topic.is_some(),
            has_probe: self.config().probe_topic.is_some(),
            external_3d: false,
            simulated: false,
            landmarks: self.config().landmark_topic.is_some(),
        }
    }

    fn watch(&self) -> watch::Receiver<RobotState> {
        self.shared.state.subscribe()
    }

    async fn tcp(&self) -> Result<TcpReading, RobotError> {
        Ok(self.fresh_pose()?.reading)
    }

    async fn is_still(&self) -> Result<bool, RobotError> {
        Ok(!self.fresh_pose()?.moving)
    }

    async fn capture(&self, burst: BurstSpec) -> Result<Capture, RobotError> {
        if burst.samples == 0 {
            return Err(self.invalid("a capture needs at least one reading".into()));
        }
        let gap = burst.duration / burst.samples as u32;
        let mut poses = self.shared.pose.subscribe();
        let mut readings = Vec::with_capacity(burst.samples);
        let mut saw_motion = false;
        let mut last = None;
        for i in 0..burst.samples {
            if i > 0 && !gap.is_zero() {
                tokio::time::sleep(gap).await;
            }
            let sample = self.next_pose(&mut poses, last).await?;
            saw_motion |= sample.moving;
            last = Some(sample.received);
            readings.push(sample.reading);
        }
        Capture::from_burst(&self.config().name, readings, saw_motion, &burst)
    }

    async fn move_linear(
        &self,
        target_mm: Vector3<f64>,
        speed_mm_s: f64,
    ) -> Result<(), RobotError> {
        let Some(goal_topic) = &self.config().goal_topic else {
            return Err(self.unsupported(
                "move",
                "no goal_topic is configured, so uframe cannot command it; move it by hand".into(),
            ));
        };
        if !target_mm.iter().all(|v| v.is_finite()) {
            return Err(self.invalid("the move target is not a finite position".into()));
        }
        if !(speed_mm_s.is_finite() && speed_mm_s > 0.0) {
            return Err(self.invalid(format!(
                "the move speed must be above 0 mm/s, got {speed_mm_s} mm/s"
            )));
        }
        let tuning = &self.config().tuning;
        let start = self.fresh_pose()?;
        let id = self.next_goal.fetch_add(1, Ordering::Relaxed);
        self.shared.goal.send_replace(Some(Goal {
            id,
            target_mm,
            orientation: start.reading.orientation,
            taken: false,
        }));
        let guard = GoalGuard {
            goal: &self.shared.goal,
            id,
        };
        let deadline = Instant::now() + tuning.move_timeout();
        let mut taken = false;
        loop {
            if let Ok(now) = self.fresh_pose() {
                let position = now.reading.position_mm;
                let left = (position - target_mm).norm();
                if !taken
                    && (left <= tuning.arrive_tolerance_mm
                        || (position - start.reading.position_mm).norm()
                            > tuning.arrive_tolerance_mm)
                {
                    taken = true;
                    guard.mark_taken();
                }
                if left <= tuning.arrive_tolerance_mm && !now.moving {
                    return Ok(());
                }
            }
            if Instant::now() >= deadline {
                let what = if taken {
                    let left = self
                        .fresh_pose()
                        .map(|p| format!("{:.2} mm", (p.reading.position_mm - target_mm).norm()))
                        .unwrap_or_else(|e| format!("an unknown distance ({e})"));
                    format!(
                        "the move to ({:.1}, {:.1}, {:.1}) mm: still {left} away after {:.0} s",
                        target_mm.x, target_mm.y, target_mm.z, tuning.move_timeout_s
                    )
                } else {
                    format!(
                        "the motion goal on {goal_topic}: the pose did not move toward it within \
                         {:.0} s; check that the robot's driver follows that topic",
                        tuning.move_timeout_s
                    )
                };
                return Err(RobotError::Timeout {
                    robot: self.config().name.clone(),
                    what,
                });
            }
            tokio::time::sleep(MOVE_POLL).await;
        }
    }

    async fn jog(&self, delta_mm: Vector3<f64>) -> Result<(), RobotError> {
        if !delta_mm.iter().all(|v| v.is_finite()) {
            return Err(self.invalid("the jog step is not a finite vector".into()));
        }
        let here = self.fresh_pose()?.reading.position_mm;
        self.move_linear(here + delta_mm, JOG_SPEED_MM_S).await
    }

    async fn read_probe(&self) -> Result<f64, RobotError> {
        let Some(topic) = &self.config().probe_topic else {
            return Err(
                self.unsupported("read a probe", "no probe_topic is configured for it".into())
            );
        };
        let latest = self.shared.probe.borrow().clone();
        let Some(sample) = latest else {
            return Err(self.not_connected(format!("no probe reading yet on {topic}")));
        };
        let age = sample.received.elapsed();
        let tuning = &self.config().tuning;
        if age > tuning.max_pose_age() {
            return Err(self.not_connected(format!(
                "the latest probe reading on {topic} is {:.2} s old (limit {:.2} s)",
                age.as_secs_f64(),
                tuning.max_pose_age_s
            )));
        }
        let [min_mm, max_mm] = tuning.probe_range_mm;
        match sample.mm {
            Ok(mm) if mm.is_finite() && (min_mm..=max_mm).contains(&mm) => Ok(mm),
            Ok(mm) => Err(RobotError::ProbeOutOfRange {
                reading: format!("{mm:.3} mm"),
                min_mm,
                max_mm,
            }),
            Err(why) => Err(RobotError::ProbeOutOfRange {
                reading: format!("no number on {topic}: {why}"),
                min_mm,
                max_mm,
            }),
        }
    }

    /// The latest detection on `landmark_topic`, taken with the robot standing still: a
    /// detection older than `max_pose_age_s` means the camera does not see the landmark now
    /// (detector nodes publish only while a marker is in view).
    async fn detect_landmark(&self) -> Result<DetectedLandmark, RobotError> {
        let Some(topic) = &self.config().landmark_topic else {
            return Err(self.unsupported(
                "detect a landmark",
                "no landmark_topic is configured for it".into(),
            ));
        };
        if self.fresh_pose()?.moving {
            return Err(self.invalid(
                "the camera is moving: wait until the robot stands still, then detect again".into(),
            ));
        }
        let latest = self.shared.landmark.borrow().clone();
        let tuning = &self.config().tuning;
        match latest {
            Some(sample) if sample.received.elapsed() <= tuning.max_pose_age() => {
                sample.landmark.map_err(|why| {
                    self.invalid(format!("the detection on {topic} is unusable: {why}"))
                })
            }
            Some(sample) => Err(self.invalid(format!(
                "the camera has not seen a landmark for {:.1} s (latest on {topic}): move it \
                 above the landmark, about where it can see the whole grid",
                sample.received.elapsed().as_secs_f64()
            ))),
            None => Err(self.invalid(format!(
                "no landmark has been seen on {topic} yet: move the camera above the landmark, \
                 and check that the detector node publishes there"
            ))),
        }
    }
}

#[cfg(test)]
mod tests;
