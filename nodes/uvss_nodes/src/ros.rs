//! ROS conventions: the `--ros-args` command line and name resolution, REP 103/105 frames, the
//! IMU's REP 145 readings, control steps and their stamps, the suite's topic table and small
//! message helpers.

pub mod frames;
pub mod imu;
pub mod names;
pub mod node_util;
pub mod ros_args;
pub mod stamp;
pub mod topics;
