#!/usr/bin/env python3
"""`cnmp robot run --backend ros2` (closed-loop execution over ROS 2)
against a fake arm in Eclipse Cyclone DDS (the Python `cyclonedds`
package), an independent DDS implementation.

The fake arm stands for a UR10 behind ros2_controllers: it takes the
setpoints (std_msgs/Float64MultiArray on
/forward_position_controller/commands, or one-point
trajectory_msgs/JointTrajectory on a trajectory controller's topic), tracks
the newest with a first-order lag, publishes sensor_msgs/JointState at the
control rate, and applies what a test asks of it at a time from the first
setpoint it received: a push (the joint yields to a minimum-jerk
displacement), a NaN, a frozen stream, a jump.

    ros2_run_test.py --cnmp PATH [--domain N] [--repeat N] [--model FILE]

Checks (exit 0 when all pass), each `--repeat` times in a row:
  push    a push of 0.2 rad on the elbow 2 s into a 4 s reach: the run
          exits 0, the last measured state is within 0.02 rad of the goal,
          and no setpoint is farther from the measured state it was
          computed from than the joint's velocity limit times one tick, and
          the setpoints follow the pushed arm (within half the push); the
          same with --command-type joint-trajectory.
  open    a push of 0.4 rad with --open-loop: the plan's next setpoint asks
          for the whole push in one tick, and the stream check refuses it
          before it is sent: exit 1 with one line naming the tick, the
          joint and "from the measured", during the push; the arm gets
          nothing new after it (the last setpoint held).
  faults  the arm sends a NaN, freezes, or jumps 0.3 rad at 1 s: each run
          exits 1 with one line naming the tick, the joint (NaN, jump) and
          the reason, writes its CSV up to the fault, and the arm gets no
          new setpoint after it: the last one is sent again (held).
  ctrl-c  SIGINT 1 s into a run: exit 1 naming the tick, the last
          setpoint held.
"""

import argparse
import csv
import math
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field

from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl import types as t
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ros2_cyclone_test import (  # noqa: E402  (the shared ROS 2 types and QoS)
    Header_, JointState_, JointTrajectory_, Time_, UR10, ros_qos)


@dataclass
class MultiArrayDimension_(IdlStruct, typename="std_msgs::msg::dds_::MultiArrayDimension_"):
    label: str = ""
    size: t.uint32 = 0
    stride: t.uint32 = 0


@dataclass
class MultiArrayLayout_(IdlStruct, typename="std_msgs::msg::dds_::MultiArrayLayout_"):
    dim: t.sequence[MultiArrayDimension_] = field(default_factory=list)
    data_offset: t.uint32 = 0


@dataclass
class Float64MultiArray_(IdlStruct, typename="std_msgs::msg::dds_::Float64MultiArray_"):
    layout: MultiArrayLayout_ = field(default_factory=MultiArrayLayout_)
    data: t.sequence[t.float64] = field(default_factory=list)


# The built-in reach skill: demos from around START to GOAL in 4 s.
START = [-0.4, -1.9, 1.6, -1.3, -0.5, 0.2]
GOAL = [0.5, -1.2, 0.9, -1.8, 0.3, 0.9]
# The UR10's velocity limits (rad/s) and the acceleration the toolkit
# assumes (robots::Arm::ur10).
VELOCITY = [2.0943951023931953] * 2 + [math.pi] * 4
ACCELERATION = 8.0
# The control rate of the runs and of the arm's joint states. Not the
# UR10's 125 Hz: this shared VM stalls whole at times (a real-time
# thread's 1 ms sleeps overshot by 20 ms; the arm's and the run's loops
# were seen 56 and 67 ms late), and three ticks without a state count as
# a frozen stream: 24 ms at 125 Hz, 120 ms at 25 Hz.
RATE = 25.0
SERVO_RATE = 1000.0
# Discovery of a fresh participant has taken over 10 s on a loaded two-core
# machine (ros2_cyclone_test.py's action tests): allow 30 s.
DISCOVERY = ["--discovery-timeout", "30"]
FORWARD_TOPIC = "rt/forward_position_controller/commands"
TRAJ_TOPIC = "rt/scaled_joint_trajectory_controller/joint_trajectory"
STATE_TOPIC = "rt/joint_states"

failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


def min_jerk(x):
    x = min(max(x, 0.0), 1.0)
    return x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)


class FakeArm:
    """A UR10 behind a forward position controller (or a trajectory
    controller), in Cyclone DDS.

    Its servo loop (SERVO_RATE) takes the newest setpoint and moves each
    joint towards it with the first-order lag `tau` (q += (cmd - q)(1 -
    exp(-dt/tau)), the exact step of dq/dt = (cmd - q)/tau for a held
    command), no faster than the joint's velocity limit; its state is
    published at the control rate. Events, at `at`
    s after the first setpoint: ("push", at, joint, delta): the joint
    yields to a minimum-jerk displacement at half its limits, then tracks
    again from there; ("nan", at, joint): it reads NaN from then on;
    ("freeze", at): no state from then on; ("jump", at, joint, delta): its
    reading jumps by delta (an encoder glitch) from then on."""

    def __init__(self, dp, tau=0.005):
        # One set of DDS entities for every run (as a driver keeps its
        # own): readers for both command types, the state writer.
        qos = ros_qos(1000)
        self.readers = {
            "float64-array": (DataReader(dp, Topic(dp, FORWARD_TOPIC, Float64MultiArray_,
                                                   qos=ros_qos()), qos=qos),
                              lambda m: list(m.data)),
            "joint-trajectory": (DataReader(dp, Topic(dp, TRAJ_TOPIC, JointTrajectory_,
                                                      qos=ros_qos()), qos=qos),
                                 lambda m: list(m.points[0].positions) if m.points else None),
        }
        self.w = DataWriter(dp, Topic(dp, STATE_TOPIC, JointState_, qos=ros_qos()),
                            qos=ros_qos())
        self.tau = tau
        self.lock = threading.Lock()
        self.start("float64-array")
        self.stop = False
        self.th = threading.Thread(target=self.run, daemon=True)
        self.th.start()

    def start(self, command, events=(), start=START):
        """Back at `start`, at rest, taking `command`s, with `events`
        ahead (their times from the first setpoint received)."""
        with self.lock:
            for reader, _ in self.readers.values():
                reader.take(N=100000)
            self.reader, self.positions = self.readers[command]
            self.q = list(start)
            self.events = list(events)
            self.cmd = None
            self.commands = []  # (arm time, positions) of every setpoint received
            self.t0 = None
            self.published = 0
            self.gaps = []  # seconds between states published
            self.pushes = []  # (start, end, joint, base, delta)
            self.done = set()

    def now(self):
        return 0.0 if self.t0 is None else time.perf_counter() - self.t0

    def take_commands(self):
        for s in self.reader.take(N=1000):
            if not s.sample_info.valid_data:
                continue
            p = self.positions(s)
            if p is None or len(p) != 6:
                continue
            if self.t0 is None:
                self.t0 = time.perf_counter()
            self.cmd = p
            self.commands.append((self.now(), p))

    def step(self, dt):
        t_arm = self.now()
        for i, e in enumerate(self.events):
            if i in self.done or self.t0 is None or t_arm < e[1]:
                continue
            if e[0] == "push":
                j, delta = UR10.index(e[2]), e[3]
                secs = max(1.875 * abs(delta) / (0.5 * VELOCITY[j]),
                           math.sqrt(10.0 / math.sqrt(3.0) * abs(delta) / (0.5 * ACCELERATION)))
                self.pushes.append((t_arm, t_arm + secs, j, self.q[j], delta))
                self.done.add(i)
        pushed = {}
        for (a, b, j, base, delta) in self.pushes:
            if a <= t_arm < b + dt:
                pushed[j] = base + delta * min_jerk((t_arm - a) / (b - a))
        k = 1.0 - math.exp(-dt / self.tau)
        for j in range(6):
            if j in pushed:
                self.q[j] = pushed[j]
            elif self.cmd is not None:
                # No faster than the joint's velocity limit.
                reach = VELOCITY[j] * dt
                self.q[j] += min(max((self.cmd[j] - self.q[j]) * k, -reach), reach)

    def state_now(self):
        t_arm = self.now()
        started = self.t0 is not None
        if started and any(e[0] == "freeze" and t_arm >= e[1] for e in self.events):
            return None
        q = list(self.q)
        for e in self.events:
            if started and e[0] == "nan" and t_arm >= e[1]:
                q[UR10.index(e[2])] = math.nan
            if started and e[0] == "jump" and t_arm >= e[1]:
                q[UR10.index(e[2])] += e[3]
        return q

    def run(self):
        # The arm's servo loop runs at SERVO_RATE (as ros2_control's
        # controller manager does, 500 Hz to 1 kHz on a UR); its state is
        # published at the control rate.
        period = 1.0 / RATE
        last = time.perf_counter()
        t_pub = last + period
        sent = None
        while not self.stop:
            time.sleep(1.0 / SERVO_RATE)
            now = time.perf_counter()
            with self.lock:
                self.take_commands()
                self.step(now - last)
                last = now
                if now < t_pub:
                    continue
                t_pub += period
                if now - t_pub > 5 * period:
                    t_pub = now + period  # a long stall: start the schedule again
                q = self.state_now()
                if q is None:
                    continue
                ns = time.time_ns()
                self.w.write(JointState_(
                    header=Header_(stamp=Time_(sec=ns // 10**9, nanosec=ns % 10**9)),
                    name=list(UR10), position=q, velocity=[0.0] * 6))
                self.published += 1
                if sent is not None and self.t0 is not None:
                    self.gaps.append(now - sent)
                sent = now

    def close(self):
        self.stop = True
        self.th.join()


def read_run(path):
    """The run's CSV: (times, measured rows, commanded rows)."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    times = [float(r["time"]) for r in rows]
    meas = [[float(r[j]) for j in UR10] for r in rows]
    cmd = [[float(r[j + "_cmd"]) for j in UR10] for r in rows]
    return times, meas, cmd


def worst_step(meas, cmd):
    """The largest |setpoint - measured state it was computed from| over
    the velocity limit times a tick: row k's setpoint was computed at row
    k-1 from the state measured there."""
    dt = 1.0 / RATE
    worst = (0.0, None, None)
    for k in range(1, len(cmd)):
        for j in range(6):
            r = abs(cmd[k][j] - meas[k - 1][j]) / (VELOCITY[j] * dt)
            if r > worst[0]:
                worst = (r, k, UR10[j])
    return worst


def run_cnmp(cnmp, args, domain, timeout=120):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    return subprocess.run([cnmp] + args, env=env, capture_output=True, text=True,
                          timeout=timeout)


def robot_run(cnmp, model, out, domain, extra=()):
    return run_cnmp(cnmp, ["robot", "run", "--backend", "ros2", "--model", model,
                           "--robot", "ur10", "--duration", "4", "--rate", repr(RATE),
                           "--goal", ",".join(repr(g) for g in GOAL), "--out", out]
                    + DISCOVERY + list(extra), domain)


def timing(arm, out):
    """The longest gap between the arm's states and between the run's
    ticks (ms), for the messages."""
    gap = 1e3 * max(arm.gaps, default=0.0)
    ticks = 0.0
    if os.path.exists(out):
        times = read_run(out)[0]
        ticks = 1e3 * max((b - a for a, b in zip(times, times[1:])), default=0.0)
    return f"longest gap: arm {gap:.1f} ms, run {ticks:.1f} ms"


def error_lines(p):
    return [l for l in p.stderr.splitlines() if l.startswith("error: ")]


def test_push(cnmp, arm, model, workdir, domain, command):
    arm.start(command, events=[("push", 2.0, "elbow_joint", 0.2)])
    out = os.path.join(workdir, f"push-{command}.csv")
    t0 = time.time()
    p = robot_run(cnmp, model, out, domain, ["--command-type", command])
    took = time.time() - t0
    time.sleep(0.3)
    what = f"push ({command})"
    check(p.returncode == 0, f"{what}: exit 0 after {took:.1f} s "
                             f"({(p.stderr.strip().splitlines() or [''])[-1]}; "
                             f"{timing(arm, out)})")
    check("over ROS 2 (" + command in p.stdout, f"{what}: summary {p.stdout.strip()}")
    if p.returncode != 0 or not os.path.exists(out):
        return
    times, meas, cmd = read_run(out)
    miss = max(abs(a - b) for a, b in zip(meas[-1], GOAL))
    check(miss < 0.02, f"{what}: last measured state {miss:.4f} rad from the goal "
                       f"({len(times)} ticks, {times[-1]:.2f} s)")
    settled = max(abs(a - b) for a, b in zip(arm.q, GOAL))
    check(settled < 0.02, f"{what}: the arm settles {settled:.4f} rad from the goal")
    # The arm yielded to the push (it ignored its setpoints for 0.54 s):
    # the setpoints followed it, never half the push from it (open loop,
    # the plan's setpoints stay 0.2 rad away).
    lag = max(abs(c - m) for cs, ms in zip(cmd, meas) for c, m in zip(cs, ms))
    check(len(arm.pushes) == 1 and lag < 0.1,
          f"{what}: the setpoints followed the pushed arm (largest tracking error {lag:.4f} rad)")
    ratio, k, joint = worst_step(meas, cmd)
    check(ratio <= 1.0, f"{what}: every setpoint within velocity limit x tick of the "
                        f"measured state (largest {ratio:.3f} of it, tick {k}, {joint})")


def test_open_loop_push(cnmp, arm, model, workdir, domain):
    # 0.4 rad: at this rate a setpoint may lie the velocity limit times a
    # 40 ms tick (and the state's transport delay) plus the start
    # distance from the measured state, about 0.25 rad on the elbow, and
    # the 0.2 rad push of the closed-loop check, the plan moving with it,
    # stays within that.
    arm.start("float64-array", events=[("push", 2.0, "elbow_joint", 0.4)])
    out = os.path.join(workdir, "push-open-loop.csv")
    p = robot_run(cnmp, model, out, domain, ["--open-loop"])
    time.sleep(0.2)
    what = "push, open loop"
    lines = error_lines(p)
    check(p.returncode == 1 and len(lines) == 1 and lines[0].startswith("error: tick ")
          and "joint `elbow_joint`" in lines[0] and "from the measured" in lines[0],
          f"{what}: exit {p.returncode}, {lines} ({timing(arm, out)})")
    if not os.path.exists(out):
        check(False, f"{what}: the run's CSV written")
        return
    times = read_run(out)[0]
    check(2.0 < times[-1] < 2.6,
          f"{what}: refused during the push ({len(times)} ticks, last at {times[-1]:.3f} s)")
    last = arm.commands[-1][1] if arm.commands else None
    after = [c for (ta, c) in arm.commands if ta > times[-1] + 0.1]
    check(len(arm.commands) >= 2 and all(c == last for c in after),
          f"{what}: the last setpoint held ({len(arm.commands)} received, "
          f"{len(after)} after the refusal, all the same)")


FAULTS = [
    (("nan", 1.0, "wrist_1_joint"), "joint `wrist_1_joint`: measured position is NaN"),
    (("freeze", 1.0), ": no joint state for 3 ticks"),
    (("jump", 1.0, "elbow_joint", 0.3), "joint `elbow_joint`: measured state jumped"),
]


def test_faults(cnmp, arm, model, workdir, domain):
    for event, needle in FAULTS:
        what = f"fault {event[0]}"
        arm.start("float64-array", events=[event])
        out = os.path.join(workdir, f"fault-{event[0]}.csv")
        p = robot_run(cnmp, model, out, domain)
        time.sleep(0.2)
        lines = error_lines(p)
        check(p.returncode == 1 and len(lines) == 1 and lines[0].startswith("error: tick ")
              and needle in lines[0], f"{what}: exit {p.returncode}, {lines} ({timing(arm, out)})")
        if not os.path.exists(out):
            check(False, f"{what}: the run's CSV written")
            continue
        times, meas, cmd = read_run(out)
        # The run's clock starts a little before the arm's (the first
        # setpoint starts the arm's): the fault comes at about 1 s.
        check(0.9 < times[-1] < 1.2,
              f"{what}: the CSV holds the run up to the fault ({len(times)} ticks, "
              f"last at {times[-1]:.3f} s)")
        after = [c for (ta, c) in arm.commands if ta > event[1] + 0.1]
        last = arm.commands[-1][1] if arm.commands else None
        check(len(arm.commands) >= 2 and arm.commands[-2][1] == last
              and all(c == last for c in after),
              f"{what}: the last setpoint held ({len(arm.commands)} received, "
              f"{len(after)} after the fault, all the same)")


def test_interrupt(cnmp, arm, model, workdir, domain):
    """Ctrl-C (SIGINT) 1 s into the run: exit 1 naming the tick, the CSV
    written, the last setpoint held."""
    arm.start("float64-array")
    out = os.path.join(workdir, "interrupted.csv")
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    p = subprocess.Popen([cnmp, "robot", "run", "--backend", "ros2", "--model", model,
                          "--robot", "ur10", "--duration", "4", "--rate", repr(RATE),
                          "--goal", ",".join(repr(g) for g in GOAL), "--out", out]
                         + DISCOVERY, env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while arm.now() < 1.0 and time.time() < deadline and p.poll() is None:
        time.sleep(0.01)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    time.sleep(0.2)
    lines = [l for l in err.splitlines() if l.startswith("error: ")]
    check(p.returncode == 1 and len(lines) == 1 and lines[0].startswith("error: tick ")
          and "interrupted (Ctrl-C)" in lines[0], f"Ctrl-C: exit {p.returncode}, {lines}")
    last = arm.commands[-1][1] if arm.commands else None
    check(os.path.exists(out) and len(arm.commands) >= 2 and arm.commands[-2][1] == last,
          f"Ctrl-C: the CSV written, the last setpoint held ({len(arm.commands)} received)")


def train(cnmp, workdir):
    model = os.path.join(workdir, "reach.cnmp")
    p = subprocess.run([cnmp, "train", "--dataset", "reach", "--seed", "1", "-q",
                        "--steps", "3000", "--out", model], capture_output=True, text=True,
                       timeout=600)
    if p.returncode != 0:
        print(p.stderr, file=sys.stderr)
        sys.exit(1)
    return model


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cnmp", required=True)
    ap.add_argument("--domain", type=int, default=int(os.environ.get("ROS_DOMAIN_ID", "44")))
    ap.add_argument("--repeat", type=int, default=1, metavar="N",
                    help="run every check N times in a row")
    ap.add_argument("--model", help="a model trained on the reach dataset (else trained here)")
    ap.add_argument("--workdir", help="keep the runs' CSV files here (else a temporary folder)")
    ap.add_argument("--only", choices=["push", "faults"], help="only these checks")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        workdir = a.workdir or tmp
        model = a.model or train(a.cnmp, workdir)
        # A robot's control loop and its driver run at a high priority; on
        # a loaded CI machine the fake arm's 8 ms publishing and the run's
        # ticks would otherwise stall past the 3 ticks that count as a
        # frozen stream (the runs and threads started from now on inherit
        # the niceness).
        try:
            os.nice(-10)
        except OSError as e:
            print(f"note: cannot raise the priority ({e}); the runs may stall under load")
        # After the nice: Cyclone's threads inherit it.
        dp = DomainParticipant(a.domain)
        arm = FakeArm(dp)
        for i in range(a.repeat):
            if a.repeat > 1:
                print(f"== round {i + 1} of {a.repeat}", flush=True)
            before = len(failures)
            if a.only in (None, "push"):
                test_push(a.cnmp, arm, model, workdir, a.domain, "float64-array")
                test_push(a.cnmp, arm, model, workdir, a.domain, "joint-trajectory")
                test_open_loop_push(a.cnmp, arm, model, workdir, a.domain)
            if a.only in (None, "faults"):
                test_faults(a.cnmp, arm, model, workdir, a.domain)
                test_interrupt(a.cnmp, arm, model, workdir, a.domain)
            if a.repeat > 1:
                print(f"== round {i + 1}: {'passed' if len(failures) == before else 'FAILED'}",
                      flush=True)
        arm.close()
    if failures:
        print(f"{len(failures)} check(s) failed", file=sys.stderr)
        sys.exit(1)
    print(f"all closed-loop ROS 2 checks passed ({a.repeat} round(s))")


if __name__ == "__main__":
    main()
