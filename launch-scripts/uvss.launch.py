"""ROS 2 launch file for the uvss node suite, for ROS 2 users:

    ros2 launch launch-scripts/uvss.launch.py params:=params/paper_light.yaml bin_dir:=target/release

Starts the fourteen nodes (each its own process) in the namespace `ns` (default /uuv) with the
parameter file. Velocity steps come from `ros2 topic pub /uuv/cmd_vel geometry_msgs/msg/Twist ...`.
Discovery follows the usual ROS variables (ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE,
ROS_LOCALHOST_ONLY).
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
    ros = ["--ros-args", "-r", f"__ns:={ns}", "--params-file", params]

    def node(binary, *own):
        return ExecuteProcess(cmd=[os.path.join(bin_dir, binary), *own, *ros], output="screen")

    actions = [node("plant_simulator"), node("spatial_attitude_controller")]
    for d in DOFS:
        actions.append(node("velocity_controller", "--dof", d))
        actions.append(node("thruster_controller", "--dof", d))
    return actions


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("params", default_value="params/paper_light.yaml"),
        DeclareLaunchArgument("bin_dir", default_value="target/release"),
        DeclareLaunchArgument("ns", default_value="/uuv"),
        OpaqueFunction(function=_nodes),
    ])
