pub mod calib;
pub mod charts;
pub mod cli;
pub mod contract;
pub mod robot;
pub mod study;
pub mod verify;
