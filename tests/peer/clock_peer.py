"""A simulator's clock on Cyclone DDS: `rosgraph_msgs/msg/Clock` on `/clock`, best effort, as
gz-sim and the vehicle bridge write it. Once a reader has matched, it writes the sim time from
START seconds in steps of 10 ms, one every wall millisecond, for up to DURATION wall seconds or
until stdin closes, then prints as JSON how many it wrote and the most readers it matched at
once. Exit code 1 if no reader matched within DURATION.

Usage: clock_peer.py START DURATION
"""
import json
import select
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402

from ros2_types import Clock, Time  # noqa: E402


def main() -> int:
    start, duration = float(sys.argv[1]), float(sys.argv[2])
    dp = DomainParticipant(0)
    writer = DataWriter(dp, Topic(dp, "rt/clock", Clock),
                        qos=Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(1)))
    end = time.time() + duration
    while writer.get_publication_matched_status().current_count < 1:
        if time.time() > end:
            print(json.dumps({"written": 0, "matched": False}))
            return 1
        time.sleep(0.01)
    written, most = 0, 0
    while time.time() < end:
        most = max(most, writer.get_publication_matched_status().current_count)
        ns = round((start + 0.01 * written) * 1e9)
        writer.write(Clock(clock=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)))
        written += 1
        # Ends when the test closes stdin; otherwise paces the clock.
        if select.select([sys.stdin], [], [], 0.001)[0] and not sys.stdin.read(1):
            break
    print(json.dumps({"written": written, "matched": True, "most_readers": most}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
