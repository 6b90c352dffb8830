"""What `rabbit walk` gives the bridge per arrangement and mode: the composed real-time bridge polls for its
command (COMPOSED_COMMAND_POLL_S), the others block (docs/PERFORMANCE.md, "The bridge polls for its command
(composed)"); a user's value wins."""
import pytest

from rabbit_control.graph.bringup import (COMPOSED_COMMAND_POLL_FROM_S, COMPOSED_COMMAND_POLL_S, WalkOptions,
                                          graph_parameters)
from rabbit_control.graph.initial import initial_state
from rabbit_control.hzd.gait import library_gait_path, load_gait
from rabbit_description.model import RabbitModel
from rabbit_description.parameters import load_parameters
from rabbit_sim_bridge.config import BridgeConfig


def _bridge(opt: WalkOptions) -> dict:
    p = load_parameters()
    path = str(library_gait_path(opt.gait))
    q0, v0, c0 = initial_state(load_gait(path, expected_fingerprint=p.fingerprint()), "orbit", RabbitModel(p))
    return graph_parameters(opt, path, q0, v0, c0)["sim_bridge"]


@pytest.mark.parametrize("container,mode,poll", [("composed", "realtime", COMPOSED_COMMAND_POLL_S),
                                                 ("processes", "realtime", None), ("composed", "lockstep", None),
                                                 ("processes", "lockstep", None)])
def test_only_the_composed_real_time_bridge_polls_for_its_command(container, mode, poll):
    b = _bridge(WalkOptions(container=container, mode=mode))
    assert b.get("command_poll_s") == poll
    assert b.get("command_poll_from_s") == (COMPOSED_COMMAND_POLL_FROM_S if poll else None)
    # the bridge's own default is off (ros2 run): the poll is the walk's choice for its arrangement
    assert BridgeConfig().command_poll_s == 0.0
    # the window opens before it closes, and closes before the pre-tick spin begins
    assert 0.0 <= COMPOSED_COMMAND_POLL_FROM_S < COMPOSED_COMMAND_POLL_S
    assert COMPOSED_COMMAND_POLL_S + BridgeConfig().spin_margin_s <= 1.5e-3 + 1e-12


def test_a_recording_walk_polls_too():
    # measured both ways (docs/PERFORMANCE.md, rt_walk_cpu.py --record): misses and p50 lower in 4 of 4 pairs
    b = _bridge(WalkOptions(container="composed", mode="realtime", record="out/x.mcap"))
    assert (b["command_poll_from_s"], b["command_poll_s"]) == (COMPOSED_COMMAND_POLL_FROM_S, COMPOSED_COMMAND_POLL_S)


def test_a_users_value_overrides_the_walks(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("sim_bridge:\n  ros__parameters:\n    command_poll_s: 0.0\n")
    b = _bridge(WalkOptions(container="composed", mode="realtime", params_file=str(f)))
    assert b["command_poll_s"] == 0.0


def _params(opt: WalkOptions) -> dict:
    p = load_parameters()
    path = str(library_gait_path(opt.gait))
    q0, v0, c0 = initial_state(load_gait(path, expected_fingerprint=p.fingerprint()), "orbit", RabbitModel(p))
    return graph_parameters(opt, path, q0, v0, c0)


def _fifo(params: dict) -> dict:
    return {n: v.get("realtime_priority") for n, v in params.items()}


def test_a_real_time_walk_runs_the_bridge_then_the_control_nodes_then_the_recorder_on_sched_fifo(monkeypatch):
    import rabbit_control.graph.bringup as bringup
    monkeypatch.setattr(bringup, "realtime_scheduling_permitted", lambda: "permitted")
    nodes = ("encoder_driver", "estimator", "leg_commutation", "hzd_controller")
    got = _fifo(_params(WalkOptions(mode="realtime", record="out/x.mcap")))
    assert got == {"sim_bridge": 80, **{n: 70 for n in nodes}, "recorder": 1}, got
    assert bringup.walk_rt_priority(WalkOptions(mode="realtime"))[0] == 80
    # a priority asked for; 0 = normal scheduling for all; lockstep is always normal
    assert _fifo(_params(WalkOptions(mode="realtime", container="composed", rt_priority=50)))["estimator"] == 40
    assert set(_fifo(_params(WalkOptions(mode="realtime", rt_priority=0))).values()) == {None}
    assert set(_fifo(_params(WalkOptions(mode="lockstep", rt_priority=80, record="out/x.mcap"))).values()) == {None}
    # a user's --set wins over the walk's priorities
    got = _fifo(_params(WalkOptions(mode="realtime", sets=["estimator.realtime_priority=0"])))
    assert got["estimator"] == 0 and got["sim_bridge"] == 80


def test_where_the_os_refuses_sched_fifo_a_real_time_walk_runs_on_normal_scheduling_and_says_why(monkeypatch):
    import rabbit_control.graph.bringup as bringup
    monkeypatch.setattr(bringup, "realtime_scheduling_permitted", lambda: "refused ([Errno 1] Operation not permitted)")
    assert set(_fifo(_params(WalkOptions(mode="realtime"))).values()) == {None}
    prio, why = bringup.walk_rt_priority(WalkOptions(mode="realtime"))
    assert prio == 0 and "Operation not permitted" in why and "normal scheduling" in why
