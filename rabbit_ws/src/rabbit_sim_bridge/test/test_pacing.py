"""The bridge's pacers with synthetic times: no clock, no rclpy, deterministic."""
import math

import pytest

from rabbit_sim_bridge import pacing
from rabbit_sim_bridge.pacing import (CLEARED, DUPLICATE, FUTURE, IGNORED, INVALID, KEEP, STEP, TRIPPED,
                                      WAIT_COMMAND, WAIT_MONITOR, WAIT_RECORDER, LockstepPacer, RealtimePacer, Samples,
                                      StartGate, effort_is_valid, safe_torque)

P = 0.0015


# ---- helpers -----------------------------------------------------------------------------------
def started_rt(**kw) -> RealtimePacer:
    """A real-time pacer past its start-up: sample 0 answered at 0.1 ms, the first tick at t = 1.0 s
    applied it and sample 1 went out; the next tick is due at 1.0 + P."""
    rt = RealtimePacer(P, **kw)
    assert rt.next_tick_at(0.0) == 0.0           # not waiting for a signal: ready at once
    t = rt.on_tick(0.0)
    assert t.publish_first and not t.step
    rt.on_published(0, 0.0)
    assert rt.on_command(0, 0.0001, "c0") == KEEP
    t = rt.on_tick(1.0)
    assert t.step and t.command == "c0" and t.publish and not t.safe
    rt.on_published(1, 1.0)
    assert rt.cycle == 1 and rt.missing == 0 and rt.ticks == 1
    return rt


def tick(rt: RealtimePacer, now=None, publish=True) -> pacing.Tick:
    now = rt.next_tick if now is None else now
    t = rt.on_tick(now)
    if publish and t.publish:
        rt.on_published(rt.cycle, now)
    return t


# ---- pure helpers ------------------------------------------------------------------------------
def test_effort_validity():
    assert effort_is_valid([0.0, 1.0, -2.0, 3.0])
    assert not effort_is_valid([0.0, float("nan"), 0.0, 0.0])
    assert not effort_is_valid([0.0, math.inf, 0.0, 0.0])
    assert not effort_is_valid([0.0, 0.0, 0.0])
    assert not effort_is_valid(None)


def test_safe_torque_damping_and_zero():
    assert safe_torque("damping", [1.0, -2.0, 0.5, float("nan")], 20.0) == (-20.0, 40.0, -10.0, 0.0)
    assert safe_torque("zero", [1.0, 2.0, 3.0, 4.0], 20.0) == (0.0, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError):
        safe_torque("brake", [0.0] * 4, 20.0)


def test_samples_ring_and_percentiles():
    s = Samples(size=4)
    assert math.isnan(s.percentile(50)) and math.isnan(s.max())
    for x in (1.0, 2.0, 3.0, 4.0, 100.0):
        s.add(x)
    assert s.count == 5 and sorted(s.values().tolist()) == [2.0, 3.0, 4.0, 100.0]  # the newest 4
    assert s.max() == 100.0 and s.percentile(50) == 3.5
    s.clear()
    assert s.values().size == 0


def test_samples_running_percentiles_over_every_value_to_one_bin():
    import numpy as np
    rng = np.random.default_rng(7)
    s = Samples(size=1000)                                   # the ring keeps 1000; the histogram every value
    assert math.isnan(s.running_percentile(50)) and math.isnan(s.running_max())
    x = rng.gamma(4.0, 2e-4, size=40_000)                     # latencies [s], ~0.8 ms, a long tail
    for v in x:
        s.add(float(v))
    for q in (1, 50, 90, 99, 99.9):
        exact = float(np.sort(x)[max(1, math.ceil(q / 100 * x.size)) - 1])   # the value of that rank
        got = s.running_percentile(q)
        assert exact < got <= exact + 1e-6 + 1e-15, (q, exact, got)   # the upper edge of its 1 us bin
        if q <= 99:   # against numpy's interpolated percentile too, where values are dense (the status's p50, p99)
            assert abs(got - float(np.percentile(x, q))) < 2e-6, q
    assert s.running_max() == float(x.max())                 # exact, over all 40 000 (the ring holds 1000)
    s.add(1.0)                                                # beyond the 65.5 ms of the bins: the last bin
    assert s.running_percentile(100) == pytest.approx(65536e-6) and s.running_max() == 1.0
    s.clear()
    assert math.isnan(s.running_percentile(99)) and s.count == 0
    us = Samples(resolution=1.0)                              # the plant step [us]
    for v in (100.2, 120.7, 900.0):
        us.add(v)
    assert us.running_percentile(50) == 121.0 and us.running_percentile(99) == 901.0
    with pytest.raises(ValueError):
        Samples(bins=1000)


