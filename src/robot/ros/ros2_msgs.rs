//! The ROS 2 layout of the messages the backend uses, for native ROS 2 (DDS carries CDR,
//! field by field in order, so the layout is all that counts). ROS 2 changed only the header:
//! no `seq`, and `builtin_interfaces/Time` of `{int32 sec, uint32 nanosec}`. `std_msgs/Float64`
//! and `geometry_msgs/Pose` are as in ROS 1, so the generated types serve for them.
//!
//! Written from the ROS 2 definitions (`std_msgs/msg/Header`, `builtin_interfaces/msg/Time`,
//! `geometry_msgs/msg/PoseStamped`), with the conversions from and to the ROS 1 types the rest
//! of the backend speaks.

use serde::{Deserialize, Serialize};

use super::msgs::{geometry_msgs, std_msgs};

/// `builtin_interfaces/msg/Time`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

/// `std_msgs/msg/Header`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

/// `geometry_msgs/msg/PoseStamped`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    pub header: Header,
    pub pose: geometry_msgs::Pose,
}

impl From<PoseStamped> for geometry_msgs::PoseStamped {
    /// ROS 2 has no sequence number: 0.
    fn from(msg: PoseStamped) -> Self {
        Self {
            header: std_msgs::Header {
                seq: 0,
                stamp: roslibrust::codegen::integral_types::Time {
                    secs: msg.header.stamp.sec,
                    nsecs: i32::try_from(msg.header.stamp.nanosec).unwrap_or(i32::MAX),
                },
                frame_id: msg.header.frame_id,
            },
            pose: msg.pose,
        }
    }
}

impl From<&geometry_msgs::PoseStamped> for PoseStamped {
    fn from(msg: &geometry_msgs::PoseStamped) -> Self {
        Self {
            header: Header {
                stamp: Time {
                    sec: msg.header.stamp.secs,
                    nanosec: u32::try_from(msg.header.stamp.nsecs).unwrap_or(0),
                },
                frame_id: msg.header.frame_id.clone(),
            },
            pose: msg.pose.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pose_goes_to_ros2_and_back_without_its_seq() {
        let ros1 = geometry_msgs::PoseStamped {
            header: std_msgs::Header {
                seq: 9,
                stamp: roslibrust::codegen::integral_types::Time {
                    secs: 1_800_000_000,
                    nsecs: 250_000_000,
                },
                frame_id: "base".into(),
            },
            pose: geometry_msgs::Pose {
                position: geometry_msgs::Point {
                    x: 0.5,
                    y: f64::NAN,
                    z: -0.25,
                },
                orientation: geometry_msgs::Quaternion {
                    x: 1.0,
                    y: 0.0,
                    z: 0.0,
                    w: 0.0,
                },
            },
        };
        let ros2 = PoseStamped::from(&ros1);
        assert_eq!(ros2.header.stamp.nanosec, 250_000_000);
        let back = geometry_msgs::PoseStamped::from(ros2);
        assert_eq!(back.header.seq, 0);
        assert_eq!(back.header.stamp, ros1.header.stamp);
        assert_eq!(back.header.frame_id, "base");
        // NaN stays NaN: CDR carries it, unlike rosbridge's JSON.
        assert!(back.pose.position.y.is_nan());
        assert_eq!(back.pose.position.z, -0.25);
    }
}
