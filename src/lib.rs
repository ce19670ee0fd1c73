pub mod calib;
pub mod robot;
