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
pub mod imu;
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

/// mimalloc for every uvss process: a message is often allocated on one thread and freed on
/// another (the recorder's batches, RustDDS's samples), where glibc's arena lock showed in
/// `perf record`, and the nodes allocate many small short-lived messages. With the crate's
/// `override` feature C code's `malloc` (zstd's, in the bag writer) is mimalloc's too: through
/// glibc, the compression context made anew for each file of a split bag left a glibc arena
/// that grew from 4.7 to 9.3 MB resident while the Rust heap stayed at 19 MB (soak, 2026-12-18).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;
