//! The ROS message types the backend uses, generated at build time (`build.rs`) from the
//! field lists in `ros/msg`. ROS units are SI (REP 103): positions in metres.

#![allow(clippy::all, missing_docs, non_snake_case, unused)]

include!(concat!(env!("OUT_DIR"), "/ros_msgs.rs"));
