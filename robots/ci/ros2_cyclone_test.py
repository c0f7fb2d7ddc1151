#!/usr/bin/env python3
"""The toolkit's ROS 2 bridge against Eclipse Cyclone DDS (the Python
`cyclonedds` package), an independent DDS implementation and the middleware
of ROS 2's rmw_cyclonedds_cpp.

The ROS 2 message types are declared here in Cyclone's IDL-dataclass form,
with the names ROS 2 gives them on the wire (`rt/<topic>`,
`<pkg>::msg::dds_::<Type>_`), XCDR1 encoding and the ROS 2 default QoS
(reliable, volatile, keep last 10). So what Cyclone reads here is what a
ROS 2 node reads.

    ros2_cyclone_test.py --cnmp PATH [--domain N] [--measure]

Checks (exit 0 when all pass):
  play    `cnmp robot play --backend ros2` sends a 200-point trajectory; a
          Cyclone subscriber checks every joint name, position, velocity
          and time_from_start against the file (velocities: central
          differences, zero at both ends, as the bridge documents).
  refuse  with the arm's state far from the first point, play exits 1 and
          nothing reaches the subscriber.
  bad     joint states with a NaN, a missing joint or arrays of the wrong
          length: play exits 1 naming the fault and sends nothing; record
          exits 1 and writes no file.
  record  a Cyclone JointState publisher at 100 Hz is recorded by
          `cnmp robot record --backend ros2`; the CSV has every message
          sent, with its stamp and joints; the node announces itself as
          /cnmp_robot_record on ros_discovery_info (what `ros2 node list`
          reads).
  action  with --fake-controller EXE (the robots crate's ros2 test binary,
          whose fake FollowJointTrajectory controller is not independent:
          same ros2-client stack), `cnmp robot play --action` end to end:
          success with feedback on stderr, a rejected and an aborted goal
          (exit 1, the controller's error string), Ctrl-C cancelling a goal.
With --measure it also times play (process start to receipt, and write to
receipt) and finds the largest JointState rate recorded without loss. With
--soak N (and --fake-controller) it runs only N back-to-back plays and N
action goals, each goal to a freshly started controller, with the default
discovery timeout; --load K keeps K busy processes running meanwhile.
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

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl import types as t
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


# --- ROS 2 message types (IDL as rosidl generates it) ------------------------

@dataclass
class Time_(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: t.int32 = 0
    nanosec: t.uint32 = 0


@dataclass
class Duration_(IdlStruct, typename="builtin_interfaces::msg::dds_::Duration_"):
    sec: t.int32 = 0
    nanosec: t.uint32 = 0


@dataclass
class Header_(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time_ = field(default_factory=Time_)
    frame_id: str = ""


@dataclass
class JointTrajectoryPoint_(IdlStruct, typename="trajectory_msgs::msg::dds_::JointTrajectoryPoint_"):
    positions: t.sequence[t.float64] = field(default_factory=list)
    velocities: t.sequence[t.float64] = field(default_factory=list)
    accelerations: t.sequence[t.float64] = field(default_factory=list)
    effort: t.sequence[t.float64] = field(default_factory=list)
    time_from_start: Duration_ = field(default_factory=Duration_)


@dataclass
class JointTrajectory_(IdlStruct, typename="trajectory_msgs::msg::dds_::JointTrajectory_"):
    header: Header_ = field(default_factory=Header_)
    joint_names: t.sequence[str] = field(default_factory=list)
    points: t.sequence[JointTrajectoryPoint_] = field(default_factory=list)


@dataclass
class JointState_(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):
    header: Header_ = field(default_factory=Header_)
    name: t.sequence[str] = field(default_factory=list)
    position: t.sequence[t.float64] = field(default_factory=list)
    velocity: t.sequence[t.float64] = field(default_factory=list)
    effort: t.sequence[t.float64] = field(default_factory=list)


# ROS 2's graph: every node announces itself here (what `ros2 node list`
# reads); Iron/Jazzy layout (16-byte gids, as the bridge's ros2-client sends).
@dataclass
class Gid_(IdlStruct, typename="rmw_dds_common::msg::dds_::Gid_"):
    data: t.array[t.uint8, 16] = field(default_factory=lambda: [0] * 16)


@dataclass
class NodeEntitiesInfo_(IdlStruct, typename="rmw_dds_common::msg::dds_::NodeEntitiesInfo_"):
    node_namespace: str = ""
    node_name: str = ""
    reader_gid_seq: t.sequence[Gid_] = field(default_factory=list)
    writer_gid_seq: t.sequence[Gid_] = field(default_factory=list)


@dataclass
class ParticipantEntitiesInfo_(IdlStruct,
                               typename="rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_"):
    gid: Gid_ = field(default_factory=Gid_)
    node_entities_info_seq: t.sequence[NodeEntitiesInfo_] = field(default_factory=list)


def graph_qos(depth=1):
    """ros_discovery_info's QoS (rmw_dds_common: reliable, transient local,
    keep last 1); a reader keeps `depth` samples."""
    return Qos(
        Policy.Reliability.Reliable(duration(milliseconds=100)),
        Policy.Durability.TransientLocal,
        Policy.History.KeepLast(depth),
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )


# ROS 2 default QoS (rmw_qos_profile_default); XCDR1 as ROS 2 writes it.
def ros_qos(depth=10):
    return Qos(
        Policy.Reliability.Reliable(duration(milliseconds=100)),
        Policy.Durability.Volatile,
        Policy.History.KeepLast(depth),
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )


UR10 = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
        "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
HOME = [0.0, -math.pi / 2, 0.0, -math.pi / 2, 0.0, 0.0]
TRAJ_TOPIC = "rt/scaled_joint_trajectory_controller/joint_trajectory"
STATE_TOPIC = "rt/joint_states"

failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


def write_traj(path, n=200, secs=4.0):
    """A smooth n-point UR10 move from home, in the recorder CSV layout."""
    rows = []
    for i in range(n):
        s = i / (n - 1)
        ms = 1000.0 * secs * s
        blend = 0.5 - 0.5 * math.cos(math.pi * s)
        q = [h + d * blend for h, d in zip(HOME, [0.3, -0.2, 0.25, 0.1, -0.15, 0.2])]
        rows.append([ms] + q)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["Time"] + UR10)
        for r in rows:
            w.writerow([repr(x) for x in r])
    return read_traj(path)


def read_traj(path):
    with open(path) as f:
        rd = csv.reader(f)
        header = next(rd)
        rows = [[float(x) for x in r] for r in rd]
    return header[1:], [r[0] / 1000.0 for r in rows], [r[1:] for r in rows]


def expected_velocities(times, pos):
    n = len(times)
    out = []
    for i in range(n):
        if i == 0 or i == n - 1:
            out.append([0.0] * len(pos[i]))
        else:
            dt = times[i + 1] - times[i - 1]
            out.append([(b - a) / dt for a, b in zip(pos[i - 1], pos[i + 1])])
    return out


class StatePublisher:
    """JointState at `rate` Hz holding `q` (the arm the bridge reads)."""

    def __init__(self, dp, q, rate=100.0, spoil=None):
        self.w = DataWriter(dp, Topic(dp, STATE_TOPIC, JointState_, qos=ros_qos()), qos=ros_qos())
        self.q, self.rate, self.stop, self.spoil = q, rate, False, spoil
        self.th = threading.Thread(target=self.run, daemon=True)
        self.th.start()

    def run(self):
        while not self.stop:
            now = time.time_ns()
            m = JointState_(
                header=Header_(stamp=Time_(sec=now // 10**9, nanosec=now % 10**9)),
                name=list(UR10), position=list(self.q), velocity=[0.0] * 6)
            if self.spoil:
                self.spoil(m)
            self.w.write(m)
            time.sleep(1.0 / self.rate)

    def close(self):
        self.stop = True
        self.th.join()
        # Delete the writer: a live one would still match later readers.
        del self.w


def run_cnmp(cnmp, args, domain, timeout=60):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    return subprocess.run([cnmp, "robot"] + args, env=env, capture_output=True,
                          text=True, timeout=timeout)


def play_once(cnmp, dp, reader, path, domain):
    """Runs play; returns (process result, received messages, t_start_ns,
    [(receipt ns, source timestamp ns)])."""
    t_start = time.time_ns()
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    proc = subprocess.Popen([cnmp, "robot", "play", "--backend", "ros2", "--robot", "ur10",
                             "--traj", path], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    got, stamps = [], []
    deadline = time.time() + 30
    exited = None
    while time.time() < deadline:
        for s in reader.take(N=10):
            # Skip the "no writers" notification when play's writer goes.
            if not s.sample_info.valid_data:
                continue
            got.append(s)
            stamps.append((time.time_ns(), s.sample_info.source_timestamp))
        if proc.poll() is not None:
            # A zero exit means the subscriber acknowledged the trajectory;
            # give what is in flight a moment either way.
            exited = exited or time.time()
            if got or time.time() - exited > 1.0:
                break
        time.sleep(0.0005)
    out, err = proc.communicate(timeout=30)
    return proc.returncode, out, err, got, t_start, stamps


def test_play(cnmp, dp, workdir, domain):
    path = os.path.join(workdir, "traj200.csv")
    names, times, pos = write_traj(path)
    topic = Topic(dp, TRAJ_TOPIC, JointTrajectory_, qos=ros_qos())
    reader = DataReader(dp, topic, qos=ros_qos())
    state = StatePublisher(dp, pos[0])
    try:
        rc, out, err, got, _, _ = play_once(cnmp, dp, reader, path, domain)
        check(rc == 0, f"play exits 0 (rc {rc}: {err.strip()})")
        check(len(got) == 1, f"subscriber got one JointTrajectory ({len(got)})")
        if got:
            m = got[0]
            check(list(m.joint_names) == UR10, f"joint names {list(m.joint_names)}")
            check(len(m.points) == len(times), f"{len(m.points)} points of {len(times)}")
            vel = expected_velocities(times, pos)
            bad_pos = bad_vel = bad_t = 0
            for i, p in enumerate(m.points):
                if list(p.positions) != pos[i]:
                    bad_pos += 1
                if any(abs(a - b) > 1e-9 for a, b in zip(p.velocities, vel[i])) or len(p.velocities) != 6:
                    bad_vel += 1
                want_ns = round((times[i] - times[0]) * 1e9)
                got_ns = p.time_from_start.sec * 10**9 + p.time_from_start.nanosec
                if abs(got_ns - want_ns) > 1:
                    bad_t += 1
            check(bad_pos == 0, f"every position equals the file's ({bad_pos} differ)")
            check(bad_vel == 0, f"every velocity is the central difference ({bad_vel} differ)")
            check(bad_t == 0, f"every time_from_start is the file's time ({bad_t} differ)")
            check(m.header.stamp.sec == 0 and m.header.stamp.nanosec == 0,
                  "header stamp zero (start now)")
        # Refusal: the arm is 0.3 rad away from the first point.
        state.q = [q + (0.3 if j == 0 else 0.0) for j, q in enumerate(pos[0])]
        time.sleep(0.2)
        rc, out, err, got, _, _ = play_once(cnmp, dp, reader, path, domain)
        check(rc == 1, f"far first point: play exits 1 (rc {rc})")
        check("unsafe" in err and err.strip().count("\n") == 0,
              f"one-line refusal: {err.strip()}")
        check(not got, "nothing sent when refused")
    finally:
        state.close()


def drop_joint(m, j):
    del m.name[j], m.position[j], m.velocity[j]


# What a faulty driver sends, and the bridge's reason for refusing it.
BAD_STATES = [
    ("NaN position", lambda m: m.position.__setitem__(2, math.nan), "position of `elbow_joint` is NaN"),
    ("missing joint", lambda m: drop_joint(m, 5), "no `wrist_3_joint`"),
    ("wrong length", lambda m: m.position.pop(), "6 joint names but 5 positions"),
]


def test_bad_states(cnmp, dp, workdir, domain):
    """A Cyclone publisher sends joint states a driver must not: play
    refuses with the reason (exit 1, one line) and sends nothing; record
    refuses too and writes no file."""
    path = os.path.join(workdir, "traj200.csv")
    names, times, pos = write_traj(path)
    topic = Topic(dp, TRAJ_TOPIC, JointTrajectory_, qos=ros_qos())
    reader = DataReader(dp, topic, qos=ros_qos())
    for what, spoil, reason in BAD_STATES:
        state = StatePublisher(dp, pos[0], spoil=spoil)
        try:
            rc, out, err, got, _, _ = play_once(cnmp, dp, reader, path, domain)
            check(rc == 1 and reason in err and "refused" in err and err.strip().count("\n") == 0,
                  f"{what}: play exits 1 naming it (rc {rc}: {err.strip()})")
            check(not got, f"{what}: nothing sent")
        finally:
            state.close()
    state = StatePublisher(dp, pos[0], spoil=BAD_STATES[0][1])
    try:
        out = os.path.join(workdir, "bad.csv")
        p = run_cnmp(cnmp, ["record", "--backend", "ros2", "--robot", "ur10", "--out", out,
                            "--duration", "1"], domain)
        check(p.returncode == 1 and BAD_STATES[0][2] in p.stderr and not os.path.exists(out),
              f"NaN position: record exits 1 naming it, no file (rc {p.returncode}: {p.stderr.strip()})")
    finally:
        state.close()


def wait_matched(writer, timeout=15.0):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if writer.get_matched_subscriptions():
            return True
        time.sleep(0.01)
    return False


def record_at(cnmp, dp, workdir, domain, rate, count, name):
    """Publishes JointStates at `rate` Hz, as a driver does, from before
    `cnmp robot record --duration count/rate` starts until it has ended;
    returns (sent [(stamp_ns, q)], rows of the CSV, process, stderr,
    achieved rate).

    The recording is a window of that stream: DDS matching is not
    symmetric (this writer may see the recorder's reader before the
    recorder's participant has matched this writer, and what a volatile
    writer sends before that never reaches the reader), so a fixed burst
    sent after the writer's match lost its first 3 to 34 states in 9 of 12
    runs with both cores busy, although the bridge dropped nothing it
    received (the states missing were the first ones)."""
    out = os.path.join(workdir, name)
    secs = count / rate
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    proc = subprocess.Popen([cnmp, "robot", "record", "--backend", "ros2", "--robot", "ur10",
                             "--out", out, "--duration", f"{secs:.6f}"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    w = DataWriter(dp, Topic(dp, STATE_TOPIC, JointState_, qos=ros_qos()), qos=ros_qos())
    sent = []
    achieved = 0.0
    try:
        if not wait_matched(w):
            proc.kill()
            return [], [], proc, "no match", 0.0
        t0 = time.perf_counter()
        base = time.time_ns()
        # Until the recorder exits (at most its window and 60 s more).
        limit = int((secs + 60.0) * rate)
        i = 0
        while i < limit and proc.poll() is None:
            target = t0 + i / rate
            while True:
                d = target - time.perf_counter()
                if d <= 0:
                    break
                if d > 0.002:
                    time.sleep(d - 0.001)
            stamp = base + round(i * 1e9 / rate)
            q = [h + 0.001 * i * (j + 1) for j, h in enumerate(HOME)]
            w.write(JointState_(header=Header_(stamp=Time_(sec=stamp // 10**9, nanosec=stamp % 10**9)),
                                name=list(UR10), position=q, velocity=[0.0] * 6))
            sent.append((stamp, q))
            i += 1
        achieved = i / (time.perf_counter() - t0) if i else 0.0
        out_s, err_s = proc.communicate(timeout=30)
    finally:
        del w
    if proc.returncode != 0:
        return sent, [], proc, err_s.strip(), achieved
    with open(out) as f:
        rd = csv.DictReader(f)
        rows = list(rd)
    return sent, rows, proc, err_s.strip(), achieved


def compare_record(sent, rows, count):
    """(lossless, what differs): the rows are consecutive states of the
    stream, each with its stamp, joints and time from the first row, and
    they span the recording's window (`count` states, within 10 %)."""
    if not rows:
        return False, "no rows"
    first = int(float(rows[0]["ROS secs"])) * 10**9 + int(float(rows[0]["ROS nsecs"]))
    start = next((k for k, (stamp, _) in enumerate(sent) if stamp == first), None)
    if start is None:
        return False, "the first row is no state that was sent"
    if start + len(rows) > len(sent):
        return False, f"{start + len(rows) - len(sent)} rows more than were sent"
    bad = 0
    for (stamp, q), r in zip(sent[start:], rows):
        if int(float(r["ROS secs"])) != stamp // 10**9 or int(float(r["ROS nsecs"])) != stamp % 10**9:
            bad += 1
            continue
        if [float(r[n]) for n in UR10] != q:
            bad += 1
            continue
        if abs(float(r["Time"]) - (stamp - first) / 1e6) > 1e-6:
            bad += 1
    if bad:
        return False, f"{bad} rows are not the states sent in order"
    if abs(len(rows) - count) > 0.1 * count:
        return False, f"{len(rows)} rows for a window of {count} states"
    return True, f"{len(rows)} consecutive states from state {start}"


