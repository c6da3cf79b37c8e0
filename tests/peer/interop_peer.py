"""A ROS 2 user on Cyclone DDS, the ROS 2 Tier-1 middleware: it commands the uvss suite as
`ros2 topic pub /uuv/cmd_vel geometry_msgs/msg/Twist "{linear: {x: -1.0}}"` does and checks,
from what it decodes, that the surge velocity reaches -1 m/s and that mu and C converge.

It also reads one internal per-DOF topic (`surge/control`, best-effort) from outside the suite's
process. Missing data fails a check: no odometry, no tuning state, no internal sample.

Exit code 0 when every check holds; the findings are printed as JSON either way.
Usage: interop_peer.py [--timeout SECONDS] [--c-range LOW HIGH]
"""
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402

from ros2_types import (ControlSignal, Odometry, ParticipantEntitiesInfo, TuningState,  # noqa: E402
                        Twist, Vector3)

EXPECTED_NODES = (
    ["plant_simulator", "spatial_attitude_controller"]
    + [f"velocity_controller_{d}" for d in ("surge", "sway", "heave", "roll", "pitch", "yaw")]
    + [f"thruster_controller_{d}" for d in ("surge", "sway", "heave", "roll", "pitch", "yaw")]
)
SETTLE_AFTER_STEP_S = 2.5


def main() -> int:
    timeout = float(sys.argv[sys.argv.index("--timeout") + 1]) if "--timeout" in sys.argv else 90.0
    c_low, c_high = 7.0, 9.5
    if "--c-range" in sys.argv:
        i = sys.argv.index("--c-range")
        c_low, c_high = float(sys.argv[i + 1]), float(sys.argv[i + 2])
    dp = DomainParticipant(0)
    reliable = Qos(Policy.Reliability.Reliable(max_blocking_time=1), Policy.History.KeepLast(10))
    # As `ros2 topic pub`: reliable, volatile, keep-last 10.
    cmd = DataWriter(dp, Topic(dp, "rt/uuv/cmd_vel", Twist), qos=reliable)
    odom = DataReader(dp, Topic(dp, "rt/uuv/odometry", Odometry), qos=Qos(
        Policy.Reliability.Reliable(max_blocking_time=1), Policy.History.KeepLast(2000)))
    tuning = DataReader(dp, Topic(dp, "rt/uuv/surge/tuning_state", TuningState), qos=Qos(
        Policy.Reliability.Reliable(max_blocking_time=1), Policy.History.KeepLast(2000)))
    control = DataReader(dp, Topic(dp, "rt/uuv/surge/control", ControlSignal), qos=Qos(
        Policy.Reliability.BestEffort, Policy.History.KeepLast(2000)))
    graph_topic = Topic(dp, "ros_discovery_info", ParticipantEntitiesInfo)
    graph_qos = Qos(Policy.Reliability.Reliable(max_blocking_time=1), Policy.Durability.TransientLocal,
                    Policy.History.KeepLast(100))
    graph = DataReader(dp, graph_topic, qos=graph_qos)
    graph_since = time.time()

    states, velocities, nodes, controls = [], {}, {}, 0
    step_at = None
    end = time.time() + timeout
    last_pub = 0.0
    while time.time() < end:
        # `ros2 topic pub` repeats at 1 Hz.
        if time.time() - last_pub > 1.0:
            cmd.write(Twist(linear=Vector3(x=-1.0)))
            last_pub = time.time()
        for s in tuning.take(N=2000):
            if isinstance(s, TuningState):
                states.append(s)
                t = s.header.stamp.sec + 1e-9 * s.header.stamp.nanosec
                if step_at is None and s.setpoint == -1.0:
                    step_at = t
        for s in odom.take(N=2000):
            if isinstance(s, Odometry):
                t = s.header.stamp.sec + 1e-9 * s.header.stamp.nanosec
                velocities[t] = s.twist.twist.linear.x
        controls += sum(1 for s in control.take(N=2000) if isinstance(s, ControlSignal))
        for s in graph.take(N=100):
            if isinstance(s, ParticipantEntitiesInfo):
                for n in s.node_entities_info_seq:
                    nodes[f"{n.node_namespace}/{n.node_name}"] = True
        if time.time() - graph_since > 1 and not all(f"/uuv/{n}" in nodes for n in EXPECTED_NODES):
            # As a late joiner a fresh reader receives every participant's last graph sample
            # (transient-local), covering one that went by while the graph was forming.
            graph = DataReader(dp, graph_topic, qos=graph_qos)
            graph_since = time.time()
        if step_at is not None and states:
            t_last = states[-1].header.stamp.sec + 1e-9 * states[-1].header.stamp.nanosec
            if t_last - step_at >= SETTLE_AFTER_STEP_S and all(
                    f"/uuv/{n}" in nodes for n in EXPECTED_NODES):
                break
        time.sleep(0.01)

    findings = {"tuning_states": len(states), "odometry": len(velocities), "control": controls,
                "nodes": sorted(nodes)}
    ok = True

    def check(name, cond, value):
        nonlocal ok
        findings[name] = {"ok": bool(cond), "value": value}
        ok = ok and bool(cond)

    check("step_seen", step_at is not None, step_at)
    check("odometry_seen", bool(velocities), len(velocities))
    check("internal_topic_seen", controls > 0, controls)
    missing = [n for n in EXPECTED_NODES if f"/uuv/{n}" not in nodes]
    check("all_fourteen_nodes", not missing, missing)
    # Every check runs: missing data fails it.
    after = [v for t, v in sorted(velocities.items()) if step_at is not None and t >= step_at]
    check("velocity_reaches_step", bool(after) and abs(after[-1] + 1.0) < 0.01, after[-1] if after else None)
    check("overshoot_below_1_percent", bool(after) and min(after) > -1.01, min(after) if after else None)
    tail = after[-200:]
    static = abs(statistics.mean(tail) + 1.0) if tail else float("nan")
    check("static_error_below_0.1_percent", static < 1e-3, static)
    step_states = [s for s in states if s.setpoint == -1.0]
    cycle_mu, last_cycles, stopped = [], None, False
    for s in step_states:
        stopped = stopped or (not s.tuning and s.cycles > 0)
        if not stopped and s.cycles != last_cycles and s.mu == s.mu:
            cycle_mu.append(s.mu)
        last_cycles = s.cycles
    mu_final = statistics.median(cycle_mu[-10:]) if cycle_mu else float("nan")
    c_final = step_states[-1].c if step_states else float("nan")
    check("mu_final_within_0.05_of_0.9", abs(mu_final - 0.9) <= 0.05, mu_final)
    check(f"c_final_in_{c_low}_to_{c_high}", c_low <= c_final <= c_high, c_final)
    print(json.dumps(findings, indent=1))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
