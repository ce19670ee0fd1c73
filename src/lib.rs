pub mod calib;
pub mod cli;
pub mod contract;
pub mod robot;
pub mod study;
pub mod verify;
