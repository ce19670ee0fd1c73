//! Generates the Rust types of the ROS messages in `ros/msg` with roslibrust's code
//! generator, so the ROS backend's message types (and their ROS 1 MD5 sums) come from the
//! field lists in the repository. Also reruns when `migrations/` changes: `sqlx::migrate!`
//! embeds the migrations at compile time, and a new file alone would not rebuild the binary.

use std::error::Error;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn Error>> {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR")?);
    let (source, inputs) =
        roslibrust_codegen::find_and_generate_ros_messages_without_ros_package_path(vec![
            root.join("ros/msg"),
        ])
        .map_err(|e| format!("the message definitions in ros/msg: {e}"))?;
    let out = PathBuf::from(std::env::var("OUT_DIR")?).join("ros_msgs.rs");
    std::fs::write(&out, source.to_string())?;
    println!("cargo:rerun-if-changed=ros/msg");
    println!("cargo:rerun-if-changed=migrations");
    for input in inputs {
        println!("cargo:rerun-if-changed={}", input.display());
    }
    Ok(())
}
