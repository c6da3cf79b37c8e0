"""ROS 2 launch file for the uvss node suite, for ROS 2 users:

    ros2 launch launch-scripts/uvss.launch.py params:=params/paper_light.yaml bin_dir:=target/release

Starts the fourteen nodes in the namespace `ns` (default /uuv) with the parameter file, laid out
by `layout` (Nav2's `use_composition` choice): `composed` (default: one `component_container`
process, topics delivered in-process), `isolated` (each node its own process) or `split` (the
plant simulator in one process, the controllers in another). `vehicle:=external` starts, in the
plant's place, the vehicle interface (and the thruster allocator when the parameter file has a
`thruster_allocator` block) and controllers only for `vehicle_interface.dofs`: the file is what
`uvss params derive` prints (docs/own-vehicle.md). Velocity steps come from
`ros2 topic pub /uuv/cmd_vel geometry_msgs/msg/Twist ...`. Discovery follows the usual ROS
variables (ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE, ROS_LOCALHOST_ONLY).
"""
import os

import yaml

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.actions import ExecuteProcess

DOFS = ["surge", "sway", "heave", "roll", "pitch", "yaw"]


def _nodes(context):
    params = context.launch_configurations["params"]
    bin_dir = context.launch_configurations["bin_dir"]
    ns = context.launch_configurations["ns"]
    layout = context.launch_configurations["layout"]
    ros = ["--ros-args", "-r", f"__ns:={ns}", "--params-file", params]

    vehicle = context.launch_configurations["vehicle"]

    # (kind, own arguments) of every node; the vehicle side first.
    if vehicle == "simulated":
        members, dofs = [("plant_simulator", [])], DOFS
    elif vehicle == "external":
        with open(params) as f:
            blocks = {k.rsplit("/", 1)[-1]: v for k, v in yaml.safe_load(f).items()}
        interface = blocks.get("vehicle_interface", {}).get("ros__parameters", {})
        dofs = [d for d in DOFS if d in interface.get("dofs", DOFS)]
        members = [("vehicle_interface", [])]
        if "thruster_allocator" in blocks:
            members.append(("thruster_allocator", []))
    else:
        raise RuntimeError(f"vehicle:={vehicle}: expected simulated or external")
    vehicle_side = len(members)
    members.append(("spatial_attitude_controller", ["--wait-readers", str(len(dofs))]))
    for d in dofs:
        members.append(("velocity_controller", ["--dof", d]))
        members.append(("thruster_controller", ["--dof", d]))

    def alone(kind, own):
        return ExecuteProcess(cmd=[os.path.join(bin_dir, kind), *own, *ros], output="screen")

    def container(group):
        cmd = [os.path.join(bin_dir, "component_container")]
        for kind, own in group:
            cmd += ["--component", kind, *own, *ros]
        return ExecuteProcess(cmd=cmd, output="screen")

    if layout == "isolated":
        return [alone(kind, own) for kind, own in members]
    if layout == "split":
        side = members[:vehicle_side]
        host = [alone(*side[0])] if len(side) == 1 else [container(side)]
        return host + [container(members[vehicle_side:])]
    if layout == "composed":
        return [container(members)]
    raise RuntimeError(f"layout:={layout}: expected composed, isolated or split")


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("params", default_value="params/paper_light.yaml"),
        DeclareLaunchArgument("bin_dir", default_value="target/release"),
        DeclareLaunchArgument("ns", default_value="/uuv"),
        DeclareLaunchArgument("layout", default_value="composed",
                              description="composed | isolated | split"),
        DeclareLaunchArgument("vehicle", default_value="simulated",
                              description="simulated | external"),
        OpaqueFunction(function=_nodes),
    ])
