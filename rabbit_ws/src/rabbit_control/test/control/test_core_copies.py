"""A deep copy of a core (copy.deepcopy: what the closed-loop Poincare analysis does to the whole
offline loop) steps exactly as the original from there on. The cores keep views of their own
buffers for the per-cycle step; a copy must rebuild them, not hold arrays of their own."""
import copy
import numpy as np
import pytest

from rabbit_control.commutation import LegCommutation
from rabbit_control.control import ControllerConfig, HzdController
from rabbit_control.driver import EncoderDriver
from rabbit_control.estimation import Estimator
from rabbit_control.graph.offline import OfflineRun
from rabbit_control.graph.scenario import Scenario
from rabbit_control.hzd.gait import library_gait_path, load_gait
from rabbit_description.model import RabbitModel
from rabbit_description.parameters import load_parameters

P = load_parameters()
GAIT = load_gait(library_gait_path("walk_0p75"))


def _same(a, b):
    for name in vars(a):
        x, y = getattr(a, name), getattr(b, name)
        if isinstance(x, np.ndarray):
            assert x.tolist() == y.tolist(), name
        else:
            assert x == y or (x != x and y != y), name


@pytest.mark.parametrize("law, feedforward", [("pd", False), ("pd", True), ("iol", False)])
def test_deep_copies_of_every_core_step_as_the_originals(law, feedforward):
    run = OfflineRun(GAIT, P, controller_config=ControllerConfig(law=law, pd_feedforward=feedforward),
                     scenario=Scenario(start="orbit"))
    inputs = {"driver": [], "estimator": [], "commutation": [], "controller": []}
    for name, core in (("driver", run.driver), ("estimator", run.estimator), ("commutation", run.commutation),
                       ("controller", run.controller)):
        step = core.step

        def recorded(*a, _step=step, _acc=inputs[name], **k):
            _acc.append((a, k))
            return _step(*a, **k)
        core.step = recorded
    run.run(steps=3)
    # fresh cores fed the recorded inputs; copied half-way; both go on alike
    cores = {"driver": EncoderDriver(P), "estimator": Estimator(run.rabbit), "commutation": LegCommutation(P, GAIT),
             "controller": HzdController(run.rabbit, GAIT, ControllerConfig(law=law, pd_feedforward=feedforward))}
    cores["commutation"].request_walk()
    for name, core in cores.items():
        calls = inputs[name]
        half = len(calls) // 2
        for a, k in calls[:half]:
            core.step(*a, **k)
        twin = copy.deepcopy(core)
        for a, k in calls[half:]:
            _same(core.step(*a, **k), twin.step(*a, **k))


def test_a_copied_estimator_and_slope_keep_writing_through_their_own_buffers():
    est = Estimator(RabbitModel(P))
    twin = copy.deepcopy(est)
    assert np.shares_memory(twin._v_angles, twin._v) and not np.shares_memory(twin._v, est._v)
    drv = copy.deepcopy(EncoderDriver(P))
    slope = drv._slope
    assert np.shares_memory(slope._newest, slope._buf) and np.shares_memory(slope._fits[-1][1], slope._buf)
    ctl = copy.deepcopy(HzdController(est.rabbit, GAIT, ControllerConfig(law="iol")))
    dyn = ctl.dynamics
    assert np.shares_memory(dyn._D, dyn._K) and np.shares_memory(dyn._rhs_nle, dyn._rhs)
    assert np.shares_memory(dyn._v_angles, dyn._v)
