"""A vehicle uvss did not write, on Cyclone DDS: shoeboxpy's 6-DOF `Shoebox` (RK4, rigid-body and
added mass, Coriolis, linear damping; PyPI `shoeboxpy`) stepped in sim time, as a simulator
bridge would run it.

Every 1 ms of sim time it steps the model; at the odometry rate it publishes `/clock` and
`/uuv/odometry` (twist in `base_link_frd`, pose in `odom_ned`: the model is Fossen's FRD/NED) and
waits for the controllers' answer to that odometry (lockstep: at most --wait seconds of wall time,
then it goes on with the last one and counts a late step). The answer it applies:
- `--vehicle shoebox`: the `/uuv/wrench` (WrenchStamped, FLU) of that step;
- `--vehicle bluerov2`: a BlueROV2 Heavy sized box whose eight thrusters get
  `/uuv/thrusters/cmd_thrust_array`; the bridge applies TAM · thrusts and checks each thruster
  against its limits and the delivered wrench's direction against the commanded one; it also
  decodes every `/uuv/thrusters/<name>/cmd_thrust`.
Velocity steps go on `/uuv/cmd_vel` as `ros2 topic pub` sends them: reliable, keep-last 10, from
the step's sim time on, repeated every second of wall time.

Usage:
  vehicle_bridge.py describe --vehicle V --rate HZ [--step ...]   the vehicle description (YAML;
                                                    the steps set each DOF's typical step)
  vehicle_bridge.py run --vehicle V --rate HZ --duration S --step DOF=VALUE@T [--step ...]
                        [--hostile-at T] [--velocity-noise S --angular-noise S --seed N]
  (describe takes --sensors and the noise options too: a `sensors` block for the multirate law)
Findings (JSON) go to stdout: per step the true velocity's overshoot and static error, late
steps, and for bluerov2 the thrust and direction checks.
"""
import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
from shoeboxpy.model6dof import Shoebox

sys.path.insert(0, str(Path(__file__).parent))

from cyclonedds.core import Policy, Qos, ReadCondition, SampleState, ViewState, InstanceState, WaitSet  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402

from ros2_types import (Clock, Float64, Float64MultiArray, Header, Imu, Odometry, Point, Pose,  # noqa: E402
                        PoseWithCovariance, Quaternion, Time, Twist, TwistWithCovariance, Vector3,
                        WrenchStamped)

DOFS = ["surge", "sway", "heave", "roll", "pitch", "yaw"]
FLU_FRD = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])
SIM_DT = 1e-3
# BlueROV2 Heavy, FRD, as auv_controllers ships it; limits -40 / +60 N.
BLUEROV2_TAM = np.array([
    [-0.707, -0.707, 0.707, 0.707, 0, 0, 0, 0],
    [0.707, -0.707, 0.707, -0.707, 0, 0, 0, 0],
    [0, 0, 0, 0, 1, 1, 1, 1],
    [0, 0, 0, 0, -0.21805, 0.21805, -0.21805, 0.21805],
    [0, 0, 0, 0, -0.12, -0.12, 0.12, 0.12],
    [0.1888, -0.1888, -0.1888, 0.1888, 0, 0, 0, 0],
])
THRUST_MIN, THRUST_MAX = -40.0, 60.0


class AuvSimBench:
    """auv-sim-bench's `AUVDynamics` (PyPI `auv-sim-bench`, its `dynamics.py`: a 15 kg AUV, linear
    and quadratic drag, FLU body, ENU world, explicit Euler) seen as the bridge sees a model:
    `nu` in FRD, `step(tau=FRD)`. Its sensors are its own node's: the IMU reads the model's
    specific force, ω and orientation (FLU, ENU); the DVL the body velocity with noise."""

    def __init__(self):
        from auv_sim_bench.dynamics import AUVDynamics
        self.sim = AUVDynamics()
        self.p = self.sim.p

    @property
    def nu(self):
        return FLU_FRD * np.concatenate([self.sim.s.v, self.sim.s.w])

    @property
    def eta(self):
        return np.zeros(6)  # the DVL gives no pose; nothing of the bridge reads it for this model

    def step(self, tau, dt):
        flu = FLU_FRD * np.asarray(tau, float)
        self.sim.step(dt, flu[:3], flu[3:])

    def imu(self, t, rng, sigma_a, sigma_w):
        s = self.sim.s
        f = self.sim.specific_force + rng.normal(0.0, 1.0, 3) * sigma_a
        w = s.w + rng.normal(0.0, 1.0, 3) * sigma_w
        return Imu(header=Header(stamp=stamp(t), frame_id="base_link"),
                   orientation=Quaternion(x=float(s.q[1]), y=float(s.q[2]), z=float(s.q[3]), w=float(s.q[0])),
                   angular_velocity=Vector3(*map(float, w)), linear_acceleration=Vector3(*map(float, f)))

    def dvl(self, t, rng, sigma):
        v = self.sim.s.v + rng.normal(0.0, 1.0, 3) * sigma
        return Odometry(header=Header(stamp=stamp(t), frame_id="odom"), child_frame_id="base_link",
                        twist=TwistWithCovariance(twist=Twist(linear=Vector3(*map(float, v)))))


