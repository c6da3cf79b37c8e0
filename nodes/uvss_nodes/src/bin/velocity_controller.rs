//! `velocity_controller`: the node alone in its own process (see `uvss_nodes::components::velocity_controller`).

fn main() -> std::process::ExitCode {
    uvss_nodes::host::run_alone(uvss_nodes::components::velocity_controller::run)
}
