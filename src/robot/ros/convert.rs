//! The unit boundary: ROS speaks metres (REP 103), uframe millimetres. Every ROS message the
//! backend reads or writes passes through here and nowhere else.

use std::time::SystemTime;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use super::msgs::{geometry_msgs, std_msgs};
use crate::calib::landmark::DetectedLandmark;

const MM_PER_M: f64 = 1000.0;

/// Why a pose message cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum PoseError {
    #[error("the pose has a non-finite position ({position_m:?} m)")]
    NonFinite { position_m: Vector3<f64> },
    #[error("the pose's orientation is not a unit quaternion (norm {norm:.4})")]
    NotUnit { norm: f64 },
    #[error(
        "the pose is in frame {frame_id:?}, not the robot's base frame {base_frame:?}; set the \
         detector's reference frame to {base_frame}"
    )]
    NotInBase {
        frame_id: String,
        base_frame: String,
    },
}

/// A pose message as uframe uses it: the TCP position in mm and its orientation, or why the
/// message cannot be used.
pub fn pose_from_msg(
    msg: &geometry_msgs::PoseStamped,
) -> Result<(Vector3<f64>, UnitQuaternion<f64>), PoseError> {
    let p = &msg.pose.position;
    let position_m = Vector3::new(p.x, p.y, p.z);
    if !position_m.iter().all(|v| v.is_finite()) {
        return Err(PoseError::NonFinite { position_m });
    }
    let q = &msg.pose.orientation;
    let quaternion = Quaternion::new(q.w, q.x, q.y, q.z);
    let norm = quaternion.norm();
    // A zero quaternion (a publisher that leaves the orientation unset) or garbage is refused
    // rather than silently turned into some rotation.
    if !(norm.is_finite() && (norm - 1.0).abs() < 1e-3) {
        return Err(PoseError::NotUnit { norm });
    }
    Ok((
        position_m * MM_PER_M,
        UnitQuaternion::from_quaternion(quaternion),
    ))
}

/// A motion goal for the TCP at `target_mm` (robot base frame) with `orientation`.
pub fn goal_msg(
    target_mm: &Vector3<f64>,
    orientation: &UnitQuaternion<f64>,
    frame_id: &str,
    seq: u32,
) -> geometry_msgs::PoseStamped {
    let position_m = target_mm / MM_PER_M;
    let q = orientation.quaternion();
    geometry_msgs::PoseStamped {
        header: std_msgs::Header {
            seq,
            stamp: SystemTime::now().try_into().unwrap_or_default(),
            frame_id: frame_id.to_string(),
        },
        pose: geometry_msgs::Pose {
            position: geometry_msgs::Point {
                x: position_m.x,
                y: position_m.y,
                z: position_m.z,
            },
            orientation: geometry_msgs::Quaternion {
                x: q.i,
                y: q.j,
                z: q.k,
                w: q.w,
            },
        },
    }
}

/// A detected landmark from its pose message: centre in mm, axes as a rotation matrix. The
/// pose must be in the robot's base frame: detector nodes publish in the camera's frame unless
/// told otherwise, and such a pose taken as the base frame's would be silently wrong.
pub fn landmark_from_msg(
    msg: &geometry_msgs::PoseStamped,
    base_frame: &str,
) -> Result<DetectedLandmark, PoseError> {
    if msg.header.frame_id != base_frame {
        return Err(PoseError::NotInBase {
            frame_id: msg.header.frame_id.clone(),
            base_frame: base_frame.to_string(),
        });
    }
    let (position_mm, orientation) = pose_from_msg(msg)?;
    Ok(DetectedLandmark {
        id: None,
        position_mm,
        rotation: *orientation.to_rotation_matrix().matrix(),
    })
}

/// A probe reading in mm, from metres.
pub fn probe_from_msg(msg: &std_msgs::Float64) -> f64 {
    msg.data * MM_PER_M
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metres_become_millimetres_and_back() {
        let orientation = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
        let target = Vector3::new(412.5, -80.25, 33.0);
        let msg = goal_msg(&target, &orientation, "base", 7);
        assert!((msg.pose.position.x - 0.4125).abs() < 1e-12);
        assert_eq!(msg.header.frame_id, "base");
        let (back, q) = pose_from_msg(&msg).unwrap();
        assert!((back - target).norm() < 1e-9);
        assert!(q.angle_to(&orientation) < 1e-12);
        assert_eq!(probe_from_msg(&std_msgs::Float64 { data: 0.0012 }), 1.2);
    }

    #[test]
    fn unusable_poses_are_refused_with_the_reason() {
        let mut msg = goal_msg(&Vector3::zeros(), &UnitQuaternion::identity(), "base", 0);
        msg.pose.orientation = geometry_msgs::Quaternion::default();
        assert!(
            pose_from_msg(&msg)
                .unwrap_err()
                .to_string()
                .contains("unit quaternion")
        );
        let mut msg = goal_msg(&Vector3::zeros(), &UnitQuaternion::identity(), "base", 0);
        msg.pose.position.y = f64::NAN;
        assert!(
            pose_from_msg(&msg)
                .unwrap_err()
                .to_string()
                .contains("non-finite")
        );
    }
}
