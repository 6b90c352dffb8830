"""Issue 11: the recorder in a real-time run (composed, 10 s of sim time at most).

How many messages a separate-process recorder loses in real time depends on the CPU this
shared VM gives it, so the loss is a benchmark figure (docs/PERFORMANCE.md, "Recording in
real time (issue 11)"), not a pass/fail here. What is checked is the accounting: per
per-cycle topic, what the bridge published = what was recorded + what the summary calls
lost; the counts the recorder reports are what the bag holds; every topic of the bag reads;
the recorder asked for best effort (it must match the control path's best-effort writers)
with a deep queue, and says what its CPU per message was.
"""
from __future__ import annotations

from rabbit_runtime.topics import absolute as topics   # the names recordings and reports give
from rabbit_control.recording.reader import BagReader

from walking import walk


def test_a_realtime_recording_accounts_for_every_per_cycle_message(tmp_path, ros_domain):
    bag = tmp_path / "rt.mcap"
    s = walk(tmp_path, "rt", mode="realtime", container="composed", start="orbit", duration_s=10.0,
             steps=1000, record=str(bag), timeout_s=120.0)
    rec = s["recording"]
    n = rec["published_per_cycle_topic"]
    assert n == s["bridge_final"]["samples_published"] > 0
    for t in topics.PER_CYCLE:
        recorded = rec["recorded"][t]
        short = n - recorded
        # lost = published - recorded; a difference of one is the last sample's answers in flight;
        # more recorded than samples (a waiting sample re-published at the start) is no loss
        assert rec["lost"].get(t, 0) == (short if short > 1 else 0), (t, n, recorded, rec["lost"])
    r = BagReader(bag)
    for t, c in rec["recorded"].items():
        assert r.topics[t].message_count == c, t
    read = {}
    for m in r.messages():
        read[m.topic] = read.get(m.topic, 0) + 1
    assert {t: c for t, c in rec["recorded"].items() if c} == read
    me = rec["recorder"]
    assert me["reliability"] == "best_effort" and me["queue_depth"] >= 5000, me
    print(f"recorder, real time: lost {rec['lost'] or 'none'} of {n} per topic; "
          f"{me['cpu_per_message_us']} us CPU per message; at most {me['most_waiting_in_one_pass']} waiting")
