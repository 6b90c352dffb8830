"""Replay of recordings: the replayer node, `rabbit replay` playback, and `rabbit replay --verify`.

Graph tests (pytest.mark.graph) start ROS processes, each in a ROS domain of its own; the
verification tests share one short recorded walk (rabbit walk --steps 4 --start orbit
--container composed --record). The Playback / VerifyPlan / CycleCollector cores are tested
directly, without ROS.
"""
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest
from rclpy.serialization import deserialize_message, serialize_message

from rabbit_control.errors import RecordingError
from rabbit_runtime.network import local_graph_environment
from rabbit_control.graph.domain import allocate_domain_id
from rabbit_control.graph.processes import resolve_executable
from rabbit_control.recording.plan import CycleCollector, VerifyPlan
from rabbit_control.recording.playback import Playback, parse_remaps, rclpy_qos_settings
from rabbit_control.recording.qos import QosProfile
from rabbit_control.recording.reader import BagReader
from rabbit_control.recording.verify import OUTPUT_TOPICS, cycle_of
from rabbit_control.recording.writer import BagWriter

DEEP = QosProfile(history="keep_last", depth=1000)


# ---- helpers -------------------------------------------------------------------------------
def _rabbit(args, *, env=None, cwd=None, timeout=180):
    """The `rabbit` command as a user runs it: (exit status, stdout, stderr)."""
    p = subprocess.run([resolve_executable("rabbit_control", "rabbit"), *args], capture_output=True, text=True,
                       env=env, cwd=cwd, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def _small_bag(path, n=40, period_ns=1_000_000):
    """/a String, /b MotorCommand, /clock: n each, log times period_ns apart. Returns {topic: [cdr]}."""
    from rabbit_msgs.msg import MotorCommand
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String
    sent = {"/a": [], "/b": [], "/clock": []}
    with BagWriter(path) as w:
        w.add_topic("/a", "std_msgs/msg/String", DEEP)
        w.add_topic("/b", "rabbit_msgs/msg/MotorCommand", DEEP)
        w.add_topic("/clock", "rosgraph_msgs/msg/Clock", DEEP)
        for k in range(n):
            t = 5_000_000_000 + k * period_ns
            clk = Clock()
            clk.clock.sec, clk.clock.nanosec = divmod(t, 1_000_000_000)
            cmd = MotorCommand(cycle=k)
            cmd.effort[:] = [k * 0.5, -1.0 / (k + 1), 0.0, -0.0]
            for topic, msg in (("/clock", clk), ("/a", String(data=f"message {k} ✓")), ("/b", cmd)):
                data = serialize_message(msg)
                w.write(topic, data, t, t)
                sent[topic].append(data)
    return sent


class _Listener:
    """A raw subscriber in its own rclpy context (the test's side of the graph)."""

    def __init__(self, domain, topics):
        import rclpy
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rabbit_control.nodes.recorder import message_class
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node("replay_listener", context=self.ctx)
        self.got = {t: [] for t in topics}
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        for t, type_name in topics.items():
            self.node.create_subscription(message_class(type_name), t, lambda d, t=t: self.got[t].append(bytes(d)),
                                          qos, raw=True)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)

    def spin_until(self, done, timeout_s=30.0):
        deadline = time.monotonic() + timeout_s
        while not done() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)
        return done()

    def close(self):
        import rclpy
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def _replayer(bag, domain, log, **params):
    """`ros2 run rabbit_control replayer --ros-args -p bag:=... -p k:=v ...` (lists of strings quoted, as a
    shell user must quote them: `-p "remap:=['/a:=/x']"`)."""
    from rabbit_control.graph.processes import ros_args
    env = local_graph_environment(dict(os.environ, ROS_DOMAIN_ID=str(domain)))
    lists = {k: v for k, v in params.items() if isinstance(v, list)}
    args = ros_args(params={"bag": str(bag), **{k: v for k, v in params.items() if k not in lists}})
    for k, v in lists.items():
        args += ["-p", f"{k}:=[" + ",".join(f"'{x}'" for x in v) + "]"]
    argv = [resolve_executable("rabbit_control", "replayer"), *args]
    return subprocess.Popen(argv, stdout=open(log, "wb"), stderr=subprocess.STDOUT, env=env, start_new_session=True)


def _on_the_wire(cdrs):
    """What a raw subscriber receives for raw-published CDR: rmw_fastrtps pads a serialized publication
    to a multiple of 4 bytes with zeros (a message recorded off the wire already is; the walk's are)."""
    return [b + b"\0" * (-len(b) % 4) for b in cdrs]