def test_record(cnmp, dp, workdir, domain):
    # The graph is read after the recording ended, and a participant
    # announces again when its node goes (ros2-client's Node::drop sends
    # its participant's info without the node, as rmw does): with the
    # topic's depth of 1 the reader kept only that last sample whenever it
    # arrived before the process exited, an empty node list although the
    # node had been announced (the Cyclone stage failed so once). So keep
    # every sample and ask whether the node was announced while it ran.
    graph = DataReader(dp, Topic(dp, "ros_discovery_info", ParticipantEntitiesInfo_,
                                 qos=graph_qos()), qos=graph_qos(depth=100))
    sent, rows, proc, err, achieved = record_at(cnmp, dp, workdir, domain, 100.0, 300, "rec100.csv")
    nodes = set()
    for smp in graph.take(N=100):
        if smp.sample_info.valid_data:
            for n in smp.node_entities_info_seq:
                nodes.add((n.node_namespace, n.node_name, len(n.reader_gid_seq) > 0))
    check(("/", "cnmp_robot_record", True) in nodes,
          f"ros_discovery_info announces node /cnmp_robot_record with its readers ({sorted(nodes)})")
    check(proc.returncode == 0, f"record exits 0 ({err})")
    ok, what = compare_record(sent, rows, 300)
    check(ok, f"the CSV holds a window of the stream with no state lost ({what}; "
              f"published at {achieved:.0f} Hz)")


