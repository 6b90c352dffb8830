"""The real-time floor with work (rabbit_control.graph.floor: ``relay_work_us``, ``head_work_us``).

tools/rt_floor_budget.py gives the floor's relays the graph's CPU per process and compares its
misses with the walk's (docs/PERFORMANCE.md, "The CPU budget of one process per node"). That
comparison means something only if the floor's processes really spend what they are given, and
the floor's CPU accounting sees it. Both are checked here as lower bounds that hold on a loaded
machine: every tick the head counted as answered went through every relay, so a relay that
burns W us a message has spent at least W x answered ticks (normal scheduling, no timing goal).
"""
from __future__ import annotations

import time

import pytest

from rabbit_control.graph.floor import FloorError, burn_cpu, realtime_floor

pytestmark = [pytest.mark.graph]


def test_burn_cpu_spends_thread_cpu_not_wall_time():
    t0 = time.thread_time_ns()
    burn_cpu(2000.0)
    assert time.thread_time_ns() - t0 >= 2_000_000
    t0 = time.thread_time_ns()
    burn_cpu(0.0)
    burn_cpu(-5.0)
    assert time.thread_time_ns() - t0 < 1_000_000


def test_relays_and_head_spend_their_work_and_the_floor_counts_it(tmp_path):
    before, after, head = 60.0, 240.0, 150.0
    r = realtime_floor(5, 2.0, tmp_path / "floor", relay_work_us={"estimator": (before, after)}, head_work_us=head,
                       warmup=50)
    cpu, ticks = r["cpu_us_per_cycle"], r["ticks"]
    assert set(cpu) == {"bridge (head)", "encoder_driver", "estimator", "leg_commutation", "hzd_controller"}, cpu
    answered = r["latency_samples"]           # counted ticks whose answer came back: each went through the ring
    assert answered > 0.5 * ticks, r
    assert cpu["estimator"] >= (before + after) * answered / ticks, cpu
    assert cpu["bridge (head)"] >= head * (ticks - r["misses"]) / ticks, cpu   # on each answer in time
    # the relays given no work spend a relay's CPU, which the estimator's work alone exceeds
    assert cpu["estimator"] - max(cpu[n] for n in ("encoder_driver", "leg_commutation", "hzd_controller")) \
        >= 0.5 * (before + after) * answered / ticks, cpu
    assert abs(r["cpu_us_per_cycle_total"] - sum(cpu.values())) < 1e-6
    s = r["settings"]
    assert s["relay_work_us"]["estimator"] == {"before_answer": before, "after_answer": after}
    assert s["relay_work_us"]["encoder_driver"] == {"before_answer": 0.0, "after_answer": 0.0}
    assert s["head_work_us"] == head


def test_the_head_spends_its_miss_work_at_each_tick_whose_answer_is_not_in(tmp_path):
    """A relay that takes longer than a period makes every tick miss; the head then burns its miss
    work before every publication (the bridge's plant step with the held command)."""
    miss = 400.0
    r = realtime_floor(5, 2.0, tmp_path / "floor", relay_work_us={"estimator": (1700.0, 0.0)}, miss_work_us=miss,
                       warmup=20)
    assert r["deadline_miss_ratio"] > 0.9, r
    published = r["ticks"] - r["ticks_skipped"]
    assert r["cpu_us_per_cycle"]["bridge (head)"] >= miss * published / r["ticks"], r
    assert r["settings"]["miss_work_us"] == miss


@pytest.mark.parametrize("work, head, miss", [({"bridge": (1.0, 1.0)}, 0.0, 0.0), ({"estimator": (-1.0, 0.0)}, 0.0, 0.0),
                                              ({}, 2e5, 0.0), ({}, 0.0, -1.0)])
def test_work_for_no_relay_or_out_of_range_is_refused_before_anything_starts(tmp_path, work, head, miss):
    with pytest.raises(FloorError, match="relay work"):
        realtime_floor(5, 1.0, tmp_path / "floor", relay_work_us=work, head_work_us=head, miss_work_us=miss)
    assert not (tmp_path / "floor").exists()


def test_the_observer_takes_the_ring_as_the_walk_monitor_takes_the_graph(tmp_path):
    """With ``observer`` a fifth process reads the head's sample, the last relay's input and the answer;
    it takes every message (its CPU grows with them), on normal scheduling, and the floor still counts."""
    r = realtime_floor(5, 2.0, tmp_path / "floor", observer=True, warmup=20)
    cpu = r["cpu_us_per_cycle"]
    assert set(cpu) == {"bridge (head)", "encoder_driver", "estimator", "leg_commutation", "hzd_controller",
                        "observer"}, cpu
    assert cpu["observer"] > 0.0 and r["latency_samples"] > 0.5 * r["ticks"], r
    assert r["settings"]["observer"] is True
    # it does not tune itself (the relays and the head log their "process:" tuning): normal scheduling
    assert "process:" not in (tmp_path / "floor" / "relay_observer.log").read_text()
    assert "process:" in (tmp_path / "floor" / "relay_estimator.log").read_text()


def test_the_graphs_second_inputs_need_the_five_process_shape_and_the_ring_still_answers(tmp_path):
    with pytest.raises(FloorError, match="5-process shape"):
        realtime_floor(2, 1.0, tmp_path / "two", graph_inputs=True)
    r = realtime_floor(5, 2.0, tmp_path / "five", graph_inputs=True, warmup=20)
    assert r["settings"]["graph_inputs"] is True
    assert r["latency_samples"] > 0.5 * r["ticks"], r
    assert set(r["cpu_us_per_cycle"]) == {"bridge (head)", "encoder_driver", "estimator", "leg_commutation",
                                          "hzd_controller"}
