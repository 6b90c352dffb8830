"""HzdController.speculate / step_confirmed: the command computed before the cycle's phase is in
(with the previous cycle's phase as the guess) and confirmed by the real phase is the command of
one plain ``step`` with the real phase, bit for bit, and leaves the controller in the same state --
on hits, on misses (the transitions, where the phase changes), around gait switches and torso
offset requests that come between the guess and the confirmation, and through safe cycles.

The check runs inside the offline loop (the graph's lockstep reference): at every cycle a twin
controller speculates with the previous cycle's phase, then confirms with the real one, and its
output and state are compared with the loop's own controller, which steps plainly."""
from types import SimpleNamespace

import numpy as np
import pytest

from rabbit_control.control import ControllerConfig, HzdController
from rabbit_control.graph.offline import OfflineRun
from rabbit_control.graph.scenario import Scenario
from rabbit_control.hzd.gait import library_gait_path, load_gait
from rabbit_description.parameters import load_parameters

P = load_parameters()
GAIT = load_gait(library_gait_path("walk_0p75"))
BOOKKEEPING = {"speculation_hits", "speculation_misses", "_speculation"}


def _same_output(a, b, k):
    da, db = vars(a), vars(b)
    assert da.keys() == db.keys()
    for name, x in da.items():
        y = db[name]
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.tobytes() == y.tobytes(), f"cycle {k}: {name} {x} != {y}"
        else:
            assert type(x) is type(y) and (x == y or (x != x and y != y)), f"cycle {k}: {name} {x!r} != {y!r}"


def _same_state(a: HzdController, b: HzdController, k):
    """Every attribute the controller carries, except the speculation's own bookkeeping."""
    for name, x in vars(a).items():
        if name in BOOKKEEPING:
            continue
        y = vars(b)[name]
        if isinstance(x, (int, float, str, bool, type(None))):
            assert type(x) is type(y) and (x == y or (x != x and y != y)), f"cycle {k}: {name} {x!r} != {y!r}"
        elif isinstance(x, tuple) and name == "_blend":
            assert repr(x) == repr(y), f"cycle {k}: _blend"
    assert (a._gait.name, a._pending and a._pending.name) == (b._gait.name, b._pending and b._pending.name)


class Twin:
    """Stands in for the loop's controller: the plain one answers; the twin speculates, then confirms."""

    def __init__(self, plain: HzdController, twin: HzdController, between=None):
        self.plain, self.twin, self.between = plain, twin, between or {}
        self.guess = None

    def step(self, t, k, est, ph):
        if self.guess is not None:
            self.twin.speculate(t, k, est, self.guess)
        act = self.between.get(k)
        if act is not None:            # a request between the estimate and the phase (service, parameter)
            act(self.plain)
            act(self.twin)
        out = self.plain.step(t, k, est, ph)
        spec = self.twin.step_confirmed(t, k, est, ph)
        _same_output(out, spec, k)
        _same_state(self.plain, self.twin, k)
        self.guess = SimpleNamespace(phase=ph.phase, step=ph.step)   # a copy: what the node keeps of a record
        return out


@pytest.mark.parametrize("law", ["pd", "iol"])
def test_speculated_commands_are_the_plain_ones_through_a_walk(law):
    cfg = ControllerConfig(law=law)
    run = OfflineRun(GAIT, P, controller_config=cfg, scenario=Scenario(start="orbit"))
    twin = HzdController(run.rabbit, GAIT, cfg)
    between = {
        300: lambda c: c.request_gait(GAIT),           # mid-step: takes effect (and blends) at the next impact
        700: lambda c: c.set_torso_offset(0.03),       # slewed at the rate limit over the next cycles
        1500: lambda c: c.set_torso_offset(0.0),
    }
    run.controller = Twin(run.controller, twin, between)
    summary = run.run(steps=8)
    assert summary["steps"] >= 8 and not summary["fell"]
    assert twin.gait_switches == 1
    n = len(run.commands)
    # misses: the transitions (the phase or step changes) and the requests in between; hits: the rest
    assert twin.speculation_misses >= 8 + len(between)
    assert twin.speculation_hits + twin.speculation_misses == n - 1
    assert twin.speculation_hits > 0.95 * n


def test_a_wrong_guess_and_safe_cycles_are_undone_exactly():
    """Guesses that never hold (a phase from another cycle, a step number off by one) and a stale or
    invalid state (the safe command): each speculation is undone and the step computed with the real
    phase; the outputs and the state stay the plain controller's."""
    cfg = ControllerConfig(law="pd")
    run = OfflineRun(GAIT, P, controller_config=cfg, scenario=Scenario(start="orbit"))
    plain, twin = run.controller, HzdController(run.rabbit, GAIT, cfg)
    seen = {"wrong": 0}

    class Wrong(Twin):
        def step(self, t, k, est, ph):
            if 200 <= k < 260:     # the estimate flagged invalid: the safe command, counters move
                est = SimpleNamespace(q=est.q, v=est.v, cycle=est.cycle, valid=False)
            if 400 <= k < 420:     # a stale estimate: answering k with the estimate of k - 50
                est = SimpleNamespace(q=est.q, v=est.v, cycle=est.cycle - 50, valid=True)
            if self.guess is not None and k % 7 == 0:
                self.guess = SimpleNamespace(phase=self.guess.phase, step=self.guess.step + 1)
                seen["wrong"] += 1
            return Twin.step(self, t, k, est, ph)

    run.controller = Wrong(plain, twin)
    summary = run.run(steps=4)
    assert summary["steps"] >= 4
    assert plain.safe_cycles >= 80 and twin.safe_cycles == plain.safe_cycles
    assert twin.speculation_misses >= seen["wrong"] > 50


def test_a_speculation_is_undone_before_a_request_and_never_stacks():
    """Speculating twice (a re-delivered estimate) or requesting in between restores the state first."""
    cfg = ControllerConfig(law="pd")
    run = OfflineRun(GAIT, P, controller_config=cfg, scenario=Scenario(start="orbit"))
    seen = []
    run.run(steps=1, on_cycle=lambda k, est, ph, out: seen.append((k, est, ph)) if len(seen) < 50 else None)
    a, b = HzdController(run.rabbit, GAIT, cfg), HzdController(run.rabbit, GAIT, cfg)
    period = run.sim.config.period_s
    for k, est, ph in seen[:40]:
        t = k * period
        b.speculate(t, k, est, ph)
        b.speculate(t, k, est, ph)            # twice: the first is undone
        _same_output(a.step(t, k, est, ph), b.step_confirmed(t, k, est, ph), k)
        _same_state(a, b, k)
    k, est, ph = seen[40]
    t = k * period
    b.speculate(t, k, est, ph)
    for c in (a, b):
        c.set_torso_offset(0.1)
    _same_output(a.step(t, k, est, ph), b.step_confirmed(t, k, est, ph), k)
    assert b.speculation_hits == 40 and b.speculation_misses == 40 + 1   # each second speculate, the request