def model(vehicle):
    """The Shoebox: 1.0 × 0.5 × 0.3 m (150 kg), or BlueROV2 Heavy's outline 0.457 × 0.338 × 0.254 m;
    or auv-sim-bench's AUV."""
    if vehicle == "auv-sim-bench":
        return AuvSimBench()
    size = {"shoebox": (1.0, 0.5, 0.3), "bluerov2": (0.457, 0.338, 0.254)}[vehicle]
    m = Shoebox(*size, GM_phi=0.05, GM_theta=0.05)
    # Submerged and neutral: no waterplane, so no heave stiffness (the model is a surface box).
    m.C_h = 0.0
    return m


def describe(vehicle, rate, steps, sensors=None, imu=None):
    m = model(vehicle)
    if vehicle == "auv-sim-bench":
        lines = ["dofs:"]
        p = m.p
        # (inertia, linear drag, quadratic drag, largest force) per DOF, from its AUVParams.
        dofs = {"surge": (p.mass, p.lin_drag[0], p.quad_drag[0], 40.0),
                "heave": (p.mass, p.lin_drag[2], p.quad_drag[2], 40.0),
                "yaw": (p.inertia[2], p.ang_drag[2], p.ang_quad_drag[2], 4.0)}
        for d, (inertia, lin, quad, f) in dofs.items():
            i = DOFS.index(d)
            step = max([abs(v) for dof, v, _ in steps if dof == i] + [0.0]) or 1.0
            lines.append(f"  {d}: {{inertia: {float(inertia)!r}, linear_drag: {float(lin)!r}, "
                         f"quadratic_drag: {float(quad)!r}, max_force: {f}, typical_step: {step}}}")
        controlled = {}
    elif vehicle == "shoebox":
        controlled = {"surge": 2000.0, "heave": 2000.0, "yaw": 300.0}
    else:
        # What the thrusters give in each DOF on the weaker (reverse) side.
        controlled = {"surge": 113.0, "sway": 113.0, "heave": 160.0, "yaw": 30.0}
    if controlled:
        lines = ["dofs:"]
    for d, f in controlled.items():
        i = DOFS.index(d)
        step = max([abs(v) for dof, v, _ in steps if dof == i] + [0.0]) or 1.0
        lines.append(f"  {d}: {{inertia: {float(m.M_eff[i, i])!r}, linear_drag: {float(m.D[i, i])!r}, "
                     f"quadratic_drag: 0.0, max_force: {f}, typical_step: {step}}}")
    lines.append("actuator_time_constant: 0.1")
    if sensors is None:
        lines.append(f"control_rate_hz: {rate}")
    if sensors is not None:
        lines.append("sensors:")
        lines.append(f"  odometry: {{rate_hz: {rate}, velocity_noise: {sensors[0]}, "
                     f"angular_velocity_noise: {sensors[1]}}}")
        if imu is not None:
            lines.append(f"  imu: {{rate_hz: {imu[0]}, acceleration_noise: {imu[1]}, "
                         f"angular_velocity_noise: {imu[2]}}}")
    if vehicle == "bluerov2":
        lines.append("thrusters:")
        lines.append("  names: [" + ", ".join(f"thruster{i + 1}" for i in range(8)) + "]")
        lines.append("  frame: frd")
        lines.append(f"  min_thrust: {THRUST_MIN}")
        lines.append(f"  max_thrust: {THRUST_MAX}")
        rows = ", ".join(f"{k}: {list(map(float, BLUEROV2_TAM[i]))}"
                         for i, k in enumerate(["x", "y", "z", "rx", "ry", "rz"]))
        lines.append(f"  tam: {{{rows}}}")
    return "\n".join(lines) + "\n"