def test_start_gate_signal_and_delay():
    g = StartGate(wait_for_start=True, start_delay_s=0.25)
    assert not g.ready(5.0) and g.ready_at(5.0) is None
    assert g.signal(10.0) and not g.signal(10.1)   # the first signal counts
    assert not g.ready(10.24) and g.ready(10.25)
    assert g.ready_at(10.0) == 10.25
    g2 = StartGate(wait_for_start=False, start_delay_s=0.5)
    assert not g2.ready(1.0) and g2.ready(1.5)      # the delay runs from the first look


# ---- lockstep ----------------------------------------------------------------------------------
def started_lockstep(**kw) -> LockstepPacer:
    kw.setdefault("republish_period_s", 0.1)
    ls = LockstepPacer(**kw)
    assert ls.start(0.0) and not ls.start(0.01)
    ls.on_published(0.0)
    return ls


def test_lockstep_one_step_per_command_duplicates_and_future_cycles():
    ls = started_lockstep()
    d = ls.on_command(0, 0.002)
    assert d.action == STEP and d.publish and not d.stopped and ls.cycle == 1
    ls.on_published(0.003)
    assert ls.on_command(0, 0.004).action == DUPLICATE     # an answer to a re-published sample 0
    assert ls.on_command(5, 0.004).action == FUTURE        # not yet published
    assert ls.cycle == 1 and ls.duplicates == 1
    assert ls.on_command(1, 0.0045).action == STEP
    assert ls.latency.values().tolist() == pytest.approx([0.002, 0.0015])


def test_lockstep_start_waits_for_the_signal_and_the_delay():
    ls = LockstepPacer(republish_period_s=0.1, gate=StartGate(True, 0.25))
    assert not ls.start(1.0)
    ls.gate.signal(2.0)
    assert not ls.start(2.2) and ls.start(2.25) and ls.started


def test_lockstep_republishes_a_waiting_sample_and_latency_counts_from_the_latest():
    ls = started_lockstep()
    assert not ls.on_timer(0.04).republish                 # less than half a period since publication
    t = ls.on_timer(0.1)
    assert t.republish and ls.republishes == 1 and ls.published_at == 0.1
    assert not ls.on_timer(0.12).republish                 # 20 ms after the re-publication
    assert ls.on_timer(0.2).republish and ls.republishes == 2
    ls.on_command(0, 0.201)
    assert ls.latency.values().tolist() == pytest.approx([0.001])


def test_lockstep_max_cycles_stops_and_ignores_later_commands():
    ls = started_lockstep(max_cycles=2)
    assert not ls.on_command(0, 0.001).stopped
    ls.on_published(0.001)
    d = ls.on_command(1, 0.002)
    assert d.action == STEP and d.stopped and d.publish     # the last sample still goes out
    ls.on_published(0.002)
    assert ls.on_command(2, 0.003).action == IGNORED and ls.cycle == 2
    assert not ls.on_timer(10.0).republish                 # stopped: no republication, no stall


