//! The uvss ROS 2 nodes. Each node is a component (`components`): written once, it runs alone
//! in its own process (the binaries in `src/bin`) or with others in one container process
//! (`component_container`, see `host`), where topics are delivered in-process (`intra`) and
//! reach DDS only while someone outside listens. The control and physics live in `uvss_core`;
//! this crate only moves their inputs and outputs.

pub mod bag_thread;
pub mod components;
pub mod dds_log;
pub mod fault_schedule;
pub mod frames;
pub mod host;
pub mod intra;
pub mod join;
pub mod launch;
pub mod layout;
pub mod merge;
pub mod names;
pub mod node_util;
pub mod pacer;
pub mod play;
pub mod priority;
pub mod raw;
pub mod ros_args;
pub mod shell;
pub mod stamp;
pub mod topics;
