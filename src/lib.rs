//! uframe: guided user-frame calibration for collaborative robots.

pub mod api;
pub mod auth;
pub mod calib;
pub mod charts;
pub mod cli;
pub mod config;
pub mod contract;
pub mod fleet;
pub mod layouts;
pub mod review;
pub mod robot;
pub mod session;
pub mod store;
pub mod study;
pub mod verification;
pub mod verify;
pub mod web;
