"""A hostile participant on Cyclone DDS: for a while it sends the uvss suite commands with NaN,
Inf and out-of-range values, and payloads that do not decode, on user-facing and internal
topics alike. It checks nothing itself; the Rust test checks that no node crashed, every
rejection was reported on /rosout, and nothing non-finite reached the controllers.

Usage: hostile_peer.py [--seconds S]
"""
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import uint8  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402

from ros2_types import Point, Pose, PoseStamped, Quaternion, Twist, Vector3  # noqa: E402


def junk(typename):
    """A struct of one byte under a real ROS 2 type name: DDS matches it, CDR cannot decode it."""
    @dataclass
    class Junk(IdlStruct, typename=typename):
        b: uint8 = 7
    return Junk


def main() -> int:
    seconds = float(sys.argv[sys.argv.index("--seconds") + 1]) if "--seconds" in sys.argv else 3.0
    dp = DomainParticipant(0)
    reliable = Qos(Policy.Reliability.Reliable(max_blocking_time=1), Policy.History.KeepLast(10))
    best_effort = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(10))
    cmd = DataWriter(dp, Topic(dp, "rt/uuv/cmd_vel", Twist), qos=reliable)
    goal = DataWriter(dp, Topic(dp, "rt/uuv/goal_pose", PoseStamped), qos=reliable)
    # Malformed payloads, each on its own participant so that its type does not clash locally.
    malformed = []
    for topic, typename, qos in [
        ("rt/uuv/cmd_vel", "geometry_msgs::msg::dds_::Twist_", reliable),
        ("rt/uuv/goal_pose", "geometry_msgs::msg::dds_::PoseStamped_", reliable),
        ("rt/uuv/velocity_setpoint", "geometry_msgs::msg::dds_::TwistStamped_", reliable),
        ("rt/uuv/odometry", "nav_msgs::msg::dds_::Odometry_", reliable),
        ("rt/uuv/surge/feedback", "uvss_msgs::msg::dds_::DofFeedback_", best_effort),
        ("rt/uuv/surge/control", "uvss_msgs::msg::dds_::ControlSignal_", best_effort),
        ("rt/uuv/surge/thruster_command", "uvss_msgs::msg::dds_::ThrusterCommand_", best_effort),
    ]:
        p = DomainParticipant(0)
        t = junk(typename)
        malformed.append((DataWriter(p, Topic(p, topic, t), qos=qos), t))
    bad_twists = [
        Twist(linear=Vector3(x=math.nan)),
        Twist(linear=Vector3(x=math.inf)),
        Twist(linear=Vector3(y=1e9)),
        Twist(angular=Vector3(z=-math.inf)),
    ]
    bad_goals = [
        PoseStamped(pose=Pose(position=Point(x=math.nan))),
        PoseStamped(pose=Pose(position=Point(z=math.inf))),
        PoseStamped(pose=Pose(orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=0.0))),
    ]
    end = time.time() + seconds
    sent = 0
    while time.time() < end:
        for m in bad_twists:
            cmd.write(m)
        for m in bad_goals:
            goal.write(m)
        for w, t in malformed:
            w.write(t())
        sent += len(bad_twists) + len(bad_goals) + len(malformed)
        time.sleep(0.01)
    print(f"sent {sent}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
