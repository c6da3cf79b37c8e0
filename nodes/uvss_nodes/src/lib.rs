//! The uvss ROS 2 nodes. Each node is a component (`components`): written once, it runs alone
//! in its own process (the binaries in `src/bin`) or with others in one container process
//! (`component_container`, see `host`), where topics are delivered in-process (`intra`) and
//! reach DDS only while someone outside listens. The control and physics live in `uvss_core`;
//! this crate only moves their inputs and outputs.

pub mod bag;
pub mod components;
pub mod host;
pub mod launch;
pub mod node;
pub mod ros;

/// mimalloc for every uvss process: a message is often allocated on one thread and freed on
/// another (the recorder's batches, RustDDS's samples), where glibc's arena lock showed in
/// `perf record`, and the nodes allocate many small short-lived messages. With the crate's
/// `override` feature C code's `malloc` (zstd's, in the bag writer) is mimalloc's too: through
/// glibc, the compression context made anew for each file of a split bag left a glibc arena
/// that grew from 4.7 to 9.3 MB resident while the Rust heap stayed at 19 MB (`launch-scripts/soak.sh`).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;