def test_lockstep_recorder_flow_control_holds_and_releases():
    ls = started_lockstep(windows={WAIT_RECORDER: 4})
    now = 0.0
    for k in range(4):
        d = ls.on_command(k, now)
        assert d.publish
        ls.on_published(now)
    d = ls.on_command(4, 0.01)                             # cycle 5 - progress 0 > 4: hold sample 5
    assert d.action == STEP and not d.publish and ls.held_for == WAIT_RECORDER
    assert not ls.on_timer(1.0).republish                  # a held sample is not re-published
    assert ls.on_progress(WAIT_RECORDER, 2, 1.0) == (False, None)  # 5 - 2 = 3 > 4 // 2: still held
    assert ls.on_progress(WAIT_RECORDER, 3, 1.1) == (True, None)   # 5 - 3 = 2: released
    assert ls.held_for is None and not ls.held and ls.observers[WAIT_RECORDER].holds == 1


def step_to(ls: LockstepPacer, cycle: int, now: float = 0.0) -> pacing.LockstepCommand:
    """Answer every sample until ``ls.cycle == cycle``; the last command's decision."""
    d = None
    while ls.cycle < cycle:
        d = ls.on_command(ls.cycle, now)
        if d.publish:
            ls.on_published(now)
    return d


def test_lockstep_a_window_of_zero_is_no_observer_and_its_progress_is_ignored():
    ls = started_lockstep(windows={WAIT_RECORDER: 0, WAIT_MONITOR: 0})
    assert ls.observers == {}
    assert step_to(ls, 1000).publish and ls.held_for is None
    assert ls.on_progress(WAIT_MONITOR, 10, 1.0) == (False, None)


def test_lockstep_two_observers_each_holds_past_its_own_window_and_the_loop_waits_for_both():
    ls = started_lockstep(windows={WAIT_RECORDER: 4, WAIT_MONITOR: 6})
    d = step_to(ls, 5)                                     # recorder 5 > 4 behind, monitor 5 <= 6
    assert not d.publish and ls.held_for == WAIT_RECORDER and not ls.observers[WAIT_MONITOR].holding
    assert ls.on_progress(WAIT_MONITOR, 1, 0.1) == (False, None)   # the other one's progress: still held
    assert ls.on_progress(WAIT_RECORDER, 2, 0.2) == (False, None)  # 5 - 2 = 3 > 4 // 2: still held
    assert ls.on_progress(WAIT_RECORDER, 5, 0.3) == (True, None)   # 5 - 5 = 0: released
    ls.on_published(0.3)
    assert step_to(ls, 7, 0.4).publish                     # monitor 7 - 1 = 6 <= 6, recorder 2 <= 4
    d = step_to(ls, 8, 0.5)                                # monitor 8 - 1 = 7 > 6: held, for the monitor alone
    assert not d.publish and ls.held_for == WAIT_MONITOR and not ls.observers[WAIT_RECORDER].holding
    assert ls.on_progress(WAIT_RECORDER, 8, 0.6) == (False, None)
    assert ls.on_progress(WAIT_MONITOR, 4, 0.7) == (False, None)   # 8 - 4 = 4 > 6 // 2
    assert ls.on_progress(WAIT_MONITOR, 5, 0.8) == (True, None)    # 8 - 5 = 3: released
    assert not ls.held
    assert {n: o.holds for n, o in ls.observers.items()} == {WAIT_RECORDER: 1, WAIT_MONITOR: 1}


def test_lockstep_both_observers_behind_the_first_is_named_then_the_other():
    ls = started_lockstep(windows={WAIT_RECORDER: 4, WAIT_MONITOR: 4})
    step_to(ls, 5)
    assert ls.observers[WAIT_RECORDER].holding and ls.observers[WAIT_MONITOR].holding
    assert ls.held_for == WAIT_RECORDER                    # in the windows' order
    assert ls.on_progress(WAIT_RECORDER, 5, 0.1) == (False, None)   # still held for the monitor
    assert ls.held_for == WAIT_MONITOR
    assert ls.on_progress(WAIT_MONITOR, 4, 0.2) == (True, None)


