"""The end of a walk (graph/monitor.py): `rabbit walk --steps N` ends at the Nth step's impact.

The monitor may be fed samples past the end (a lockstep bridge publishes what it had in hand when the
stop arrives, up to its monitor window, more than a step; a real-time one runs on): they count towards
``cycles`` and their impacts are listed apart, but no step, fall, tracking sample or effort of them
enters the summary's figures. A synthetic stream: single support left and right, an impact every 300
cycles, no ROS.
"""
import numpy as np
import pytest

from rabbit_control.graph.monitor import PHASE_FALLEN, PHASE_SINGLE_LEFT, PHASE_SINGLE_RIGHT, WalkMonitor
from rabbit_description.model import RabbitModel
from rabbit_description.parameters import load_parameters

STEP = 300   # cycles between impacts


@pytest.fixture(scope="module")
def model():
    return RabbitModel(load_parameters())


def _feed(m: WalkMonitor, cycles: int, *, effort_after=None, fall_at=None):
    """Cycles 0..cycles-1: an impact at every multiple of STEP (from 1 on), status y = 0.01 while
    walking, effort 10 N m (``effort_after``: (cycle, effort) from then on); ``fall_at``: the truth
    shows a fall from that cycle on."""
    q = np.array([0.0, 0.76, 0.1, 0.2, -0.3, 0.1, -0.4])
    v = np.array([0.7, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    stance = PHASE_SINGLE_LEFT
    for k in range(cycles):
        qk = q.copy()
        qk[0] = 0.7 * k * m.period_s
        if fall_at is not None and k >= fall_at:
            qk[1] = 0.3
        m.on_cycle(k)
        m.on_truth(k, qk)
        previous = stance
        transition = k > 0 and k % STEP == 0
        if transition:
            stance = PHASE_SINGLE_RIGHT if stance == PHASE_SINGLE_LEFT else PHASE_SINGLE_LEFT
        m.on_phase(k, stance, previous, transition, k // STEP, truth_before=(qk, v))
        m.on_status(k, np.full(4, 0.01), True)
        effort = 10.0 if effort_after is None or k < effort_after[0] else effort_after[1]
        m.on_command(np.full(4, effort), k)


def test_the_walk_ends_at_the_nth_impact_and_what_follows_is_counted_apart(model):
    m = WalkMonitor(model, settle_steps=1, end_steps=3)
    _feed(m, 5 * STEP + 10, effort_after=(3 * STEP + 1, 99.0))   # the stream runs on for two more impacts
    s = m.summary()
    assert m.end_reason == "steps" and m.end_cycle == 3 * STEP
    assert s["steps"] == 3 and s["impact_cycles"] == [STEP, 2 * STEP, 3 * STEP]
    assert len(s["theta_dot_minus"]) == len(s["step_lengths_m"]) == 3
    assert s["impact_cycles_after_end"] == [4 * STEP, 5 * STEP]
    assert s["cycles"] == 5 * STEP + 10               # what was consumed (a recording's extent)
    assert s["max_effort_nm"] == 10.0                  # the efforts past the end are not the walk's
    # the tracking window ends at the last impact of the walk, not of the stream
    assert s["tracking_samples"] == 3 * STEP - 1 * STEP


def test_without_a_limit_every_impact_counts(model):
    m = WalkMonitor(model, settle_steps=1)
    _feed(m, 5 * STEP + 10)
    assert m.end_cycle is None and m.end_reason == "" and m.steps == 5
    assert m.summary()["impact_cycles_after_end"] == []


def test_a_duration_ends_at_the_first_phase_at_or_past_it(model):
    period = 0.0015
    m = WalkMonitor(model, period_s=period, end_time_s=(2 * STEP + 50) * period, end_steps=100)
    _feed(m, 4 * STEP)
    assert m.end_reason == "duration" and m.end_cycle == 2 * STEP + 50
    assert m.steps == 2 and m.impact_cycles_after_end == [3 * STEP]


def test_a_fall_past_the_end_is_not_the_walks(model):
    m = WalkMonitor(model, end_steps=2)
    _feed(m, 3 * STEP, fall_at=2 * STEP + 20)
    assert m.end_reason == "steps" and not m.fell and m.fall_reason == ""


def test_a_fall_before_the_nth_impact_ends_the_walk_there(model):
    m = WalkMonitor(model, end_steps=3)
    _feed(m, 4 * STEP, fall_at=2 * STEP + 20)
    assert m.fell and m.end_reason == "fell" and m.end_cycle == 2 * STEP + 20
    assert m.steps == 2 and m.impact_cycles_after_end == [3 * STEP]


def test_a_truth_fall_seen_ahead_of_the_phases_gives_way_to_an_earlier_nth_impact(model):
    """Truth of sample k can arrive before the phase of an earlier sample: the earlier end wins."""
    m = WalkMonitor(model, end_steps=1)
    q = np.array([0.0, 0.76, 0.1, 0.2, -0.3, 0.1, -0.4])
    m.on_truth(STEP + 5, np.array([0.0, 0.3, 0.1, 0.2, -0.3, 0.1, -0.4]))   # a fall, 5 samples after the impact
    assert m.fell and m.end_cycle == STEP + 5
    m.on_phase(STEP, PHASE_SINGLE_RIGHT, PHASE_SINGLE_LEFT, True, 1, truth_before=(q, np.zeros(7)))
    assert m.end_reason == "steps" and m.end_cycle == STEP and m.steps == 1
    assert not m.fell and m.fall_reason == ""


def test_the_commutations_fall_ends_the_walk(model):
    m = WalkMonitor(model, end_steps=10)
    m.on_phase(7, PHASE_FALLEN, PHASE_SINGLE_LEFT, True, 0, reason="hip low")
    assert m.fell and m.end_reason == "fell" and m.end_cycle == 7 and m.fall_reason == "hip low"
