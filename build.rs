//! Generates the Rust types of the ROS messages in `ros/msg` with roslibrust's code
//! generator, so the ROS backend's message types (and their ROS 1 MD5 sums) come from the
//! field lists in the repository.

use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let (source, inputs) =
        roslibrust_codegen::find_and_generate_ros_messages_without_ros_package_path(vec![
            root.join("ros/msg"),
        ])
        .expect("the message definitions in ros/msg are valid");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets it")).join("ros_msgs.rs");
    std::fs::write(&out, source.to_string()).expect("OUT_DIR is writable");
    println!("cargo:rerun-if-changed=ros/msg");
    for input in inputs {
        println!("cargo:rerun-if-changed={}", input.display());
    }
}