def _stop(proc, timeout=10):
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
    try:
        return proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        raise


# ---- Playback core (no ROS) ----------------------------------------------------------------
def test_schedule_follows_log_times_scaled_by_the_rate(tmp_path):
    sent = _small_bag(tmp_path / "s.mcap", n=5, period_ns=10_000_000)
    r = BagReader(tmp_path / "s.mcap")
    items = list(Playback(r, rate=2.0).schedule())
    assert [i.data for i in items if i.topic == "/a"] == sent["/a"]
    assert [round(i.due_s, 9) for i in items if i.topic == "/a"] == [0.0, 0.005, 0.01, 0.015, 0.02]
    assert {i.due_s for i in Playback(r, fast=True).schedule()} == {0.0}


def test_selection_remap_and_clock_modes(tmp_path):
    sent = _small_bag(tmp_path / "s.mcap", n=4)
    r = BagReader(tmp_path / "s.mcap")
    pb = Playback(r, topics=["/a"], remap=["/a:=/x"])   # /clock from the bag comes along
    assert pb.publishes == {"/x": "std_msgs/msg/String", "/clock": "rosgraph_msgs/msg/Clock"}
    items = list(pb.schedule())
    assert [i.data for i in items if i.topic == "/x"] == sent["/a"]
    assert [i.data for i in items if i.topic == "/clock"] == sent["/clock"]
    gen = list(Playback(r, topics=["/b"], clock="log_time").schedule())
    assert [i.generated_clock for i in gen] == [True, False] * 4        # one clock per new log time
    assert [i.log_time_ns for i in gen if i.generated_clock] == [5_000_000_000 + k * 1_000_000 for k in range(4)]
    assert "/clock" not in {i.topic for i in Playback(r, clock="none").schedule()}


def test_bad_playback_requests_are_clear_errors(tmp_path):
    _small_bag(tmp_path / "s.mcap", n=2)
    r = BagReader(tmp_path / "s.mcap")
    with pytest.raises(RecordingError, match="no topic /nope in the recording"):
        Playback(r, topics=["/nope"])
    with pytest.raises(RecordingError, match="OLD:=NEW"):
        parse_remaps(["/a=/x"])
    with pytest.raises(RecordingError, match=r"and /a \(std_msgs/msg/String\) would both be published on /a"):
        Playback(r, remap=["/b:=/a"])
    with pytest.raises(RecordingError, match="rate must be a positive"):
        Playback(r, rate=0.0)


def test_publisher_qos_follows_the_recorded_offers():
    latched = QosProfile.offered(durability="transient_local")
    assert rclpy_qos_settings([latched]) == ("reliable", "transient_local", 1)
    assert rclpy_qos_settings([QosProfile.offered(), QosProfile.offered("best_effort")]) == \
        ("best_effort", "volatile", 1000)
    assert rclpy_qos_settings([DEEP]) == ("reliable", "volatile", 1000)


# ---- VerifyPlan and CycleCollector (no ROS) -----------------------------------------------
def _graph_bag(path, cycles, *, params=True, sensor_cycles=None, duplicate=None):
    """A bag with the rabbit_graph record, sensors and every output topic for ``cycles``."""
    import json
    from rabbit_msgs.msg import ContactState, GaitPhase, HybridState, HzdStatus, MotorCommand, RawSensors
    from sensor_msgs.msg import JointState
    from rabbit_control.graph.bringup import CONTROL_NODES, GRAPH_METADATA
    from rabbit_runtime.topics import absolute   # a bag stores the names of the default namespace
    types = {"/rabbit/joint_states": JointState, "/rabbit/contacts": ContactState, "/rabbit/state": HybridState,
             "/rabbit/phase": GaitPhase, "/rabbit/hzd/status": HzdStatus, "/rabbit/hw/command": MotorCommand}
    with BagWriter(path) as w:
        if params:
            w.add_metadata(GRAPH_METADATA, {"node_parameters": json.dumps({n: {} for n in CONTROL_NODES}),
                                            "container": "composed"})
        for t in ["/rabbit/hw/sensors", *types]:
            w.add_topic(t, absolute.RECORDED[t])
        for k in (sensor_cycles if sensor_cycles is not None else cycles):
            w.write("/rabbit/hw/sensors", serialize_message(RawSensors(cycle=k)), k * 1_500_000, 0)
        for k in cycles:
            for t, cls in types.items():
                m = cls() if cls is JointState else cls(cycle=k)
                m.header.stamp.sec, m.header.stamp.nanosec = divmod(k * 1_500_000, 1_000_000_000)
                w.write(t, serialize_message(m), k * 1_500_000, 0)
                if duplicate == (t, k):
                    w.write(t, serialize_message(m), k * 1_500_000, 0)
    return path