def test_lockstep_stall_on_the_monitor_names_the_monitor():
    ls = started_lockstep(windows={WAIT_RECORDER: 100, WAIT_MONITOR: 1}, stall_timeout_s=5.0)
    ls.on_command(0, 0.0)
    ls.on_published(0.0)
    assert not ls.on_command(1, 1.0).publish               # monitor 2 - 0 > 1: held; recorder 2 <= 100
    ls.on_progress(WAIT_RECORDER, 2, 2.0)                  # the recorder keeping up changes nothing
    t = ls.on_timer(6.0)
    assert t.stall is not None and t.stall.waiting_for == WAIT_MONITOR and t.stall.cycle == 2
    assert t.stall.since == 1.0 and not t.republish
    release, ended = ls.on_progress(WAIT_MONITOR, 2, 7.0)
    assert release and ended is t.stall and ls.stall is None


def test_lockstep_stall_on_one_observer_ends_with_its_progress_and_the_wait_for_the_other_begins():
    ls = started_lockstep(windows={WAIT_RECORDER: 1, WAIT_MONITOR: 1}, stall_timeout_s=5.0)
    ls.on_command(0, 0.0)
    ls.on_published(0.0)
    ls.on_command(1, 1.0)                                  # 2 > 1 behind for both: held
    t = ls.on_timer(6.0)
    assert t.stall.waiting_for == WAIT_RECORDER and ls.stalls == 1
    release, ended = ls.on_progress(WAIT_RECORDER, 2, 7.0)
    assert not release and ended is t.stall and ls.stall is None   # the recorder came; the monitor has not
    assert ls.on_timer(11.9).stall is None                 # the monitor's wait began at 7.0
    t2 = ls.on_timer(12.0)
    assert t2.stall is not None and t2.stall.waiting_for == WAIT_MONITOR and t2.stall.since == 7.0
    assert ls.stalls == 2 and ls.last_stall is t2.stall
    release, ended = ls.on_progress(WAIT_MONITOR, 2, 13.0)
    assert release and ended is t2.stall


def test_lockstep_halt_publishes_nothing_more_not_even_a_held_sample():
    ls = started_lockstep(windows={WAIT_MONITOR: 2}, stall_timeout_s=5.0)
    assert not step_to(ls, 3).publish and ls.held_for == WAIT_MONITOR   # sample 3 held (3 - 0 > 2)
    assert ls.on_timer(6.0).stall.waiting_for == WAIT_MONITOR
    ended = ls.halt()
    assert ended is not None and ended.waiting_for == WAIT_MONITOR and ls.stall is None
    assert ls.stopped and not ls.held
    assert ls.on_progress(WAIT_MONITOR, 3, 7.0) == (False, None)   # the held sample stays unpublished
    assert ls.on_command(3, 7.1).action == IGNORED and ls.cycle == 3
    assert ls.on_timer(100.0) == pacing.LockstepTimer()            # no re-publication, no stall
    running = started_lockstep()
    step_to(running, 2)
    assert running.halt() is None and running.on_command(2, 1.0).action == IGNORED   # the sample out is the last


def test_lockstep_stall_names_the_awaited_command_and_ends_with_it():
    ls = started_lockstep(stall_timeout_s=10.0)
    ls.on_command(0, 0.001)
    ls.on_published(0.002)
    assert ls.on_timer(10.0).stall is None                 # 9.998 s
    t = ls.on_timer(10.1)
    assert t.stall is not None and t.stall.cycle == 1 and t.stall.waiting_for == WAIT_COMMAND
    assert t.stall.since == 0.002 and t.republish          # still re-published while stalled
    assert ls.on_timer(10.2).stall is None and ls.stalls == 1   # reported once
    d = ls.on_command(1, 12.0)
    assert d.stall_ended is not None and ls.stall is None and ls.last_stall.cycle == 1
    ls.on_published(12.0)
    assert ls.on_timer(21.9).stall is None                 # the wait restarted with sample 2


def test_lockstep_stall_on_the_recorder():
    ls = started_lockstep(windows={WAIT_RECORDER: 1}, stall_timeout_s=5.0)
    ls.on_command(0, 0.0)
    ls.on_published(0.0)
    d = ls.on_command(1, 1.0)                              # 2 - 0 > 1: held
    assert not d.publish
    t = ls.on_timer(6.0)
    assert t.stall.waiting_for == WAIT_RECORDER and t.stall.cycle == 2 and not t.republish
    release, ended = ls.on_progress(WAIT_RECORDER, 2, 7.0)
    assert release and ended is t.stall


