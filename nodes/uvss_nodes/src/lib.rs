//! The uvss ROS 2 nodes. Each binary in `src/bin` is one node in its own process; this library
//! holds what they share. The control and physics live in `uvss_core`; this crate only moves
//! their inputs and outputs over DDS.

pub mod dds_log;
pub mod frames;
pub mod join;
pub mod launch;
pub mod names;
pub mod node_util;
pub mod play;
pub mod raw;
pub mod ros_args;
pub mod shell;
pub mod stamp;
pub mod topics;
