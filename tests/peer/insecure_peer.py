"""A Cyclone DDS participant without credentials next to a suite running DDS Security: for
SECONDS it subscribes rt/uuv/odometry and publishes geometry_msgs/Twist {linear.x: 0.5} on
rt/uuv/cmd_vel at 50 Hz, as `ros2 topic pub` would. Prints JSON: odometry samples received and
commands sent.

Usage: insecure_peer.py SECONDS
"""
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402

from ros2_types import Odometry, Twist, Vector3  # noqa: E402


def main() -> int:
    seconds = float(sys.argv[1])
    dp = DomainParticipant(0)
    qos = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(seconds=1)), Policy.History.KeepLast(10))
    cmd = DataWriter(dp, Topic(dp, "rt/uuv/cmd_vel", Twist), qos=qos)
    odom = DataReader(dp, Topic(dp, "rt/uuv/odometry", Odometry), qos=qos)
    received, sent = 0, 0
    end = time.time() + seconds
    while time.time() < end:
        cmd.write(Twist(linear=Vector3(x=0.5)))
        sent += 1
        received += len([s for s in odom.take(N=100) if hasattr(s, "header")])
        time.sleep(0.02)
    print(json.dumps({"odometry_received": received, "cmd_sent": sent}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