def test_lockstep_stall_off_with_zero_timeout():
    ls = started_lockstep(stall_timeout_s=0.0)
    assert ls.on_timer(1e6).stall is None


# ---- real time ---------------------------------------------------------------------------------
def test_realtime_start_up_republishes_sample_0_until_answered_without_counting_misses():
    rt = RealtimePacer(P, gate=StartGate(True, 0.0))
    assert rt.next_tick_at(0.0) == pytest.approx(0.02)      # polling for the signal
    assert rt.on_tick(0.02) == pacing.Tick()
    assert rt.on_command(0, 0.021) == IGNORED               # nothing published yet
    rt.gate.signal(0.03)
    assert rt.on_tick(0.03).publish_first
    rt.on_published(0, 0.03)
    for i in range(1, 4):
        t = rt.on_tick(rt.next_tick)
        assert t.republish and not t.step
        assert rt.republishes == i                          # sensor_republishes: every re-publication, as in lockstep
    assert rt.missing == 0 and rt.ticks == 0
    assert rt.on_command(0, 0.0351, "a") == KEEP
    assert rt.on_command(0, 0.0352, "b") == DUPLICATE and rt.duplicates == 0   # re-published sample 0
    t = rt.on_tick(rt.next_tick)
    assert t.step and t.command == "a" and t.publish
    assert rt.late == 0 and rt.latency.count == 0           # the start-up's answers are not the loop's latency
    rt.on_published(1, rt.next_tick - P)
    assert not tick(rt).republish and rt.republishes == 3   # running: a sample goes out once


def test_realtime_started_with_sample_0_not_with_a_stop():
    rt = RealtimePacer(P, gate=StartGate(True, 0.0))
    rt.on_tick(0.02)
    assert not rt.started
    rt.phase = pacing.STOPPED                               # what the node does on shutdown
    assert not rt.started                                   # samples_published stays 0
    rt = RealtimePacer(P)
    assert rt.on_tick(0.0).publish_first and rt.started


def test_realtime_on_time_command_steps_on_arrival_and_the_tick_only_publishes():
    rt = started_rt()
    assert rt.on_command(1, 1.0004, "c1") == STEP
    assert rt.cycle == 2 and rt.stepped and rt.current == 1
    assert rt.on_command(1, 1.0005, "again") == DUPLICATE and rt.duplicates == 1
    assert rt.on_command(2, 1.0006) == FUTURE               # sample 2 is not out before its tick
    t = tick(rt)
    assert not t.step and t.publish and t.command is None
    assert rt.missing == 0 and rt.late == 0 and rt.ticks == 2
    assert rt.latency.values().tolist() == pytest.approx([0.0004])


def test_realtime_missing_command_holds_the_last_and_late_answer_is_held_next_tick():
    rt = started_rt()
    t = tick(rt)                                            # no answer to sample 1
    assert t.step and t.command is None and not t.safe
    assert rt.missing == 1 and rt.cycle == 2
    # the answer to sample 1 arrives during period 2 (late); sample 2's answer never comes
    assert rt.on_command(1, 1.0018, "late1") == KEEP and rt.late == 1
    t = tick(rt)
    assert t.step and t.command == "late1"                  # hold: the newest value wins, from this tick
    assert rt.missing == 2
    assert rt.latency.values().tolist() == pytest.approx([0.0018])


def test_realtime_a_command_after_its_tick_scheduled_time_is_late_even_if_the_tick_is_not_served():
    rt = started_rt()
    # the tick closing period 1 is due at 1.0015; the loop has not served it yet at 1.0016
    assert rt.on_command(1, 1.0016, "c1") == KEEP and rt.late == 1
    t = tick(rt, now=1.0017)
    assert t.step and t.command == "c1" and rt.missing == 1


def test_realtime_drop_policy_never_applies_a_late_command():
    rt = started_rt(late_commands="drop")
    tick(rt)
    rt.on_command(1, 1.0018, "late1")
    t = tick(rt)
    assert t.step and t.command is None and rt.missing == 2 and rt.late == 1


