//! The integration tests, one binary: each module is one area, `common` the helpers they
//! share (a server on port 0 with a fresh SQLite file, a browser, the API, fake robots).

// A panic in a test or a bench is its failure, with the place it failed.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

mod add_marker;
mod api_calibration;
mod api_contract;
mod api_landmark_session;
mod api_landmarks;
mod api_openapi;
mod api_routes;
mod api_schemathesis;
mod api_verification;
mod api_webhooks;
mod architecture;
mod backup_restore;
mod browser_check;
mod browser_forecast;
mod browser_landmarks;
mod browser_truth;
mod browser_wizard;
mod calib_properties;
mod capture_place;
mod charts;
mod cli_compute;
mod cli_simulate;
mod consistent_screens;
mod database_faults;
mod disk_full;
mod forecast;
mod frame_check;
mod history_figures;
mod hot_path;
mod idempotency_release;
mod iso9283;
mod light_pages;
mod live_forecast;
mod login_abuse;
mod middleware_stack;
mod no_silent_mistakes;
mod plan_to_target;
mod roles;
mod ros2_bridge;
mod ros2_native;
mod ros_bridge;
mod ros_native;
mod ros_unreachable;
mod shutdown;
mod sim_backend;
mod stale_screens;
mod station_target;
mod study;
mod supervisor_views;
mod surface;
mod touch_again;
mod transport;
mod verifier_server;
mod wizard_flow;
mod wizard_layouts;
mod wizard_sim;
