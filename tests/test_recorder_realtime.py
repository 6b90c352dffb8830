"""Issue 11: the recorder in a real-time run (composed, 10 s of sim time at most).

How many messages a separate-process recorder loses in real time depends on the CPU this
shared VM gives it, so the loss is a benchmark figure (docs/PERFORMANCE.md, "Recording in
real time (issue 11)"), not a pass/fail here. What is checked is the accounting: per
per-cycle topic, what was published (each node's own count of its publications, the bridge's
in its final counters) = what was recorded + what the summary calls lost; the counts the recorder
reports are what the bag holds; every topic of the bag reads; the recorder asked for best
effort (it must match the control path's best-effort writers) with a deep queue, and says what
its CPU per message was.

And the end of a real-time walk: the monitor stops the bridge at its decision and says what the bag
holds past the walk's end -- every sample the bridge published past ``end_cycle`` (``cycles_after_end``)
and the impacts among them (``steps_after_end``). Before, the bridge ran on until the walk's teardown
(0.24-0.34 s here, 157-226 samples past the end in 5 s processes walks; a step is ~340) while the
summary counted only what the monitor had seen of them, 8-26 samples fewer. The bridge's count of its
samples is exact under that SIGTERM (it once said 3339 when the bag held 3340: the count came after the
sample's truth, and the shutdown landed in between).
"""
from __future__ import annotations

from rabbit_runtime.topics import absolute as topics   # the names recordings and reports give
from rabbit_control.recording.reader import BagReader

from walking import cycles_of, recorded_walk, walk


def test_a_realtime_recording_accounts_for_every_per_cycle_message(tmp_path, ros_domain):
    bag = tmp_path / "rt.mcap"
    s = walk(tmp_path, "rt", mode="realtime", container="composed", start="orbit", duration_s=10.0,
             steps=1000, record=str(bag), timeout_s=120.0)
    rec = s["recording"]
    n = rec["published_per_cycle_topic"]
    final = s["bridge_final"]
    assert n == final["samples_published"] > 0
    bridge_topics = (topics.HW_SENSORS, topics.SIM_JOINT_STATES, topics.SIM_PLANT)
    for t in topics.PER_CYCLE:
        recorded, published = rec["recorded"][t], rec["published"][t]
        if t in bridge_topics:
            # against what the bridge handed to the middleware on it (its final counters): each sample once
            # (the truth and plant once someone subscribed), the sensors of sample 0 again until answered
            assert rec["lost_reference"][t] == "published by its node", (t, rec["lost_reference"])
            assert published == final["published"][t], (t, published, final["published"])
            assert (published >= n) if t == topics.HW_SENSORS else (0 < published <= n), (t, published, n)
            assert recorded <= published, (t, recorded, published)
            assert rec["lost"].get(t, 0) == published - recorded, (t, published, recorded, rec["lost"])
        else:
            # a control node's topic: against what that node published (it wrote its count at exit); in
            # real time a node may skip a sample, which no recorder could have recorded
            assert rec["lost_reference"][t] == "published by its node", (t, rec["lost_reference"])
            assert 0 < published <= n + 5, (t, published, n)
            assert recorded <= published, (t, recorded, published)
            assert rec["lost"].get(t, 0) == published - recorded, (t, published, recorded, rec["lost"])
    r = BagReader(bag)
    for t, c in rec["recorded"].items():
        assert r.topics[t].message_count == c, t
    read = {}
    for m in r.messages():
        read[m.topic] = read.get(m.topic, 0) + 1
    assert {t: c for t, c in rec["recorded"].items() if c} == read
    # the end: the walk's figures stop at end_cycle, the bag holds what the summary says past it
    from rabbit_msgs.msg import RawSensors
    assert s["end_reason"] in ("duration", "fell"), s["end_reason"]   # (degraded real time may fall: an end too)
    past = s["cycles_after_end"]
    newest = s["end_cycle"] + past
    assert newest + 1 == final["samples_published"], (newest, final)   # the bridge's count: no sample seen past it
    sensors = cycles_of(bag, topics.HW_SENSORS, RawSensors)
    if not rec["lost"].get(topics.HW_SENSORS):
        assert sensors[-1] == newest, (sensors[-1], s["end_cycle"], past)
    bag_walk = recorded_walk(bag)
    assert bag_walk["cycles_recorded"] - 1 <= newest, (bag_walk["cycles_recorded"], newest)
    if s["monitor"]["phase_gaps"] == 0:
        assert bag_walk["steps"] == s["steps"] + s["steps_after_end"], (bag_walk["steps"], s["steps"], s["steps_after_end"])
    print(f"end: {s['end_cycle']} (decided at {s['monitor'].get('decision_cycle')}); the bag holds {past} samples "
          f"and {s['steps_after_end']} impacts past it; bag {bag_walk['steps']} steps, summary {s['steps']}; monitor "
          f"{s['monitor']}")
    me = rec["recorder"]
    assert me["reliability"] == "best_effort" and me["queue_depth"] >= 5000, me
    print(f"recorder, real time: lost {rec['lost'] or 'none'} of {n} per topic; "
          f"{me['cpu_per_message_us']} us CPU per message; at most {me['most_waiting_in_one_pass']} waiting")