def test_realtime_invalid_and_older_commands():
    rt = started_rt()
    assert rt.on_command(1, 1.0001, None, valid=False) == INVALID
    assert not rt.stepped and rt.answered == 0              # an invalid command answers nothing
    assert rt.on_command(1, 1.0002, "ok") == STEP           # a valid one may follow
    tick(rt)
    tick(rt)                                                # sample 2 missed
    assert rt.on_command(3, rt.next_tick - P + 0.0001, "c3") == STEP
    assert rt.on_command(2, 1.0047, "old") == DUPLICATE     # older than the newest answered: ignored


def test_realtime_skipped_ticks_after_a_stall_of_the_loop():
    rt = started_rt()
    # the loop is served 10.2 periods late: 10 ticks are skipped, the 11th is served
    t = tick(rt, now=1.0 + P + 10.2 * P)
    assert t.step
    assert rt.ticks_skipped == 10 and rt.missing == 11 and rt.ticks == 12
    assert rt.next_tick == pytest.approx(1.0 + 12 * P)      # back on the grid, not bursting
    assert rt.silent_ticks == 1                             # skipped ticks do not feed the watchdog
    assert rt.skips == [(1, 10)]                            # where: at the tick after sample 1, 10 ticks
    assert rt.missed == [1]                                 # the sample whose tick was served (skips apart)


def test_realtime_latency_percentiles_over_first_answers():
    rt = started_rt()
    delays = [0.0002, 0.0004, 0.0006, 0.0008, 0.0010]
    for d in delays:
        k, t0 = rt.cycle, rt.next_tick - P
        assert rt.on_command(k, t0 + d, k) == STEP
        rt.on_command(k, t0 + d + 0.0001, k)               # a second answer: not counted
        tick(rt)
    assert rt.latency.percentile(50) == pytest.approx(0.0006)
    assert rt.latency.max() == pytest.approx(0.0010)
    assert rt.latency.percentile(99) == pytest.approx(0.000992)
    assert rt.missing == 0


def test_realtime_max_cycles_stops():
    rt = started_rt(max_cycles=3)
    tick(rt)
    t = tick(rt)
    assert t.stopped and t.publish and rt.stopped and rt.cycle == 3
    assert rt.on_command(3, 10.0) == IGNORED
    assert rt.on_tick(10.0) == pacing.Tick()


def test_watchdog_trips_after_n_silent_ticks_and_clears_on_the_first_usable_command():
    rt = started_rt(watchdog_cycles=5)
    kinds = [tick(rt) for _ in range(7)]
    assert [t.safe for t in kinds] == [False] * 4 + [True] * 3   # the 5th silent tick's period gets it
    assert kinds[4].watchdog == TRIPPED and all(t.watchdog == "" for t in kinds[5:])
    assert rt.watchdog_trips == 1 and rt.cycles_under_watchdog == 3 and rt.watchdog_active
    k = rt.cycle
    assert rt.on_command(k, rt.next_tick - P + 0.0003, "back") == STEP   # on time: applied on arrival
    t = tick(rt)
    assert not t.step and not t.safe and t.watchdog == CLEARED and not rt.watchdog_active
    assert [tick(rt).safe for _ in range(4)] == [False] * 4     # a new silence starts from zero
    assert tick(rt).watchdog == TRIPPED and rt.watchdog_trips == 2


def test_watchdog_longest_episode_says_where_it_began_how_long_and_whether_it_cleared():
    rt = started_rt(watchdog_cycles=2)
    assert rt.watchdog_longest is None
    for _ in range(4):                                       # silent: the 2nd tick trips, 3 safe periods
        tick(rt)
    first = rt.cycle - 3
    assert rt.watchdog_longest == (first, 3, False)           # still under it
    rt.on_command(rt.cycle, rt.next_tick - P + 0.0003, "back")
    tick(rt)
    assert rt.watchdog_longest == (first, 3, True)            # commands resumed after it
    for _ in range(3):                                       # a shorter one: 2 safe periods, kept apart
        tick(rt)
    assert rt.watchdog_longest == (first, 3, True)
    tick(rt)                                                 # as long as the first: the newest is kept
    assert rt.watchdog_longest == (rt.cycle - 3, 3, False)
    assert rt.cycles_under_watchdog == 6


