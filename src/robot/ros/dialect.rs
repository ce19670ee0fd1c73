//! What rosbridge's JSON looks like on each ROS version. The backend's message types are the
//! ROS 1 ones generated from `ros/msg`; a ROS 2 rosbridge server differs from a ROS 1 one only
//! in the type names (`geometry_msgs/msg/PoseStamped`), the header (no `seq`) and the time
//! (`{sec, nanosec}` instead of `{secs, nsecs}`), so the messages are turned into and out of
//! that shape here, as JSON, instead of being written twice.
//!
//! A real rosbridge server also turns NaN and ±inf into JSON `null` (JSON has no such numbers):
//! [`incoming`] says where, so the reading is refused with its reason instead of vanishing.

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

/// The ROS version behind a rosbridge server.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
pub enum RosVersion {
    /// ROS 1 (Noetic and earlier): rosbridge_suite's ROS 1 branch.
    #[default]
    #[serde(rename = "1")]
    Ros1,
    /// ROS 2 (Humble, Jazzy, Kilted): rosbridge_suite's ROS 2 branch, rosbridge-server-rs.
    #[serde(rename = "2")]
    Ros2,
}

/// The type name rosbridge expects for the ROS 1 message type `ros1_name`
/// (`geometry_msgs/PoseStamped`).
pub fn type_name(ros1_name: &str, version: RosVersion) -> String {
    match (version, ros1_name.split_once('/')) {
        (RosVersion::Ros2, Some((package, message))) => format!("{package}/msg/{message}"),
        _ => ros1_name.to_owned(),
    }
}

/// A message as rosbridge published it, in the shape of the ROS 1 types; or why it cannot be
/// read: a field that is `null` where a number belongs.
pub fn incoming(mut msg: Value, version: RosVersion) -> Result<Value, String> {
    let mut nulls = Vec::new();
    find_nulls(&msg, String::new(), &mut nulls);
    if !nulls.is_empty() {
        return Err(format!(
            "{} {} null where a number belongs: the robot's driver published NaN or ±inf, which \
             rosbridge sends as null",
            nulls.join(", "),
            if nulls.len() == 1 { "is" } else { "are" }
        ));
    }
    if version == RosVersion::Ros2 {
        visit_objects(&mut msg, &mut |object| {
            // A std_msgs/Header: ROS 2 dropped its sequence number.
            if is_header(object) && !object.contains_key("seq") {
                object.insert("seq".into(), Value::from(0));
            }
        });
    }
    Ok(msg)
}

/// A message of the ROS 1 types (serialized to JSON) as rosbridge on `version` expects it.
pub fn outgoing(mut msg: Value, version: RosVersion) -> Value {
    if version == RosVersion::Ros2 {
        visit_objects(&mut msg, &mut |object| {
            if is_header(object) {
                object.remove("seq");
            }
            // A time: builtin_interfaces/Time's fields.
            if object.len() == 2 && object.contains_key("secs") && object.contains_key("nsecs") {
                for (ros1, ros2) in [("secs", "sec"), ("nsecs", "nanosec")] {
                    if let Some(value) = object.remove(ros1) {
                        object.insert(ros2.into(), value);
                    }
                }
            }
        });
    }
    msg
}

fn is_header(object: &Map<String, Value>) -> bool {
    object.contains_key("stamp") && object.contains_key("frame_id")
}

fn visit_objects(value: &mut Value, visit: &mut impl FnMut(&mut Map<String, Value>)) {
    match value {
        Value::Object(object) => {
            visit(object);
            for child in object.values_mut() {
                visit_objects(child, visit);
            }
        }
        Value::Array(items) => {
            for item in items {
                visit_objects(item, visit);
            }
        }
        _ => {}
    }
}

fn find_nulls(value: &Value, path: String, nulls: &mut Vec<String>) {
    match value {
        Value::Null => nulls.push(if path.is_empty() {
            "the message".into()
        } else {
            path
        }),
        Value::Object(object) => {
            for (key, child) in object {
                let child_path = if path.is_empty() {
                    key.clone()
                } else {
                    format!("{path}.{key}")
                };
                find_nulls(child, child_path, nulls);
            }
        }
        Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                find_nulls(item, format!("{path}[{i}]"), nulls);
            }
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::*;

    #[test]
    fn ros2_names_have_msg_in_the_middle() {
        assert_eq!(
            type_name("geometry_msgs/PoseStamped", RosVersion::Ros2),
            "geometry_msgs/msg/PoseStamped"
        );
        assert_eq!(
            type_name("std_msgs/Float64", RosVersion::Ros1),
            "std_msgs/Float64"
        );
    }

    #[test]
    fn ros2_headers_lose_seq_and_times_are_sec_and_nanosec() {
        let ros1 = json!({"header": {"seq": 3, "stamp": {"secs": 17, "nsecs": 5}, "frame_id": "base"},
                          "pose": {"position": {"x": 0.5}}});
        let ros2 = outgoing(ros1.clone(), RosVersion::Ros2);
        assert_eq!(
            ros2,
            json!({"header": {"stamp": {"sec": 17, "nanosec": 5}, "frame_id": "base"},
                   "pose": {"position": {"x": 0.5}}})
        );
        assert_eq!(outgoing(ros1.clone(), RosVersion::Ros1), ros1);
        // Back in: the header gets a seq again; serde reads sec and nanosec as secs and nsecs.
        let back = incoming(ros2, RosVersion::Ros2).unwrap();
        assert_eq!(back["header"]["seq"], 0);
        assert_eq!(back["header"]["stamp"], json!({"sec": 17, "nanosec": 5}));
    }

    #[test]
    fn a_null_number_is_refused_with_where_it_is() {
        let why = incoming(
            json!({"pose": {"position": {"x": null, "y": 0.1, "z": null}}}),
            RosVersion::Ros2,
        )
        .unwrap_err();
        assert!(
            why.starts_with("pose.position.x, pose.position.z are null"),
            "{why}"
        );
        assert!(why.contains("NaN or ±inf"), "{why}");
        let why = incoming(json!({"data": null}), RosVersion::Ros1).unwrap_err();
        assert!(why.starts_with("data is null"), "{why}");
    }
}