def stamp(t):
    ns = round(t * 1e9)
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def quaternion(phi, theta, psi):
    cr, sr = math.cos(phi / 2), math.sin(phi / 2)
    cp, sp = math.cos(theta / 2), math.sin(theta / 2)
    cy, sy = math.cos(psi / 2), math.sin(psi / 2)
    return Quaternion(x=sr * cp * cy - cr * sp * sy, y=cr * sp * cy + sr * cp * sy,
                      z=cr * cp * sy - sr * sp * cy, w=cr * cp * cy + sr * sp * sy)


def odometry(t, eta, nu, noise=None):
    """Odometry of the model's state; `noise` (a seeded generator and σ linear, angular) is
    added to the twist as a DVL or an EKF would have it."""
    if noise is not None:
        rng, sigma_v, sigma_w = noise
        nu = nu + rng.normal(0.0, 1.0, 6) * np.array([sigma_v] * 3 + [sigma_w] * 3)
    return Odometry(
        header=Header(stamp=stamp(t), frame_id="odom_ned"), child_frame_id="base_link_frd",
        pose=PoseWithCovariance(pose=Pose(position=Point(x=eta[0], y=eta[1], z=eta[2]),
                                          orientation=quaternion(eta[3], eta[4], eta[5]))),
        twist=TwistWithCovariance(twist=Twist(linear=Vector3(x=nu[0], y=nu[1], z=nu[2]),
                                              angular=Vector3(x=nu[3], y=nu[4], z=nu[5]))))


G = 9.80665


def rotation_ned(phi, theta, psi):
    """FRD body to NED, ZYX Euler angles."""
    cr, sr, cp, sp, cy, sy = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                              math.cos(psi), math.sin(psi))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def imu_message(t, m, tau_frd, noise):
    """What an IMU in `base_link_frd` reads of the model now (REP 145): the specific force
    f = dv/dt + ω × v − g in the body frame (−g·z_down when level and still), ω, and the
    orientation in NED; `noise` (a generator, σ_a, σ_ω) is added."""
    _, nu_dot = m.dynamics(m.eta, m.nu, tau_frd, np.zeros(6))
    v, w = m.nu[:3], m.nu[3:]
    g_body = rotation_ned(*m.eta[3:]).T @ np.array([0.0, 0.0, G])
    f = nu_dot[:3] + np.cross(w, v) - g_body
    rng, sigma_a, sigma_w = noise
    f = f + rng.normal(0.0, 1.0, 3) * sigma_a
    w = w + rng.normal(0.0, 1.0, 3) * sigma_w
    return Imu(header=Header(stamp=stamp(t), frame_id="base_link_frd"),
               orientation=quaternion(*m.eta[3:]),
               angular_velocity=Vector3(*map(float, w)),
               linear_acceleration=Vector3(*map(float, f)))


def parse_step(s):
    dof, rest = s.split("=")
    value, at = rest.split("@")
    return DOFS.index(dof), float(value), float(at)


class Bridge:
    def __init__(self, vehicle, odometry_topic="/uuv/odometry"):
        self.vehicle = vehicle
        self.dp = DomainParticipant(0)
        dp = self.dp
        reliable = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(seconds=1)),
                       Policy.History.KeepLast(10))
        deep = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(seconds=1)),
                   Policy.History.KeepLast(5000))
        self.cmd = DataWriter(dp, Topic(dp, "rt/uuv/cmd_vel", Twist), qos=reliable)
        self.odom = DataWriter(dp, Topic(dp, "rt" + odometry_topic, Odometry), qos=reliable)
        self.imu = DataWriter(dp, Topic(dp, "rt/uuv/imu", Imu), qos=reliable)
        self.clock = DataWriter(dp, Topic(dp, "rt/clock", Clock),
                                qos=Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(1)))
        self.wrench = DataReader(dp, Topic(dp, "rt/uuv/wrench", WrenchStamped), qos=deep)
        self.waitset = WaitSet(dp)
        any_sample = SampleState.Any | ViewState.Any | InstanceState.Any
        self.waitset.attach(ReadCondition(self.wrench, any_sample))
        self.array = None
        if vehicle == "bluerov2":
            self.array = DataReader(dp, Topic(dp, "rt/uuv/thrusters/cmd_thrust_array", Float64MultiArray),
                                    qos=deep)
            self.waitset.attach(ReadCondition(self.array, any_sample))
            self.each = [DataReader(dp, Topic(dp, f"rt/uuv/thrusters/thruster{i + 1}/cmd_thrust", Float64),
                                    qos=deep) for i in range(8)]

    def wait_for_suite(self, timeout):
        """Until the suite reads odometry and writes the answer."""
        end = time.time() + timeout
        while time.time() < end:
            ready = (self.odom.get_publication_matched_status().current_count >= 2
                     and self.cmd.get_publication_matched_status().current_count >= 1
                     and self.wrench.get_subscription_matched_status().current_count >= 1
                     and (self.array is None
                          or self.array.get_subscription_matched_status().current_count >= 1))
            if ready:
                return True
            time.sleep(0.05)
        return False


