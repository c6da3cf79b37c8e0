"""A ROS 2 user listing the node graph, as `ros2 node list` does: it reads `ros_discovery_info`
over Cyclone DDS until every node of the uvss suite is listed, then prints the wall time (Unix
seconds) at which the last one appeared, as JSON with the nodes seen.

Exit code 0 when every node was listed within the timeout.
Usage: graph_peer.py [--timeout SECONDS] [--join-on-stdin]

With --join-on-stdin the peer loads, prints {"loaded": ...} and joins the DDS domain only when a
line comes on stdin: a peer that joins a running suite, timed from its joining, not from the
interpreter's start (which, beside a suite that keeps both cores busy, took seconds).
"""
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402

from interop_peer import EXPECTED_NODES  # noqa: E402
from ros2_types import ParticipantEntitiesInfo  # noqa: E402


def main() -> int:
    timeout = float(sys.argv[sys.argv.index("--timeout") + 1]) if "--timeout" in sys.argv else 60.0
    if "--join-on-stdin" in sys.argv:
        print(json.dumps({"loaded": time.time()}), flush=True)
        sys.stdin.readline()
    dp = DomainParticipant(0)
    qos = Qos(Policy.Reliability.Reliable(max_blocking_time=1), Policy.Durability.TransientLocal,
              Policy.History.KeepLast(100))
    topic = Topic(dp, "ros_discovery_info", ParticipantEntitiesInfo)
    graph = DataReader(dp, topic, qos=qos)
    fresh_since = time.time()
    # Each participant's newest graph sample: the nodes it holds now.
    by_participant = {}
    started = time.time()
    print(json.dumps({"listening_at": started}), flush=True)
    while time.time() < started + timeout:
        for s in graph.take(N=100):
            if isinstance(s, ParticipantEntitiesInfo):
                by_participant[bytes(s.gid.data)] = [
                    f"{n.node_namespace}/{n.node_name}" for n in s.node_entities_info_seq]
        listed = {n for nodes in by_participant.values() for n in nodes}
        if all(f"/uuv/{n}" in listed for n in EXPECTED_NODES):
            print(json.dumps({"all_listed_at": time.time(), "nodes": sorted(listed)}), flush=True)
            return 0
        if time.time() - fresh_since > 1.0:
            # As `ros2 node list` run again: a late joiner's fresh reader gets every
            # participant's last graph sample (transient-local). A reader matched while the
            # suite's participants were still being created can miss some (RustDDS).
            graph = DataReader(dp, topic, qos=qos)
            fresh_since = time.time()
        time.sleep(0.01)
    print(json.dumps({"all_listed_at": None, "nodes": sorted(
        n for nodes in by_participant.values() for n in nodes)}), flush=True)
    return 1


if __name__ == "__main__":
    sys.exit(main())
