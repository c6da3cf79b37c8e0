//! `plant_simulator`: the node alone in its own process (see `uvss_nodes::components::plant_simulator`).

fn main() -> std::process::ExitCode {
    uvss_nodes::host::run_alone(uvss_nodes::components::plant_simulator::run)
}
