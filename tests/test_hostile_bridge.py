"""No input crashes the sim bridge (issue 12 item 4, the bridge's inputs): property-based fuzzing of
/rabbit/hw/command and /rabbit/sim/push, driven in-process (the node's callbacks called directly, no
spinning: deterministic and fast). After each burst of hostile inputs the bridge is alive, every
rejection names the topic and the cycle, the plant's state is finite, and the next valid command is
served (the sample advances)."""
import math

import numpy as np
import pytest
import rclpy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rabbit_msgs.msg import MotorCommand, Push

from rabbit_runtime.topics import absolute as topics   # the names recordings and reports give

U64 = 2 ** 64 - 1
COUNT = {"inputs": 0}
floats = st.one_of(st.floats(width=64), st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 0.0, 149.9,
                                                         2000.0, -2000.0, 10.0, 0.25]))
cycles = st.one_of(st.integers(0, U64), st.sampled_from([0, 1, 2 ** 63, U64]))


@pytest.fixture(scope="module")
def bridge():
    from rabbit_sim_bridge.node import SimBridgeNode
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = SimBridgeNode(context=ctx)
    yield node
    node.destroy_node()
    rclpy.try_shutdown(context=ctx)
    print(f"fuzz: {COUNT['inputs']} inputs to sim_bridge")


def _command(cycle, effort, mode=2):
    m = MotorCommand()
    m.cycle = cycle
    m.effort = [float(x) for x in effort]
    m.mode = mode
    return m


@given(data=st.data())
@settings(max_examples=300, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_fuzz_sim_bridge_commands_and_pushes(bridge, data):
    for _ in range(data.draw(st.integers(1, 6))):
        if data.draw(st.booleans()):
            c = data.draw(st.one_of(cycles, st.just(bridge.sim.cycle)))
            effort = data.draw(st.lists(floats, min_size=4, max_size=4))
            rejected = bridge.sim.counters.rejected
            bridge.on_command(_command(c, effort, data.draw(st.integers(0, 255))))
            if bridge.sim.counters.rejected > rejected:
                assert topics.HW_COMMAND in bridge.diag.last_error and str(c) in bridge.diag.last_error
        else:
            p = Push()
            p.force.x, p.force.z, p.duration = data.draw(floats), data.draw(floats), data.draw(floats)
            bridge.on_push(p)
        COUNT["inputs"] += 1
    t = bridge.sim.truth()
    assert all(math.isfinite(x) for x in (*t.q, *t.v)), "the plant never integrates a non-finite value"
    k = bridge.sim.cycle
    bridge.on_command(_command(k, np.zeros(4)))
    assert bridge.sim.cycle == k + 1 or bridge.lock.stopped, "the next valid command is served"