def run(args):
    b = Bridge(args.vehicle, args.odometry_topic)
    m = model(args.vehicle)
    steps = [parse_step(s) for s in args.step]
    findings = {"late_steps": 0, "odometry_sent": 0, "nonfinite": False, "slowest_answer_s": 0.0}
    if not b.wait_for_suite(60):
        findings["error"] = "the suite did not appear within 60 s"
        print(json.dumps(findings))
        return 1
    every = round(1.0 / (args.rate * SIM_DT))
    # With an IMU its messages are the control steps: the bridge answers those, and the
    # odometry goes out at its own rate without waiting.
    imu_every = round(1.0 / (args.imu_rate * SIM_DT)) if args.imu_rate else None
    imu_noise = (np.random.default_rng(args.seed + 1), args.imu_noise, args.imu_gyro_noise)
    dvl_rng = np.random.default_rng(args.seed)
    noise = None
    if args.velocity_noise > 0 or args.angular_noise > 0:
        noise = (np.random.default_rng(args.seed), args.velocity_noise, args.angular_noise)
    tau_flu = np.zeros(6)
    setpoint = np.zeros(6)
    last_cmd_wall = None
    history = []  # (t, true FLU velocity)
    thrusts_seen, thrust_range, worst_angle, saturated = 0, [0.0, 0.0], 0.0, 0
    total = round(args.duration / SIM_DT)
    for k in range(total + 1):
        t = k * SIM_DT
        for dof, value, at in steps:
            if abs(t - at) < SIM_DT / 2:
                setpoint[dof] = value
                last_cmd_wall = None
        if any(setpoint != 0) and (last_cmd_wall is None or time.time() - last_cmd_wall >= 1.0):
            b.cmd.write(Twist(linear=Vector3(*setpoint[:3]), angular=Vector3(*setpoint[3:])))
            last_cmd_wall = time.time()
        nu_flu = FLU_FRD * m.nu
        history.append((t, nu_flu.copy()))
        if not (np.all(np.isfinite(m.nu)) and np.all(np.isfinite(m.eta))):
            findings["nonfinite"] = True
            break
        if args.hostile_at is not None and abs(t - args.hostile_at) < SIM_DT / 2:
            findings["hostile"] = hostile(b, t, m)
        if k % every == 0:
            b.clock.write(Clock(clock=stamp(t)))
            if args.vehicle == "auv-sim-bench":
                b.odom.write(m.dvl(t, dvl_rng, args.velocity_noise))
            else:
                b.odom.write(odometry(t, m.eta, m.nu, noise))
            findings["odometry_sent"] += 1
        imu_paused = args.hostile_imu_at is not None and 0 <= t - args.hostile_imu_at < IMU_PAUSE_S
        if imu_every is not None and k % imu_every == 0 and abs(t - (args.hostile_imu_at or -1)) < SIM_DT / 2:
            findings["hostile_imu"] = hostile_imu(b, t, m)
        if imu_paused:
            # No IMU: the odometry drives the steps again once the interface's IMU timeout has
            # run out; until then nobody answers (a vehicle would not wait either).
            control = k % every == 0 and t - args.hostile_imu_at > IMU_TIMEOUT_S + 0.02
        else:
            control = k % every == 0 if imu_every is None else k % imu_every == 0
        if imu_every is not None and control and not imu_paused:
            if k % every != 0:
                b.clock.write(Clock(clock=stamp(t)))
            if args.vehicle == "auv-sim-bench":
                b.imu.write(m.imu(t, *imu_noise))
            else:
                b.imu.write(imu_message(t, m, FLU_FRD * tau_flu, imu_noise))
            findings["imu_sent"] = findings.get("imu_sent", 0) + 1
        if control:
            asked = time.time()
            answer = wait_answer(b, t, args.wait)
            findings["slowest_answer_s"] = max(findings["slowest_answer_s"], time.time() - asked)
            if answer is None:
                findings["late_steps"] += 1
                findings.setdefault("late_at", []).append(round(t, 4))
            else:
                wrench_flu, thrusts = answer
                if not np.all(np.isfinite(wrench_flu)):
                    findings["nonfinite"] = True
                if thrusts is None:
                    tau_flu = wrench_flu
                else:
                    thrusts_seen += 1
                    thrust_range = [min(thrust_range[0], min(thrusts)), max(thrust_range[1], max(thrusts))]
                    delivered_frd = BLUEROV2_TAM @ np.array(thrusts)
                    commanded_frd = FLU_FRD * wrench_flu
                    angle = direction_error(commanded_frd, delivered_frd)
                    if np.linalg.norm(BLUEROV2_TAM @ np.linalg.pinv(BLUEROV2_TAM) @ commanded_frd
                                      - delivered_frd) > 1e-6 * max(1.0, np.linalg.norm(commanded_frd)):
                        saturated += 1
                        worst_angle = max(worst_angle, angle)
                    tau_flu = FLU_FRD * delivered_frd
        m.step(tau=FLU_FRD * tau_flu, dt=SIM_DT)
    findings["steps"] = step_findings(history, steps)
    if args.vehicle == "bluerov2":
        each = [sum(1 for s in r.take(N=100000) if isinstance(s, Float64)) for r in b.each]
        findings.update({"thrust_vectors": thrusts_seen, "thrust_min": thrust_range[0],
                         "thrust_max": thrust_range[1], "saturated_steps": saturated,
                         "worst_direction_error_deg": worst_angle, "per_thruster_decoded": each})
    print(json.dumps(findings))
    return 0


