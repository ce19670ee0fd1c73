//! A frame version as files for the robot controllers, all from `calib::Formats`. Each file
//! states the convention and units in a comment at its top. Comments are plain ASCII
//! (`*` for the product): pendant editors and controller file systems are not all UTF-8.

use serde::Serialize;

use super::{ReviewError, ReviewResult};
use crate::calib::{Formats, Vendor};
use crate::store::FrameVersion;

/// The parent frame of the ROS transform; the robot's base frame in most URDFs.
const ROS_PARENT: &str = "base_link";

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FrameFileKind {
    UrScript,
    AbbRapid,
    KukaSrc,
    FanucText,
    RosYaml,
    RosCommand,
}

impl FrameFileKind {
    pub const ALL: [FrameFileKind; 6] = [
        FrameFileKind::UrScript,
        FrameFileKind::AbbRapid,
        FrameFileKind::KukaSrc,
        FrameFileKind::FanucText,
        FrameFileKind::RosYaml,
        FrameFileKind::RosCommand,
    ];

    /// The last segment of the download URL, which is also the file's suffix.
    pub fn name(self) -> &'static str {
        match self {
            FrameFileKind::UrScript => "ur.script",
            FrameFileKind::AbbRapid => "abb.mod",
            FrameFileKind::KukaSrc => "kuka.src",
            FrameFileKind::FanucText => "fanuc.txt",
            FrameFileKind::RosYaml => "ros.yaml",
            FrameFileKind::RosCommand => "ros.sh",
        }
    }

    pub fn title(self) -> &'static str {
        match self {
            FrameFileKind::UrScript => "URScript pose",
            FrameFileKind::AbbRapid => "ABB RAPID wobjdata",
            FrameFileKind::KukaSrc => "KUKA BASE_DATA",
            FrameFileKind::FanucText => "FANUC user frame",
            FrameFileKind::RosYaml => "ROS transform (YAML)",
            FrameFileKind::RosCommand => "ROS static_transform_publisher",
        }
    }

    pub fn from_name(name: &str) -> Option<FrameFileKind> {
        FrameFileKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct FrameFile {
    pub file_name: String,
    pub body: String,
}

/// The file of `kind` for this frame version.
pub fn frame_file(kind: FrameFileKind, frame: &FrameVersion) -> ReviewResult<FrameFile> {
    let formats = Formats::from_frame(&frame.frame().map_err(ReviewError::Store)?);
    let name = identifier(&frame.frame_name);
    let about = format!(
        "uframe user frame {} of robot {} at station {}, version {}, accepted {}",
        ascii(&frame.frame_name),
        ascii(&frame.robot),
        ascii(&frame.station),
        frame.version,
        frame.accepted_at
    );
    let line = |v: Vendor| formats.vendor_line(v);
    let body = match kind {
        FrameFileKind::UrScript => format!(
            "# {about}\n\
             # P_robot = M * P_user; pose p[x, y, z, rx, ry, rz]: metres, rotation vector in radians\n\
             {name} = {}\n",
            line(Vendor::Ur)
        ),
        FrameFileKind::AbbRapid => format!(
            "MODULE uframe_{name}\n\
             \x20 ! {about}\n\
             \x20 ! P_robot = M * P_user; mm, quaternion w x y z\n\
             \x20 PERS wobjdata wobj_{name} := [FALSE, TRUE, \"\", {}, [[0,0,0],[1,0,0,0]]];\n\
             ENDMODULE\n",
            line(Vendor::Abb)
        ),
        FrameFileKind::KukaSrc => format!(
            "; {about}\n\
             ; P_robot = M * P_user; X, Y, Z mm; A, B, C degrees with R = Rz(A)*Ry(B)*Rx(C)\n\
             ; Base number 1: change it to the one this station uses.\n\
             BASE_DATA[1] = {}\n",
            line(Vendor::Kuka)
        ),
        FrameFileKind::FanucText => format!(
            "! {about}\n\
             ! P_robot = M * P_user; X, Y, Z mm; W, P, R degrees with R = Rz(R)*Ry(P)*Rx(W)\n\
             ! Enter as a user frame (MENU > SETUP > Frames > User Frame > Direct Entry).\n\
             {}\n",
            line(Vendor::Fanuc)
        ),
        FrameFileKind::RosYaml => {
            let [x, y, z] = formats.ros.translation_m;
            let [qx, qy, qz, qw] = formats.ros.rotation_xyzw;
            format!(
                "# {about}\n\
                 # P_robot = M * P_user: parent {ROS_PARENT} (robot base), child the user frame;\n\
                 # geometry_msgs/TransformStamped; translation metres, rotation quaternion x y z w\n\
                 header:\n  frame_id: {ROS_PARENT}\n\
                 child_frame_id: {name}\n\
                 transform:\n\
                 \x20 translation: {{x: {x:.6}, y: {y:.6}, z: {z:.6}}}\n\
                 \x20 rotation: {{x: {qx:.9}, y: {qy:.9}, z: {qz:.9}, w: {qw:.9}}}\n"
            )
        }
        FrameFileKind::RosCommand => format!(
            "#!/bin/sh\n\
             # {about}\n\
             # P_robot = M * P_user; x y z metres, quaternion qx qy qz qw; parent {ROS_PARENT}\n\
             exec ros2 run tf2_ros static_transform_publisher {} {ROS_PARENT} {name}\n",
            line(Vendor::Ros)
        ),
    };
    Ok(FrameFile {
        file_name: format!("{}-v{}-{}", name, frame.version, kind.name()),
        body,
    })
}

/// A name every controller accepts as an identifier: letters, digits and `_`, starting with
/// a letter (frame names may also hold `-` and `.`).
pub(super) fn identifier(frame_name: &str) -> String {
    let mut id: String = frame_name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if !id.starts_with(|c: char| c.is_ascii_alphabetic()) {
        id.insert_str(0, "f_");
    }
    id
}

/// Configured names in a comment line: printable ASCII only.
fn ascii(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii_graphic() || c == ' ' {
                c
            } else {
                '?'
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identifiers_are_safe() {
        assert_eq!(identifier("table-A.2"), "table_A_2");
        assert_eq!(identifier("1st"), "f_1st");
    }
}
