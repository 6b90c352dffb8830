"""Where a recorder's CPU per message goes (issue 11): ``python -m rabbit_control.recording.rt_bench``.

Each stage is timed alone, in one process, on the thread CPU clock (``time.thread_time``):

- ``publish``: a raw (CDR bytes) publication to a subscription of this process (Fast DDS
  delivers it into the reader's history in the publishing thread) -- not a recorder cost;
- ``dispatch``: rclpy's executor delivering raw messages to a callback doing nothing
  (SingleThreadedExecutor and EventsExecutor, ``spin_once`` per message);
- ``take``: the recorder's real-time loop: ``take_message(raw=True)`` until the history is empty;
- ``write``: ``BagWriter.write`` (the checked path) and ``BagWriter.append`` (the hot path);
- ``compress``: zstd of the chunks and their CRC, per message (``flush`` at the end);
- ``serialize``: ``rclpy.serialization.serialize_message`` of a message object (what an
  in-process recorder handed the composed nodes' objects would pay per message).

The messages are those of the graph (RawSensors, JointState, HybridState ...) at their real
sizes. Prints one line per stage, µs of CPU per message; ``--json FILE`` writes them.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path


def _samples():
    """(topic, type name, message object) of the graph's per-cycle topics, filled to real sizes."""
    from rabbit_msgs.msg import ContactState, GaitPhase, HybridState, HzdStatus, MotorCommand, PlantState, RawSensors
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from rabbit_runtime.topics import absolute as topics   # a recording's names
    js = JointState(name=[f"j{i}" for i in range(7)], position=[0.1] * 7, velocity=[0.2] * 7, effort=[0.3] * 7)
    return [(topics.HW_SENSORS, "rabbit_msgs/msg/RawSensors", RawSensors()),
            (topics.CLOCK, "rosgraph_msgs/msg/Clock", Clock()),
            (topics.SIM_JOINT_STATES, "sensor_msgs/msg/JointState", js),
            (topics.SIM_PLANT, "rabbit_msgs/msg/PlantState", PlantState()),
            (topics.JOINT_STATES, "sensor_msgs/msg/JointState", js),
            (topics.CONTACTS, "rabbit_msgs/msg/ContactState", ContactState()),
            (topics.STATE, "rabbit_msgs/msg/HybridState", HybridState()),
            (topics.PHASE, "rabbit_msgs/msg/GaitPhase", GaitPhase()),
            (topics.HZD_STATUS, "rabbit_msgs/msg/HzdStatus", HzdStatus()),
            (topics.HW_COMMAND, "rabbit_msgs/msg/MotorCommand", MotorCommand())]


def _per_msg(fn, n: int) -> float:
    t0 = time.thread_time()
    fn()
    return (time.thread_time() - t0) / n * 1e6


def measure(n: int = 3000) -> dict:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.experimental import EventsExecutor
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message

    from rabbit_control.recording.writer import BagWriter

    samples = _samples()
    cdr = [(t, ty, serialize_message(m)) for t, ty, m in samples]
    out: dict = {"messages": n, "cdr_bytes": {t: len(b) for t, _, b in cdr}}
    out["serialize_us"] = _per_msg(lambda: [serialize_message(samples[i % len(samples)][2]) for i in range(n)], n)

    # ---- writer ----
    with tempfile.TemporaryDirectory() as tmp:
        for label, hot in (("write_us", False), ("append_us", True)):
            w = BagWriter(Path(tmp) / f"{label}.mcap")
            for t, ty, _ in cdr:
                w.add_topic(t, ty)
            handles = [w.channel(t) for t, _, _ in cdr]
            data = [(cdr[i % len(cdr)][0], handles[i % len(cdr)], cdr[i % len(cdr)][2]) for i in range(n * 4)]
            t0 = time.thread_time()
            if hot:
                for k, (_, h, b) in enumerate(data):
                    w.append(h, b, k, k)
            else:
                for k, (t, _, b) in enumerate(data):
                    w.write(t, b, k, k)
            t1 = time.thread_time()
            w.flush()
            t2 = time.thread_time()
            w.close()
            out[label] = (t1 - t0) / len(data) * 1e6
            out[label.replace("_us", "_compress_us")] = (t2 - t1) / len(data) * 1e6

    # ---- rclpy: dispatch vs raw take ----
    rclpy.init()
    try:
        node = rclpy.create_node("rt_bench")
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=n, reliability=ReliabilityPolicy.BEST_EFFORT)
        topic, _, data = cdr[0]
        from rabbit_msgs.msg import RawSensors
        pub = node.create_publisher(RawSensors, "/rt_bench", qos)
        got = [0]
        sub = node.create_subscription(RawSensors, "/rt_bench", lambda *a: got.__setitem__(0, got[0] + 1), qos, raw=True)
        deadline = time.monotonic() + 5
        while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            time.sleep(0.05)
        out["publish_us"] = _per_msg(lambda: [pub.publish(data) for _ in range(n)], n)
        time.sleep(0.2)
        for label, ex in (("dispatch_single_us", SingleThreadedExecutor()), ("dispatch_events_us", EventsExecutor())):
            ex.add_node(node)
            got[0] = 0

            def drain():
                t_end = time.monotonic() + 10
                while got[0] < n and time.monotonic() < t_end:
                    ex.spin_once(timeout_sec=0.01)
            out[label] = _per_msg(drain, n)
            out[label.replace("_us", "_received")] = got[0]
            ex.remove_node(node)
            ex.shutdown()
            [pub.publish(data) for _ in range(n)]
            time.sleep(0.2)
        taken = [0]

        def take_all():
            take = sub.handle.take_message
            while take(RawSensors, True) is not None:
                taken[0] += 1
        out["take_us"] = _per_msg(take_all, n)
        out["take_received"] = taken[0]
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", type=int, default=3000)
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    r = measure(a.n)
    for k, v in r.items():
        print(f"{k:28s} {v:.2f}" if isinstance(v, float) else f"{k:28s} {v}")
    if a.json:
        Path(a.json).write_text(json.dumps(r, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