IMU_PAUSE_S = 0.5
IMU_TIMEOUT_S = 0.1


def hostile_imu(b, t, m):
    """IMU messages the suite must refuse (2 each: NaN, Inf, a non-unit orientation, an unknown
    frame, a stamp going backwards); then the IMU is silent for IMU_PAUSE_S of sim time while
    the odometry goes on."""
    sent = 0
    for n in range(2):
        later = t - SIM_DT / 4 + n * SIM_DT / 8
        bad = imu_message(later, m, np.zeros(6), (np.random.default_rng(0), 0.0, 0.0))
        bad.linear_acceleration.x = float("nan")
        b.imu.write(bad)
        bad = imu_message(later, m, np.zeros(6), (np.random.default_rng(0), 0.0, 0.0))
        bad.angular_velocity.z = float("inf")
        b.imu.write(bad)
        bad = imu_message(later, m, np.zeros(6), (np.random.default_rng(0), 0.0, 0.0))
        bad.orientation.w = 2.0
        b.imu.write(bad)
        bad = imu_message(later, m, np.zeros(6), (np.random.default_rng(0), 0.0, 0.0))
        bad.header.frame_id = "camera_link"
        b.imu.write(bad)
        b.imu.write(imu_message(t / 2 - n * SIM_DT, m, np.zeros(6), (np.random.default_rng(0), 0.0, 0.0)))
        sent += 5
    return {"sent": sent}


def hostile(b, t, m):
    """Odometry the suite must refuse (3 each: NaN, Inf, an unknown frame, a stamp going
    backwards), then none for 1 s of wall time: the wrench must go to zero."""
    sent = 0
    for n in range(3):
        bad = odometry(t + (n + 1) * SIM_DT, m.eta, m.nu)
        bad.twist.twist.linear.x = float("nan")
        b.odom.write(bad)
        bad = odometry(t + (n + 1) * SIM_DT, m.eta, m.nu)
        bad.twist.twist.angular.z = float("inf")
        b.odom.write(bad)
        bad = odometry(t + (n + 1) * SIM_DT, m.eta, m.nu)
        bad.child_frame_id = "camera_link"
        b.odom.write(bad)
        b.odom.write(odometry(t / 2 - n * SIM_DT, m.eta, m.nu))
        sent += 4
    zero_after = None
    start = time.time()
    while time.time() - start < 1.0:
        for s in b.wrench.take(N=100):
            w = s.wrench
            if isinstance(s, WrenchStamped) and zero_after is None and all(
                    v == 0.0 for v in (w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z)):
                zero_after = time.time() - start
        b.waitset.wait(duration(milliseconds=20))
    return {"sent": sent, "zero_wrench_after_s": zero_after}


