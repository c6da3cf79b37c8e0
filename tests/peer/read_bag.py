"""Read a uvss bag the way users do: Python `mcap` with `mcap-ros2-support` (each bare .mcap
file) and `rosbags` (bag directory, and the bare .mcap files together), decoding every message
from the schemas in the files (a split bag has several). Every message of every type is deserialized; a topic's count is of the messages that
decoded (one that does not fails the script). Prints JSON: per reader, the count of every topic
and the decoded TuningState messages of one topic (stamp ns, c, mu, velocity, setpoint, cycles, tuning, relay, dof).

Usage: read_bag.py BAG_DIR TUNING_TOPIC MCAP_FILE [MCAP_FILE ...]
"""
import json
import math
import sys
from collections import Counter
from pathlib import Path

from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader


def tuning_row(m):
    stamp = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
    mu = None if math.isnan(m.mu) else m.mu
    return [stamp, m.c, mu, m.velocity, m.setpoint, m.cycles, bool(m.tuning), m.relay, m.dof]


def with_mcap(paths, topic):
    counts, rows = Counter(), []
    for path in paths:
        for m in read_ros2_messages(str(path)):
            msg = m.ros_msg
            counts[m.channel.topic] += 1
            if m.channel.topic == topic:
                rows.append(tuning_row(msg))
    return {"counts": counts, "tuning": rows}


def with_rosbags(paths, topic):
    counts, rows = Counter(), []
    with AnyReader([Path(p) for p in paths]) as reader:
        for conn, _, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            counts[conn.topic] += 1
            if conn.topic == topic:
                rows.append(tuning_row(msg))
    return {"counts": counts, "tuning": rows}


def main() -> int:
    bag_dir, topic, files = sys.argv[1], sys.argv[2], sys.argv[3:]
    out = {
        "mcap_file": with_mcap(files, topic),
        "rosbags_dir": with_rosbags([bag_dir], topic),
        "rosbags_file": with_rosbags(files, topic),
    }
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