def test_a_recorder_held_up_for_half_a_second_loses_nothing(tmp_path, ros_domain):
    """A recorder that does not run for a while (starved on a loaded machine; stopped here with SIGSTOP for
    0.6 s, 400 samples, ~4400 messages of the walk's per-cycle topics) catches up and loses nothing: what
    waits for it is held by the middleware, not dropped. Fast DDS's shared-memory port of a process holds
    512 messages unless told otherwise -- 48 samples of this graph -- and dropped the rest (~150 per topic
    in a 0.3 s stop); rabbit_runtime's profile (config/fastdds_loopback.xml) gives it 8192 and 4 MB
    segments (docs/PERFORMANCE.md, "A recorder held up loses nothing"). The stop comes once the bag holds
    100 kB (its first chunks, closed by time, 1-2 s into the walk: a 10 s walk's bag is 0.7-1 MB), from a
    thread that needs nothing of ROS."""
    import os
    import signal
    import subprocess
    import threading
    import time

    bag = tmp_path / "held.mcap"
    paused = {}
    done = threading.Event()

    def hold_the_recorder() -> None:
        deadline = time.monotonic() + 90.0
        while not done.is_set() and time.monotonic() < deadline:
            size = bag.stat().st_size if bag.exists() else 0
            pids = subprocess.run(["pgrep", "-f", f"recorder.*{tmp_path}"], capture_output=True, text=True).stdout.split()
            if size >= 100_000 and len(pids) == 1:
                os.kill(int(pids[0]), signal.SIGSTOP)
                paused["bag_bytes"] = size
                time.sleep(0.6)
                os.kill(int(pids[0]), signal.SIGCONT)
                return
            time.sleep(0.05)
        paused["failed"] = f"bag {bag.stat().st_size if bag.exists() else 0} bytes, recorder pids {pids}"

    t = threading.Thread(target=hold_the_recorder, daemon=True)
    t.start()
    try:
        s = walk(tmp_path, "held", mode="realtime", container="composed", start="orbit", duration_s=10.0,
                 steps=1000, record=str(bag), timeout_s=120.0)
    finally:
        done.set()
        t.join(timeout=10.0)
    assert "bag_bytes" in paused, paused
    assert bag.stat().st_size > 2 * paused["bag_bytes"], (bag.stat().st_size, paused)   # it recorded on after
    rec = s["recording"]
    final = s["bridge_final"]
    assert rec["lost"] == {}, rec["lost"]
    from rabbit_msgs.msg import RawSensors
    sensors = cycles_of(bag, topics.HW_SENSORS, RawSensors)
    assert sensors == list(range(sensors[0], sensors[-1] + 1)), "a gap in the recorded samples"
    assert sensors[0] == 0 and sensors[-1] + 1 == final["samples_published"], (sensors[0], sensors[-1], final)
