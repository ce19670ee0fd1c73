//! uframe: guided user-frame calibration for collaborative robots.

#![forbid(unsafe_code)]

pub mod api;
pub mod auth;
pub mod calib;
pub mod charts;
pub mod cli;
pub mod config;
pub mod contract;
pub mod failure;
pub mod fleet;
pub mod gateway;
pub mod iso9283;
pub mod kinds;
pub mod layouts;
pub mod metrics;
pub mod reports;
pub mod robot;
pub mod server;
pub mod session;
pub mod store;
pub mod study;
pub mod text;
pub mod verifier;
pub mod web;
pub mod webhooks;
