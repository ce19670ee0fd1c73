//! uframe: guided user-frame calibration for collaborative robots.

pub mod auth;
pub mod calib;
pub mod config;
pub mod fleet;
pub mod layouts;
pub mod robot;
pub mod session;
pub mod store;
pub mod web;
