"""The bounded cycle window (rabbit_runtime.window.CycleWindow): what a control node accepts next.

rclpy-free: the graph's clock is a callable giving a cycle (or None), counted so a test can
see when the window asks it (in a node every request subscribes /clock for a while).
"""
from rabbit_runtime.window import ACCEPT, DUPLICATE, LATE, REJECT, CycleWindow


class Clock:
    def __init__(self, cycle=None):
        self.cycle = cycle
        self.asked = 0

    def __call__(self):
        self.asked += 1
        return self.cycle


def walked_to(window, cycle):
    for c in range(cycle + 1):
        assert window.classify(c)[0] == ACCEPT
        window.advance(c)
    return window


def test_real_time_accepts_samples_after_a_gap_within_the_window_without_asking_the_clock():
    # A node that fell behind in real time skips samples: its next input is a few cycles ahead of
    # what it acted on, and its clock (the newest stamp it acted on) is behind that gap. Those are the
    # graph's real samples: rejecting them (the old rule: <= clock + 1) dropped every sample after a
    # gap, each with a warning, and the node fell further behind.
    clock = Clock()
    w = walked_to(CycleWindow(64, lockstep=False, clock_cycle=clock), 100)
    clock.cycle, clock.asked = 100, 0
    for gap in (2, 3, 10, 64):
        verdict, why = w.classify(100 + gap)
        assert verdict == ACCEPT, (gap, why)
    assert clock.asked == 0
    w.advance(110)
    assert w.classify(111) == (ACCEPT, "")


def test_real_time_beyond_the_window_needs_the_clock():
    clock = Clock(100)
    w = walked_to(CycleWindow(64, lockstep=False, clock_cycle=clock), 100)
    clock.asked = 0
    verdict, why = w.classify(100 + 65)
    assert verdict == REJECT and "ahead of the loop" in why and clock.asked == 1
    clock.cycle = 200                      # a long stall: the bridge's clock is far ahead
    assert w.classify(165)[0] == ACCEPT
    assert w.classify(202)[0] == REJECT    # still not past the clock + 1


def test_real_time_with_its_own_sample_clock_resyncs_after_a_stall_longer_than_the_window():
    # 22 Dec: a real-time processes walk stalled 0.3 s at cycle 14. The node's clock is its own newest
    # sample (lean.SampleClock), so it stayed at 5 and confirmed no gap: every fresh sample (218, 219,
    # ...) was "ahead of the loop (last acted on 5, clock at cycle 5)", the bridge held its safe torque
    # for 210 periods and the robot fell. Three consecutive cycles now re-anchor the window, as without
    # a clock; a lone stray cycle, or cycles that are not consecutive, are still refused.
    clock = Clock(5)
    w = walked_to(CycleWindow(64, lockstep=False, clock_cycle=clock), 5)
    assert w.classify(10**6)[0] == REJECT          # a stray far-ahead cycle
    assert w.classify(300)[0] == REJECT            # not consecutive with it
    assert w.classify(218)[0] == REJECT
    assert w.classify(219)[0] == REJECT
    assert w.classify(220)[0] == ACCEPT            # the third in a row
    w.advance(220)
    assert w.classify(221) == (ACCEPT, "")


def test_lockstep_never_resyncs_beyond_what_the_clock_confirms():
    clock = Clock(20)
    w = walked_to(CycleWindow(64, lockstep=True, clock_cycle=clock), 20)
    assert [w.classify(c)[0] for c in (500, 501, 502, 503)] == [REJECT] * 4


def test_real_time_without_a_clock_resyncs_on_a_run_beyond_the_window():
    w = walked_to(CycleWindow(8, lockstep=False, clock_cycle=Clock(None)), 10)
    assert w.classify(1000)[0] == REJECT
    assert w.classify(1001)[0] == REJECT
    assert w.classify(1002)[0] == ACCEPT   # three consecutive cycles re-anchor
    w.advance(1002)
    assert w.now == 1002


def test_real_time_behind_is_late_within_the_window_and_rejected_beyond():
    w = walked_to(CycleWindow(8, lockstep=False), 50)
    assert w.classify(50)[0] == DUPLICATE
    assert w.classify(45)[0] == LATE
    assert w.classify(41)[0] == REJECT


def test_lockstep_accepts_a_gap_only_when_the_clock_confirms_it():
    clock = Clock(None)
    w = walked_to(CycleWindow(64, lockstep=True, clock_cycle=clock), 20)
    verdict, why = w.classify(23)
    assert verdict == REJECT and "no clock" in why
    clock.cycle = 22
    assert w.classify(23)[0] == REJECT and w.classify(22)[0] == ACCEPT
    assert w.classify(21) == (ACCEPT, "") and w.classify(19)[0] == REJECT   # behind: never late in lockstep


def test_first_cycle_rules():
    assert CycleWindow(64, lockstep=True).classify(0)[0] == ACCEPT
    assert CycleWindow(64, lockstep=True).classify(64)[0] == REJECT
    assert CycleWindow(64, lockstep=True, clock_cycle=Clock(5000)).classify(5010)[0] == ACCEPT
    assert CycleWindow(64, lockstep=False, clock_cycle=Clock(5000)).classify(9000)[0] == REJECT
    assert CycleWindow(64, lockstep=False).classify(9000)[0] == ACCEPT    # no clock yet: any, re-anchored later
