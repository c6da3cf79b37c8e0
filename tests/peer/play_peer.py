"""A ROS 2 subscriber on Cyclone DDS for `uvss bag play`: reads geometry_msgs/Twist on a topic
(reliable, as `ros2 topic echo`), and prints JSON [[source timestamp in seconds, linear.x], ...]
(the time the player wrote each sample, which DDS carries; not when this poll loop saw it) once it has
COUNT messages or TIMEOUT passed. Prints `ready` on stderr once its reader exists.

Usage: play_peer.py TOPIC COUNT TIMEOUT   (domain from ROS_DOMAIN_ID, default 0)
"""
import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402

from ros2_types import Twist  # noqa: E402


def main() -> int:
    topic, count, timeout = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    dp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    qos = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(seconds=1)), Policy.History.KeepAll)
    reader = DataReader(dp, Topic(dp, "rt" + topic, Twist), qos=qos)
    print("ready", file=sys.stderr, flush=True)
    got = []
    end = time.monotonic() + timeout
    while len(got) < count and time.monotonic() < end:
        for s in reader.take(N=100):
            # A writer that leaves delivers an invalid sample (no data).
            if hasattr(s, "linear"):
                got.append([s.sample_info.source_timestamp * 1e-9, s.linear.x])
        time.sleep(0.0005)
    print(json.dumps(got))
    return 0 if len(got) == count else 1


if __name__ == "__main__":
    sys.exit(main())