ACTION = "/scaled_joint_trajectory_controller/follow_joint_trajectory"
# Discovery of the fake action server took over 10 s in 1 of ~24 runs on a
# loaded two-core machine (never with 40 s in 32 runs): allow 30 s here.
EXTRA = os.environ.get("CNMP_PLAY_EXTRA", "--discovery-timeout 30").split()


def test_action(cnmp, fake, workdir, domain):
    """`cnmp robot play --action` against the fake controller (a child
    process over the same ros2-client stack as the bridge: not independent)."""
    short = os.path.join(workdir, "short.csv")
    write_traj(short, n=50, secs=1.0)
    long = os.path.join(workdir, "long.csv")
    write_traj(long, n=200, secs=10.0)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))

    def controller(mode):
        return subprocess.Popen([fake, "--exact", "fake_controller_child", "--nocapture"],
                                env=dict(env, CNMP_ROS2_FAKE_CONTROLLER=f"{mode}:{domain}"),
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def play(path, interrupt_after=None):
        p = subprocess.Popen([cnmp, "robot", "play", "--backend", "ros2", "--robot", "ur10",
                              "--traj", path, "--action", ACTION] + EXTRA, env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if interrupt_after is not None:
            # Interrupt once the goal runs (the first feedback line).
            t0 = time.time()
            line, seen = "", ""
            while time.time() - t0 < 20 and "feedback" not in line:
                line = p.stderr.readline()
                seen += line
                if not line and p.poll() is not None:
                    break
            time.sleep(interrupt_after)
            p.send_signal(signal.SIGINT)
            out, err = p.communicate(timeout=60)
            return p.returncode, out, seen + err
        out, err = p.communicate(timeout=60)
        return p.returncode, out, err

    for mode, path, want_rc, want in [
        ("succeed", short, 0, "succeeded"),
        ("reject", short, 1, "goal rejected"),
        ("abort", short, 1, "shoulder_lift_joint off the path by 0.2 rad"),
    ]:
        c = controller(mode)
        try:
            t0 = time.time()
            rc, out, err = play(path)
            took = time.time() - t0
        finally:
            c.kill()
            c.wait()
        text = out + err
        check(rc == want_rc and want in text, f"action {mode}: exit {rc} after {took:.1f} s, "
                                             f"{want!r} in output "
                                             f"({(err.strip().splitlines() or [''])[-1]})")
        if mode == "succeed":
            check(err.count("feedback:") >= 1, f"action succeed: feedback on stderr "
                                               f"({err.count('feedback:')} lines)")
            check(out.strip() != "" and "feedback" not in out, "action succeed: stdout clean")
        else:
            last = err.strip().splitlines()[-1] if err.strip() else ""
            check(last.startswith("error:") and "feedback" not in last,
                  f"action {mode}: one-line error last on stderr")
    c = controller("succeed")
    try:
        t0 = time.time()
        rc, out, err = play(long, interrupt_after=0.5)
        took = time.time() - t0
    finally:
        c.kill()
        c.wait()
    check(rc == 1 and "goal cancelled" in err and took < 8,
          f"action Ctrl-C: exit {rc} after {took:.1f} s of a 10 s goal, "
          f"'goal cancelled' ({(err.strip().splitlines() or [''])[-1]})")


def measure(cnmp, dp, workdir, domain):
    path = os.path.join(workdir, "traj200.csv")
    names, times, pos = write_traj(path)
    topic = Topic(dp, TRAJ_TOPIC, JointTrajectory_, qos=ros_qos())
    reader = DataReader(dp, topic, qos=ros_qos())
    state = StatePublisher(dp, pos[0])
    e2e, wire = [], []
    try:
        for _ in range(10):
            rc, out, err, got, t_start, stamps = play_once(cnmp, dp, reader, path, domain)
            if rc == 0 and stamps:
                e2e.append((stamps[0][0] - t_start) / 1e6)
                wire.append((stamps[0][0] - stamps[0][1]) / 1e6)
            else:
                print(f"MEASURE play failed: rc {rc}, {len(got)} received: {err.strip()}")
    finally:
        state.close()
    e2e.sort()
    wire.sort()
    if not e2e:
        check(False, "measure: no play reached the subscriber")
        return
    print(f"MEASURE play 200 points: process start -> receipt median {e2e[len(e2e)//2]:.1f} ms "
          f"(min {e2e[0]:.1f}, max {e2e[-1]:.1f}, n={len(e2e)})")
    print(f"MEASURE play 200 points: DDS write -> receipt median {wire[len(wire)//2]:.2f} ms "
          f"(min {wire[0]:.2f}, max {wire[-1]:.2f})")
    best = None
    for rate in [100, 250, 500, 1000, 2000, 4000, 8000, 16000, 32000]:
        count = int(rate * 3)
        sent, rows, proc, err, achieved = record_at(cnmp, dp, workdir, domain, float(rate),
                                                    count, f"rec{rate}.csv")
        ok, what = compare_record(sent, rows, count)
        print(f"MEASURE record {rate} Hz asked, {achieved:.0f} Hz sent: {len(sent)} sent, "
              f"{len(rows)} recorded, lossless={ok} ({what})")
        if ok:
            best = f"{achieved:.0f} Hz (asked {rate} Hz)"
        else:
            break
    print(f"MEASURE largest lossless JointState rate: {best}")


def busy_loops(n):
    """`n` processes that spin a core each (a stress-like load)."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]


def soak(cnmp, fake, dp, workdir, domain, n):
    """`n` back-to-back plays to a Cyclone subscriber, then `n` action goals,
    each to a fake controller started for it (a fresh participant on both
    sides every time), all with the default 10 s discovery timeout. Prints
    the failures and the spread of the times."""
    path = os.path.join(workdir, "soak.csv")
    names, times, pos = write_traj(path, n=50, secs=0.5)
    topic = Topic(dp, TRAJ_TOPIC, JointTrajectory_, qos=ros_qos())
    reader = DataReader(dp, topic, qos=ros_qos())
    state = StatePublisher(dp, pos[0])
    took, failed = [], []
    try:
        for i in range(n):
            t0 = time.time()
            rc, out, err, got, _, _ = play_once(cnmp, dp, reader, path, domain)
            took.append(time.time() - t0)
            if rc != 0 or len(got) != 1:
                failed.append(f"play {i}: rc {rc}, {len(got)} received: {err.strip()}")
                print("SOAK FAIL " + failed[-1], flush=True)
    finally:
        state.close()
    report("play", n, took, failed)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain + 1))
    took, failed = [], []
    for i in range(n):
        c = subprocess.Popen([fake, "--exact", "fake_controller_child", "--nocapture"],
                             env=dict(env, CNMP_ROS2_FAKE_CONTROLLER=f"succeed:{domain + 1}"),
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            t0 = time.time()
            p = subprocess.run([cnmp, "robot", "play", "--backend", "ros2", "--robot", "ur10",
                                "--traj", path, "--action", ACTION], env=env,
                               capture_output=True, text=True, timeout=120)
            took.append(time.time() - t0)
            if p.returncode != 0 or "succeeded" not in p.stdout:
                failed.append(f"goal {i}: rc {p.returncode}: {p.stderr.strip().splitlines()[-1:]}")
                print("SOAK FAIL " + failed[-1], flush=True)
        finally:
            c.kill()
            c.wait()
    report("action goal", n, took, failed)
    check(not failed, "soak: no failure")


def report(what, n, took, failed):
    took = sorted(took)
    print(f"SOAK {what}: {n - len(failed)} of {n} succeeded; seconds per {what}: median "
          f"{took[len(took) // 2]:.2f}, 95th {took[int(0.95 * (len(took) - 1))]:.2f}, "
          f"max {took[-1]:.2f}", flush=True)
    check(not failed, f"soak {what}: {len(failed)} failures")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cnmp", required=True)
    ap.add_argument("--domain", type=int, default=int(os.environ.get("ROS_DOMAIN_ID", "42")))
    ap.add_argument("--measure", action="store_true")
    ap.add_argument("--fake-controller", help="the robots ros2 test binary (fake action server)")
    ap.add_argument("--soak", type=int, metavar="N",
                    help="only N back-to-back plays and N action goals (needs --fake-controller)")
    ap.add_argument("--load", type=int, default=0, metavar="K",
                    help="with --soak, K busy processes meanwhile (K = cores: all busy)")
    a = ap.parse_args()
    dp = DomainParticipant(a.domain)
    if a.soak:
        loops = busy_loops(a.load)
        try:
            with tempfile.TemporaryDirectory() as workdir:
                soak(a.cnmp, a.fake_controller, dp, workdir, a.domain, a.soak)
        finally:
            for p in loops:
                p.kill()
                p.wait()
        sys.exit(1 if failures else 0)
    with tempfile.TemporaryDirectory() as workdir:
        test_play(a.cnmp, dp, workdir, a.domain)
        test_record(a.cnmp, dp, workdir, a.domain)
        test_bad_states(a.cnmp, dp, workdir, a.domain)
        if a.fake_controller:
            test_action(a.cnmp, a.fake_controller, workdir, a.domain + 1)
        if a.measure:
            measure(a.cnmp, dp, workdir, a.domain)
    if failures:
        print(f"{len(failures)} check(s) failed", file=sys.stderr)
        sys.exit(1)
    print("all Cyclone DDS checks passed")


if __name__ == "__main__":
    main()