def _plan(path, recover=False):
    from rabbit_control.nodes.recorder import message_class
    r = BagReader(path, recover=recover)
    return VerifyPlan.from_reader(r, lambda t, d: cycle_of(deserialize_message(d, message_class(r.topics[t].type_name))))


def test_plan_covers_the_cycles_every_stream_holds(tmp_path):
    plan = _plan(_graph_bag(tmp_path / "g.mcap", range(0, 10), sensor_cycles=range(0, 12),
                            duplicate=("/rabbit/state", 4)))
    assert (plan.first_cycle, plan.last_cycle) == (0, 9)
    assert sorted(plan.sensors) == list(range(10)) and all(sorted(c) == list(range(10)) for c in plan.outputs.values())


def test_plan_refuses_what_cannot_be_re_produced(tmp_path):
    with pytest.raises(RecordingError, match="no parameter record of the control nodes"):
        _plan(_graph_bag(tmp_path / "a.mcap", range(3), params=False))
    with pytest.raises(RecordingError, match="start at cycle 2, not 0"):
        _plan(_graph_bag(tmp_path / "b.mcap", range(2, 5)))
    with pytest.raises(RecordingError, match="misses cycle 3"):
        _plan(_graph_bag(tmp_path / "c.mcap", range(6), sensor_cycles=[0, 1, 2, 4, 5]))


def test_collector_reports_the_chain_first_divergence_whatever_the_arrival_order(tmp_path):
    from rabbit_msgs.msg import HybridState, MotorCommand
    from rabbit_control.nodes.recorder import message_class
    plan = _plan(_graph_bag(tmp_path / "g.mcap", range(3)))

    def decode(t, d):
        return deserialize_message(d, message_class(plan.types[t]))
    col = CycleCollector(plan, OUTPUT_TOPICS, decode)
    for t in reversed(OUTPUT_TOPICS):       # the command first, as if DDS delivered it first
        data = plan.outputs[t][0]
        if t == "/rabbit/hw/command":
            data = serialize_message(MotorCommand(cycle=0, mode=3))
        if t == "/rabbit/state":
            data = serialize_message(HybridState(cycle=0, sigma=1.5))
        col.on_output(t, 0, data)
        col.on_output(t, 0, data)           # an answer to a re-published sample: dropped
    assert col.complete(0)
    d = col.flush(0)
    assert (d.topic, d.cycle, d.field, d.recorded, d.produced) == ("/rabbit/state", 0, "sigma", 0.0, 1.5)
    col2 = CycleCollector(plan, OUTPUT_TOPICS, decode)
    for t in OUTPUT_TOPICS[:-1]:
        col2.on_output(t, 1, plan.outputs[t][1])
    d = col2.flush(1)      # the command never came
    assert (d.topic, d.cycle, d.reason) == ("/rabbit/hw/command", 1, "not re-produced (the fresh graph stopped answering)")


# ---- the replayer node (ros2 run rabbit_control replayer) -----------------------------------
@pytest.mark.graph
def test_replayer_publishes_the_recorded_bytes_in_order_selected_and_remapped(tmp_path, ros_domain):
    sent = _small_bag(tmp_path / "s.mcap")
    lis = _Listener(ros_domain, {"/x": "std_msgs/msg/String", "/a": "std_msgs/msg/String",
                                 "/b": "rabbit_msgs/msg/MotorCommand", "/clock": "rosgraph_msgs/msg/Clock"})
    proc = _replayer(tmp_path / "s.mcap", ros_domain, tmp_path / "replayer.log", as_fast_as_possible=True,
                     topics=["/a", "/b"], remap=["/a:=/x"], wait_for_subscribers=True)
    try:
        ok = lis.spin_until(lambda: all(len(lis.got[t]) >= 40 for t in ("/x", "/b", "/clock")))
        rc = proc.wait(timeout=30)
        lis.spin_until(lambda: False, timeout_s=0.3)   # anything extra would arrive now
    finally:
        _stop(proc)
        lis.close()
    assert ok, (tmp_path / "replayer.log").read_text()
    assert rc == 0
    assert lis.got["/x"] == _on_the_wire(sent["/a"])   # byte-equal, in order, on the remapped name
    assert lis.got["/b"] == _on_the_wire(sent["/b"])
    assert lis.got["/clock"] == _on_the_wire(sent["/clock"])   # /clock from the bag
    assert lis.got["/a"] == []


