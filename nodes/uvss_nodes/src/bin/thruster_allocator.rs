//! `thruster_allocator`: the node alone in its own process (see `uvss_nodes::components::thruster_allocator`).

fn main() -> std::process::ExitCode {
    uvss_nodes::host::run_alone(uvss_nodes::components::thruster_allocator::run)
}
