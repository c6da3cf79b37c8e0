//! `component_container --component KIND ARGS… [--component KIND ARGS…]…`: several nodes in one
//! process, their topics delivered in-process and on DDS only to readers outside (see
//! `uvss_nodes::host`). Each component's arguments are those of its own executable, e.g.
//! `--component velocity_controller --dof surge --ros-args -p mu_max:=0.9`.

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match uvss_nodes::host::parse_container_args(&args) {
        Ok(specs) => uvss_nodes::host::run_container(specs),
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}
