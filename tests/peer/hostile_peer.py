"""A hostile participant on Cyclone DDS: for a while it sends the uvss suite commands with NaN,
Inf and out-of-range values, and payloads that do not decode, on user-facing and internal
topics alike. It checks nothing itself; the Rust test checks that no node crashed, every
rejection was reported on /rosout, and nothing non-finite reached the controllers.

Usage: hostile_peer.py [--seconds S]   send every kind every 10 ms for S seconds
       hostile_peer.py --count N [--expect TOPIC=READERS]...
                                        send N messages round-robin at full speed (reliable
                                        writers keep all, so every reliable one arrives) and
                                        print JSON counts per DDS topic
"""
import json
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
from cyclonedds.util import duration  # noqa: E402

from ros2_types import Point, Pose, PoseStamped, Quaternion, Twist, Vector3  # noqa: E402


def junk(typename):
    """A struct of one byte under a real ROS 2 type name: DDS matches it, CDR cannot decode it."""
    @dataclass
    class Junk(IdlStruct, typename=typename):
        b: uint8 = 7
    return Junk


def main() -> int:
    seconds = float(sys.argv[sys.argv.index("--seconds") + 1]) if "--seconds" in sys.argv else 3.0
    count = int(sys.argv[sys.argv.index("--count") + 1]) if "--count" in sys.argv else None
    dp = DomainParticipant(0)
    history = Policy.History.KeepAll if count is not None else Policy.History.KeepLast(10)
    reliable = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(seconds=10)), history)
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
        malformed.append((DataWriter(p, Topic(p, topic, t), qos=qos), t, topic))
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
    if count is not None:
        # Full speed: one message of each kind in turn until COUNT are out.
        kinds = [(cmd, m, "rt/uuv/cmd_vel") for m in bad_twists]
        kinds += [(goal, m, "rt/uuv/goal_pose") for m in bad_goals]
        kinds += [(w, None, topic) for w, _, topic in malformed]
        junk_of = {id(w): t for w, t, _ in malformed}
        # Wait until the suite's readers are there (`--expect TOPIC=N`, else one per topic): a
        # volatile write before matching is lost.
        expect = dict(a.split("=") for i, a in enumerate(sys.argv) if i > 0 and sys.argv[i - 1] == "--expect")
        deadline = time.time() + 30
        while time.time() < deadline and any(
            len(w.get_matched_subscriptions()) < int(expect.get(topic, 1)) for w, _, topic in kinds
        ):
            time.sleep(0.05)
        sent = {}
        for i in range(count):
            w, m, topic = kinds[i % len(kinds)]
            w.write(m if m is not None else junk_of[id(w)]())
            sent[topic] = sent.get(topic, 0) + 1
        # Reliable samples still in flight reach their readers before the participants close.
        for w, _, _ in kinds:
            try:
                w.wait_for_acks(duration(seconds=10))
            except Exception:  # noqa: BLE001 - best-effort writers have nothing to wait for
                pass
        print(json.dumps(sent))
        return 0
    end = time.time() + seconds
    sent = 0
    while time.time() < end:
        for m in bad_twists:
            cmd.write(m)
        for m in bad_goals:
            goal.write(m)
        for w, t, _ in malformed:
            w.write(t())
        sent += len(bad_twists) + len(bad_goals) + len(malformed)
        time.sleep(0.01)
    print(f"sent {sent}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