def test_watchdog_a_late_held_command_is_usable_but_not_under_drop():
    for policy, trips in (("hold", 0), ("drop", 1)):
        rt = started_rt(watchdog_cycles=3, late_commands=policy)
        for _ in range(6):
            k = rt.cycle
            tick(rt)
            rt.on_command(k, rt.next_tick - P + 0.0001, k)   # the answer to k, one period late
        assert rt.watchdog_trips == trips, policy


def test_watchdog_off_with_zero():
    rt = started_rt(watchdog_cycles=0)
    assert not any(tick(rt).safe for _ in range(100))
    assert rt.watchdog_trips == 0 and rt.missing == 100


def test_realtime_rejects_an_unknown_late_policy():
    with pytest.raises(ValueError):
        RealtimePacer(P, late_commands="queue")


def test_realtime_ticks_served_late_and_the_misses_after_them_are_the_loops_own():
    """A tick the node serves late (its plant step at an impact outlasted the slack) leaves the sample
    it publishes less than a period: a miss of that sample is counted as one after a late tick; a
    miss after an on-time tick is the graph's alone. Skipped ticks count too, as before."""
    rt = started_rt()
    assert rt.on_command(1, 1.0008, "c1") == STEP           # on time; the plant step then runs long
    late_at = rt.next_tick + 0.0007                          # the tick closing period 1, served 0.7 ms late
    t = tick(rt, now=late_at)
    assert t.publish and rt.ticks_late == 1 and rt.missing == 0
    # sample 2 went out 0.7 ms late; its answer comes 1.0 ms after it: after the scheduled tick
    assert rt.on_command(2, late_at + 0.0010, "c2") == KEEP and rt.late == 1
    tick(rt)
    assert rt.missing == 1 and rt.misses_after_late_tick == 1 and rt.ticks_late == 1
    # an on-time tick, then no answer: the graph's miss, not the loop's
    tick(rt)
    assert rt.missing == 2 and rt.misses_after_late_tick == 1
    # a stall of 3.2 periods: the skipped ticks are missing, and the next sample's miss is the loop's too
    t = tick(rt, now=rt.next_tick + 3.2 * P)
    assert rt.ticks_skipped == 3 and rt.ticks_late == 2
    tick(rt)
    assert rt.missing == 2 + 1 + 3 + 1 and rt.misses_after_late_tick == 2


def test_realtime_jitter_below_the_threshold_is_not_a_late_tick():
    rt = started_rt(late_tick_s=1e-4)
    for _ in range(5):
        assert rt.on_command(rt.cycle, rt.next_tick - 0.0005, "c") == STEP
        tick(rt, now=rt.next_tick + 0.00005)                 # 50 us after the schedule
    assert rt.ticks_late == 0 and rt.missing == 0


def test_realtime_poll_window_follows_the_newest_sample_until_its_command_is_in():
    assert started_rt().poll_window() == (0.0, 0.0)                 # no command_poll: never polls
    rt = started_rt(command_poll=(0.0003, 0.0012), watchdog_cycles=2)
    lo, hi = rt.poll_window()                                       # sample 1 went out at t = 1.0 s
    assert lo == pytest.approx(1.0003) and hi == pytest.approx(1.0012)
    assert not rt.command_in()
    assert rt.on_command(1, 1.0006, "c1") == STEP and rt.command_in()   # on time: nothing left to poll for
    tick(rt)                                                        # sample 2 out at its tick
    lo, hi = rt.poll_window()
    assert lo == pytest.approx(1.0 + P + 0.0003) and hi == pytest.approx(1.0 + P + 0.0012)
    assert not rt.command_in()
    tick(rt)
    tick(rt)                                                        # two silent ticks: the watchdog trips
    assert rt.watchdog_active and rt.command_in()                   # no command comes: no polling
