pub mod calib;
pub mod robot;
pub mod study;