def direction_error(a, b):
    """Angle between the commanded and delivered wrenches, degrees (force and torque as one
    vector, both in N and N·m)."""
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    if na < 1e-9 and nb < 1e-9:
        return 0.0
    if na < 1e-9 or nb < 1e-9:
        # Nothing delivered for a command, or something for none: no part of it points the way.
        return 180.0
    return math.degrees(math.acos(max(-1.0, min(1.0, float(a @ b) / (na * nb)))))


def wait_answer(b, t, timeout):
    """The wrench of the odometry at `t` (and for bluerov2 the thrusts allocated from it)."""
    end = time.time() + timeout
    want = stamp(t)
    wrench = None
    while time.time() < end:
        if wrench is None:
            for s in b.wrench.take(N=100):
                if isinstance(s, WrenchStamped) and s.header.stamp == want:
                    w = s.wrench
                    wrench = np.array([w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z])
        if wrench is not None and b.array is None:
            return wrench, None
        if wrench is not None:
            for s in b.array.take(N=100):
                if isinstance(s, Float64MultiArray):
                    b.pending = list(s.data)
            if getattr(b, "pending", None) is not None:
                thrusts, b.pending = b.pending, None
                return wrench, thrusts
        b.waitset.wait(duration(milliseconds=5))
    return None


def step_findings(history, steps):
    out = []
    for n, (dof, value, at) in enumerate(steps):
        end = min([a for d, _, a in steps[n + 1:] if d == dof] + [history[-1][0] + 1])
        seg = [(t, v[dof]) for t, v in history if at <= t < end]
        before = [v[dof] for t, v in history if t < at]
        start = before[-1] if before else 0.0
        size = abs(value - start)
        sign = math.copysign(1.0, value - start)
        peak_at, peak = max(seg, key=lambda tv: (tv[1] - value) * sign)
        overshoot = max(0.0, (peak - value) * sign) / size
        tail = [v for t, v in seg if t >= seg[-1][0] - 0.2]
        static = abs(sum(tail) / len(tail) - value) / size
        out.append({"dof": DOFS[dof], "value": value, "at": at, "overshoot": overshoot,
                    "peak_at": round(peak_at, 4), "static_error": static, "final": seg[-1][1]})
    return out


def main():
    p = argparse.ArgumentParser()
    p.add_argument("command", choices=["describe", "run"])
    p.add_argument("--vehicle", choices=["shoebox", "bluerov2", "auv-sim-bench"], default="shoebox")
    p.add_argument("--rate", type=float, default=1000.0)
    p.add_argument("--duration", type=float, default=4.0)
    p.add_argument("--step", action="append", default=[])
    # Above RustDDS's slow heartbeat period (1 s): a reliable sample lost on the way is resent only
    # after the writer's next heartbeat, and a bridge waiting for that answer sends nothing that
    # would show the gap sooner.
    p.add_argument("--wait", type=float, default=2.0)
    p.add_argument("--odometry-topic", default="/uuv/odometry",
                   help="the ROS name the odometry goes out on (the suite remaps its `odometry` to it)")
    p.add_argument("--velocity-noise", type=float, default=0.0,
                   help="σ of the odometry's linear velocity, m/s (seeded Gaussian)")
    p.add_argument("--angular-noise", type=float, default=0.0,
                   help="σ of the odometry's angular velocity, rad/s")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--imu-rate", type=float, default=0.0,
                   help="an IMU (`/uuv/imu`, base_link_frd) at this rate, Hz; its messages are the control steps")
    p.add_argument("--imu-noise", type=float, default=0.0, help="σ of the IMU's specific force, m/s²")
    p.add_argument("--imu-gyro-noise", type=float, default=0.0, help="σ of the IMU's ω, rad/s")
    p.add_argument("--sensors", action="store_true",
                   help="describe: a sensors block with the odometry's rate and noise")
    p.add_argument("--hostile-imu-at", type=float, default=None,
                   help="at this sim time send bad IMU messages, then none for 0.5 s (hostile_imu())")
    p.add_argument("--hostile-at", type=float, default=None,
                   help="at this sim time send bad odometry, then pause 1 s (hostile())")
    args = p.parse_args()
    if args.command == "describe":
        sensors = (args.velocity_noise, args.angular_noise) if args.sensors else None
        imu = (args.imu_rate, args.imu_noise, args.imu_gyro_noise) if args.imu_rate else None
        sys.stdout.write(describe(args.vehicle, args.rate, [parse_step(s) for s in args.step], sensors, imu))
        return 0
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