@pytest.mark.graph
def test_replayer_loops_until_stopped(tmp_path, ros_domain):
    sent = _small_bag(tmp_path / "s.mcap", n=20)
    lis = _Listener(ros_domain, {"/a": "std_msgs/msg/String"})
    proc = _replayer(tmp_path / "s.mcap", ros_domain, tmp_path / "replayer.log", loop=True, topics=["/a"],
                     clock="none", wait_for_subscribers=True, rate=1.0)
    try:
        ok = lis.spin_until(lambda: len(lis.got["/a"]) >= 60)
        assert proc.poll() is None, "a looping replayer ends only when stopped"
    finally:
        rc = _stop(proc)
        lis.close()
    assert ok, (tmp_path / "replayer.log").read_text()
    got = lis.got["/a"]
    assert got[:60] == _on_the_wire(sent["/a"]) * 3
    assert rc == 0


# ---- rabbit replay --verify on a recorded walk ----------------------------------------------
@pytest.fixture(scope="module")
def walk_bag(tmp_path_factory):
    """A short recorded walk (4 steps from the orbit, composed control nodes) and its directory."""
    d = tmp_path_factory.mktemp("walk")
    with allocate_domain_id() as domain:
        env = local_graph_environment(dict(os.environ, ROS_DOMAIN_ID=str(domain)))
        rc, out, err = _rabbit(["walk", "--steps", "4", "--start", "orbit", "--container", "composed", "-q",
                                "--record", str(d / "walk.mcap"), "--log-dir", str(d / "logs")], env=env, cwd=d)
    assert rc == 0, out + err
    return d / "walk.mcap"


def _copy(src, dst, *, drop=(), alter=None):
    """Copy a recording (metadata records, topics, messages) message by message; ``drop``: topics whose
    messages are left out; ``alter(topic, cdr) -> cdr``."""
    r = BagReader(src)
    with BagWriter(dst) as w:
        for name, data in r.metadata.items():
            if name != "rosbag2":
                w.add_metadata(name, data)
        for t in r.topics.values():
            w.add_topic(t.name, t.type_name, t.qos_profiles, topic_type_hash=t.type_hash)
        for m in r.messages():
            if m.topic not in drop:
                w.write(m.topic, alter(m.topic, m.data) if alter else m.data, m.log_time_ns, m.publish_time_ns)


def _altered_copy(src, dst, cycle, index, delta):
    """A copy of ``src`` with effort[index] of the /rabbit/hw/command of ``cycle`` changed by ``delta``."""
    from rabbit_msgs.msg import MotorCommand
    seen = {}

    def alter(topic, data):
        if topic == "/rabbit/hw/command":
            c = deserialize_message(data, MotorCommand)
            if c.cycle == cycle:
                seen["old"] = float(c.effort[index])
                c.effort[index] = seen["new"] = seen["old"] + delta
                return serialize_message(c)
        return data
    _copy(src, dst, alter=alter)
    assert seen, f"no command of cycle {cycle} in {src}"
    return seen["old"], seen["new"]


@pytest.mark.graph
def test_verify_passes_on_a_fresh_recording(walk_bag, tmp_path):
    rc, out, err = _rabbit(["replay", str(walk_bag), "--verify"], cwd=tmp_path)
    assert rc == 0, out + err
    assert "every output message re-produced identically" in out
    m = re.search(r"cycles 0\.\.(\d+) .*?(\d+) messages compared", out, re.S)
    assert m and int(m.group(1)) > 1000, out      # the whole walk (about 2.2 s of sim time), not a stub
    assert int(m.group(2)) == len(OUTPUT_TOPICS) * (int(m.group(1)) + 1)
    # progress off a terminal (a pipe): plain lines on stderr, total = the bag's cycles, no carriage return
    n = int(m.group(1)) + 1
    assert "\r" not in err and "\x1b" not in err, err
    assert re.search(rf"^verify: 1/{n} cycles \(0 %\), .* cycles/s, ETA ", err, re.M), err
    assert re.search(rf"^verify: {n}/{n} cycles \(100 %\), .* cycles/s, ETA 0 s$", err, re.M), err
    assert "ETA" not in out, out                 # stdout: the notes and the verdict only


