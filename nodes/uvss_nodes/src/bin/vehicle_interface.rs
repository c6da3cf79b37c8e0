//! `vehicle_interface`: the node alone in its own process (see `uvss_nodes::components::vehicle_interface`).

fn main() -> std::process::ExitCode {
    uvss_nodes::host::run_alone(uvss_nodes::components::vehicle_interface::run)
}
