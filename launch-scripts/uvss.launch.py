"""ROS 2 launch file for the uvss node suite, for ROS 2 users:

    ros2 launch launch-scripts/uvss.launch.py params:=params/paper_light.yaml bin_dir:=target/release

Starts the fourteen nodes in the namespace `ns` (default /uuv) with the parameter file, laid out
by `layout` (Nav2's `use_composition` choice): `composed` (default: one `component_container`
process, topics delivered in-process), `isolated` (each node its own process) or `split` (the
plant simulator in one process, the controllers in another). Velocity steps come from
`ros2 topic pub /uuv/cmd_vel geometry_msgs/msg/Twist ...`. Discovery follows the usual ROS
variables (ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE, ROS_LOCALHOST_ONLY).
"""
import os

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

    # (kind, own arguments) of every node.
    members = [("plant_simulator", []), ("spatial_attitude_controller", [])]
    for d in DOFS:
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
        return [alone(*members[0]), container(members[1:])]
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
        OpaqueFunction(function=_nodes),
    ])
