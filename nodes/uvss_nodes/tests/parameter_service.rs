//! The ROS 2 parameter services of a node: every parameter is declared, a change is checked
//! like a parameter file (range, type, unknown name) and refused with the reason, a valid one
//! is taken at run time, whether the node runs alone or composed in a container. The client is
//! ros2-client's own (the layout of its built-in services).

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use std::time::Duration;

use ros2_client::rcl_interfaces::{
    GetParametersRequest, GetParametersResponse, SetParametersRequest, SetParametersResponse,
};
use ros2_client::{
    Name, NodeName, NodeOptions, Parameter, ParameterValue, QosProfile, ServiceMapping,
    ServiceTypeName,
};

#[test]
fn parameter_service_refuses_invalid_values_and_takes_valid_ones() {
    let mut alone = std::process::Command::new(env!("CARGO_BIN_EXE_velocity_controller"));
    alone.args(["--dof", "surge"]);
    refuses_invalid_and_takes_valid(alone);
}

#[test]
fn a_composed_velocity_controller_serves_its_parameters() {
    let mut container = std::process::Command::new(env!("CARGO_BIN_EXE_component_container"));
    container.args([
        "--component",
        "velocity_controller",
        "--dof",
        "surge",
        "--component",
        "thruster_controller",
        "--dof",
        "surge",
    ]);
    refuses_invalid_and_takes_valid(container);
}

fn refuses_invalid_and_takes_valid(mut command: std::process::Command) {
    std::env::set_var("ROS_LOCALHOST_ONLY", "1");
    let mut node_process = command.stderr(std::process::Stdio::null()).spawn().unwrap();
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let outcome = rt.block_on(async {
        let context = uvss_nodes::node::shell::context().unwrap();
        let mut node = context
            .new_node(
                NodeName::new("/uuv", "parameter_test").unwrap(),
                NodeOptions::new(),
            )
            .unwrap();
        let qos = QosProfile::publisher_default();
        let set = node
            .create_client::<SetParametersRequest, SetParametersResponse>(
                ServiceMapping::Enhanced,
                &Name::new("/uuv/velocity_controller_surge", "set_parameters").unwrap(),
                &ServiceTypeName::new("rcl_interfaces", "SetParameters"),
                qos.clone(),
                qos.clone(),
            )
            .unwrap();
        let get = node
            .create_client::<GetParametersRequest, GetParametersResponse>(
                ServiceMapping::Enhanced,
                &Name::new("/uuv/velocity_controller_surge", "get_parameters").unwrap(),
                &ServiceTypeName::new("rcl_interfaces", "GetParameters"),
                qos.clone(),
                qos,
            )
            .unwrap();
        let spinner = node.spinner().unwrap();
        tokio::spawn(spinner.spin());
        tokio::time::timeout(Duration::from_secs(30), set.wait_for_service(&node))
            .await
            .unwrap();
        tokio::time::timeout(Duration::from_secs(30), get.wait_for_service(&node))
            .await
            .unwrap();

        let call_set = |name: &str, value: ParameterValue| {
            let request = SetParametersRequest {
                parameter: vec![Parameter {
                    name: name.to_string(),
                    value,
                }
                .into()],
            };
            let set = &set;
            async move {
                let id = set.async_send_request(request).await.unwrap();
                let r =
                    tokio::time::timeout(Duration::from_secs(10), set.async_receive_response(id))
                        .await
                        .unwrap()
                        .unwrap();
                (r.results[0].successful, r.results[0].reason.clone())
            }
        };
        let out_of_range = call_set("mu_max", ParameterValue::Double(1.5)).await;
        let not_finite = call_set("delta_s", ParameterValue::Double(f64::NAN)).await;
        let unknown = call_set("mu_maxx", ParameterValue::Double(0.8)).await;
        let valid = call_set("mu_max", ParameterValue::Double(0.85)).await;
        let id = get
            .async_send_request(GetParametersRequest {
                names: vec!["mu_max".into(), "k_u1".into()],
            })
            .await
            .unwrap();
        let values = tokio::time::timeout(Duration::from_secs(10), get.async_receive_response(id))
            .await
            .unwrap()
            .unwrap()
            .values
            .into_iter()
            .map(ParameterValue::from)
            .collect::<Vec<_>>();
        (out_of_range, not_finite, unknown, valid, values)
    });
    let _ = node_process.kill();
    let _ = node_process.wait();
    let (out_of_range, not_finite, unknown, valid, values) = outcome;
    assert!(
        !out_of_range.0 && out_of_range.1.contains("mu_max"),
        "{out_of_range:?}"
    );
    assert!(
        !not_finite.0 && not_finite.1.contains("delta_s"),
        "{not_finite:?}"
    );
    assert!(!unknown.0, "{unknown:?}");
    assert!(valid.0, "{valid:?}");
    assert!(
        matches!(values[0], ParameterValue::Double(v) if v == 0.85),
        "{values:?}"
    );
    assert!(
        matches!(values[1], ParameterValue::Double(v) if v == 100.0),
        "{values:?}"
    );
}