@pytest.mark.graph
def test_verify_quiet_prints_no_progress_and_still_the_verdict(walk_bag, tmp_path):
    rc, out, err = _rabbit(["replay", str(walk_bag), "--verify", "-q"], cwd=tmp_path)
    assert rc == 0, out + err
    assert out == f"verify: {walk_bag}: every output message re-produced identically\n", out
    assert "verify:" not in err and "ETA" not in err, err


@pytest.mark.graph
def test_verify_names_the_one_altered_command(walk_bag, tmp_path):
    old, new = _altered_copy(walk_bag, tmp_path / "altered.mcap", cycle=300, index=2, delta=0.25)
    rc, out, err = _rabbit(["replay", str(tmp_path / "altered.mcap"), "--verify"], cwd=tmp_path)
    assert rc == 1, out + err
    line = next(x for x in out.splitlines() if "first divergence" in x)
    assert "topic /rabbit/hw/command, cycle 300, field effort[2]: value differs" in line
    assert f"recorded {new!r}" in line and f"produced {old!r}" in line


@pytest.mark.graph
def test_a_truncated_recording_is_a_clear_error_and_its_prefix_still_verifies_and_plays(walk_bag, tmp_path):
    cut = tmp_path / "cut.mcap"
    data = walk_bag.read_bytes()
    cut.write_bytes(data[: int(len(data) * 0.55)])
    rc, out, err = _rabbit(["replay", str(cut), "--verify"], cwd=tmp_path)
    assert rc == 2 and "truncated" in err and f"{cut}: at byte" in err, out + err
    rc, out, err = _rabbit(["replay", str(cut), "--verify", "--recover"], cwd=tmp_path)
    assert rc == 0, out + err
    assert "damaged recording" in out
    last = int(re.search(r"cycles 0\.\.(\d+)", out).group(1))
    from rabbit_msgs.msg import RawSensors
    full = max(cycle_of(deserialize_message(m.data, RawSensors)) for m in BagReader(walk_bag).messages(["/rabbit/hw/sensors"]))
    assert 100 < last < full, (last, full)
    # The readable prefix plays too: every command it holds is published.
    prefix = BagReader(cut, recover=True).topics["/rabbit/hw/command"].message_count
    with allocate_domain_id() as domain:
        env = local_graph_environment(dict(os.environ, ROS_DOMAIN_ID=str(domain)))
        rc, out, err = _rabbit(["replay", str(cut), "--recover", "--as-fast-as-possible", "--topics",
                                "/rabbit/hw/command", "--clock", "none"], env=env, cwd=tmp_path)
    assert rc == 0, out + err
    assert f"published {prefix} messages on 1 topics" in out


@pytest.mark.graph
def test_a_gait_switch_sent_during_the_run_is_replayed(tmp_path):
    """The SwitchGait call of `rabbit walk --switch` is recorded only as its /rabbit/cmd/gait: verify re-issues
    it to the fresh controller. Without it (the message dropped from a copy) the re-run diverges."""
    bag = tmp_path / "switch.mcap"
    with allocate_domain_id() as domain:
        env = local_graph_environment(dict(os.environ, ROS_DOMAIN_ID=str(domain)))
        rc, out, err = _rabbit(["walk", "--steps", "4", "--start", "orbit", "--container", "composed", "-q",
                                "--switch", "1:walk_1p00", "--record", str(bag), "--log-dir", str(tmp_path / "logs")],
                               env=env, cwd=tmp_path)
    assert rc == 0, out + err
    assert BagReader(bag).topics["/rabbit/cmd/gait"].message_count == 1
    rc, out, err = _rabbit(["replay", str(bag), "--verify"], cwd=tmp_path)
    assert rc == 0, out + err
    assert re.search(r"input /rabbit/cmd/gait 'walk_1p00' replayed before cycle \d+", out), out
    _copy(bag, tmp_path / "no_switch.mcap", drop=("/rabbit/cmd/gait",))
    rc, out, err = _rabbit(["replay", str(tmp_path / "no_switch.mcap"), "--verify"], cwd=tmp_path)
    assert rc == 1 and "first divergence" in out, out + err


@pytest.mark.graph
def test_a_recording_made_before_the_runtime_package_is_re_produced_bit_for_bit(tmp_path):
    """The fixture was recorded by the code before rabbit_runtime and the one configuration path
    (commit 6095413: `rabbit walk --steps 2 --record`, push start, processes, lockstep). Verify feeds
    its sensor samples to today's nodes, started from its legacy parameter record, and compares every
    message they produce with the recorded ones, floats by their bits: the refactor changed no number.

    Bits are compared on one numeric platform only (tests/numeric_platform.py: numpy's SIMD level and
    the OpenBLAS core, which order and fuse the multiply-adds differently: the driver's cycle-2 velocity
    slope of constant positions is an FMA's rounding error, 1.0489725179265075e-14, under OpenBLAS's
    SkylakeX core of the AVX-512 recording, exactly 0.0 under the Haswell core of an AVX2 machine), so
    each platform has its own recording, tests/fixtures/walk_2steps_pre_runtime.<platform>.mcap. None
    for this machine's platform is a failure naming it; record one (tests/fixtures/README) with
        bash tests/fixtures/record_pre_runtime.sh"""
    from numeric_platform import pre_runtime_fixture
    fixture = pre_runtime_fixture()
    samples = BagReader(fixture).topics["/rabbit/hw/sensors"].message_count
    assert samples > 1000, f"{fixture.name}: {samples} sensor samples, not a 2-step walk"
    out = subprocess.run(["rabbit", "replay", str(fixture), "--verify"], capture_output=True, text=True,
                         timeout=600, cwd=tmp_path)   # its logs under tmp_path/out/logs
    assert out.returncode == 0, out.stdout + out.stderr
    assert "every output message re-produced identically" in out.stdout
    assert f"cycles 0..{samples - 1} ({samples} samples)" in out.stdout


def test_the_numeric_platform_is_read_at_run_time():
    """The fixture's platform name comes from what the libraries chose on this CPU, not from how they were
    built: numpy's SIMD features and the core OpenBLAS loaded (OPENBLAS_CORETYPE overrides its choice)."""
    import platform as host
    import sys
    from numeric_platform import RECORD_COMMAND, numeric_platform
    name = numeric_platform()
    assert not name.endswith("-unknown-blas"), f"{name}: numpy's bundled OpenBLAS core could not be read"
    assert re.fullmatch(r"[a-z0-9_]+-(avx512|avx2|sse|sve|asimd|baseline)-[a-z0-9_]+", name), name
    assert (Path(__file__).parent.parent / RECORD_COMMAND.split()[-1]).is_file()
    if host.machine().lower() in ("x86_64", "amd64"):   # numpy's x86 baseline (SSE4.2) runs the Nehalem core
        out = subprocess.run([sys.executable, "-c", "import numeric_platform as n; print(n.numeric_platform())"],
                             capture_output=True, text=True, timeout=60, cwd=Path(__file__).parent,
                             env=dict(os.environ, OPENBLAS_CORETYPE="Nehalem"))
        assert out.returncode == 0, out.stderr
        assert out.stdout.strip() == name.rsplit("-", 1)[0] + "-nehalem", (name, out.stdout)


def test_a_bag_damaged_in_the_middle_verifies_up_to_the_first_lost_sample(walk_bag, tmp_path):
    """--recover keeps every intact chunk, but the nodes' state after a lost sensor sample is
    unknown: verify re-produces the run up to the sample before the first one lost, bit for bit,
    and says the rest is not verified (the recorder is not blamed)."""
    from mcap.reader import make_reader
    bag = walk_bag
    raw = bag.read_bytes()
    with open(bag, "rb") as f:
        chunks = sorted(make_reader(f).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)
    assert len(chunks) >= 3
    hit = chunks[len(chunks) // 2]
    data = bytearray(raw)
    at = hit.chunk_start_offset + hit.chunk_length // 2
    data[at:at + 64] = b"\x5a" * 64
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    rc, out, err = _rabbit(["replay", str(damaged), "--verify"], cwd=tmp_path)
    assert rc != 0 and f"byte {hit.chunk_start_offset}" in out + err
    rc, out, err = _rabbit(["replay", str(damaged), "--verify", "--recover"], cwd=tmp_path)
    assert rc == 0, out + err
    m = re.search(r"cycles 0\.\.(\d+) \((\d+) samples\)", out)
    assert m, out
    whole = BagReader(bag).topics["/rabbit/hw/sensors"].message_count
    assert 0 < int(m.group(2)) < whole, "verified the part before the damage only"
    assert "every output message re-produced identically" in out
    assert "recorder lost samples" not in out + err
