"""The bridge's real-time loop with a commander that always answers late (3 ms, two periods).

What is checked is the bookkeeping, not the machine's speed: a 3 ms answer can never beat
a 1.5 ms deadline, so every period after the first is a miss and every answer is late,
whatever the load; and the late_commands policy decides whether those answers act.

The watchdog, with a commander that answers every sample, falls silent for 200 cycles, then
answers again: after watchdog_cycles silent ticks the periods get u = -K qdot (checked period
by period from /rabbit/sim/plant and /rabbit/sim/joint_states), until the commander's
commands act again; the trip is counted and reported on /diagnostics.
"""
import json
import time

import pytest
from bridge_harness import commander, isolated_domain, start_bridge

pytestmark = pytest.mark.graph

CYCLES = 300
DELAY_S = 0.003


def _run(tmp_path, policy: str) -> dict:
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rabbit_msgs.msg import MotorCommand, RawSensors

    from rabbit_control.graph.processes import ProcessGroup, ros_args

    log_dir = tmp_path / policy
    final = log_dir / "final.json"
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
    due = []   # (time to answer, cycle)
    seen = set()

    def on_sensors(m):
        if m.cycle not in seen:
            seen.add(m.cycle)
            due.append((time.monotonic() + DELAY_S, int(m.cycle)))

    with commander("late_commander", qos) as (node, pub, ex):
        node.create_subscription(RawSensors, "/rabbit/hw/sensors", on_sensors, qos)
        with ProcessGroup(log_dir) as group:
            group.start("sim_bridge", "rabbit_sim_bridge", "sim_bridge",
                        ros_args("sim_bridge", {"mode": "realtime", "executor": "events",
                                                "max_cycles": CYCLES, "final_status_file": str(final),
                                                "late_commands": policy, "joint_friction": False,
                                                "wait_for_start": True}))
            t0 = start_bridge(node, ex, pub)
            while max(seen, default=-1) < CYCLES and time.monotonic() - t0 < 60:
                ex.spin_once(timeout_sec=0.0005)
                now = time.monotonic()
                while due and due[0][0] <= now:
                    _, cycle = due.pop(0)
                    pub.publish(MotorCommand(cycle=cycle, effort=[0.5, 0.0, 0.5, 0.0],
                                             mode=MotorCommand.MODE_PASSIVE))
                group.check_alive()  # the bridge stays up after max_cycles, as in lockstep
            group.stop()
    return json.loads(final.read_text())


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("rt_bridge")
    with isolated_domain():
        return {p: _run(tmp, p) for p in ("hold", "drop")}


def test_every_period_after_the_first_is_a_miss_and_every_answer_late(runs):
    for policy, f in runs.items():
        assert f["cycle"] == CYCLES, policy
        assert f["realtime_ticks"] >= f["cycle"], policy
        assert f["commands_missing"] >= f["cycle"] - 1, policy   # only sample 0 (held until answered) is on time
        # every answer that reached the bridge (the commander, best effort, sees only some samples) was
        # late, and each counted once in the latency too: none can be under the commander's delay
        assert f["latency_samples"] > 10, policy
        assert f["commands_late"] == f["latency_samples"], policy
        assert f["latency_p50_ms"] >= DELAY_S * 1e3, policy


def test_late_commands_are_held_from_the_next_tick_or_dropped(runs):
    hold, drop = runs["hold"], runs["drop"]
    assert drop["commands_applied"] == 1           # the answer to sample 0; no late one ever acts
    # held: each late answer acts from the next tick (unless a newer one came before that tick)
    assert hold["commands_applied"] >= 0.5 * hold["latency_samples"] > 5


# ---- the watchdog: a commander that falls silent, then resumes ------------------------------------
WD_CYCLES = 5          # watchdog_cycles (7.5 ms)
WD_K = 20.0            # watchdog_damping_nms_rad
SILENT = (200, 400)    # the commander ignores the samples of these cycles
WD_END = 600


def _effort_of(cycle: int) -> list:
    """The commander's answer to ``cycle``: recognisable (the last three values) and telling its cycle."""
    return [2.0 + 1e-3 * cycle, -1.0, 1.5, -0.5]


def _cycle_of_effort(effort) -> int:
    """The cycle of the command held over a period, or -1 if it is not a commander's effort."""
    if list(effort[1:]) != [-1.0, 1.5, -0.5]:
        return -1
    return int(round((effort[0] - 2.0) * 1e3))


def _run_silent_commander(tmp_path) -> dict:
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rabbit_msgs.msg import MotorCommand, PlantState, RawSensors
    from sensor_msgs.msg import JointState

    from rabbit_control.graph.processes import ProcessGroup, ros_args
    from rabbit_runtime.cycles import default_clock
    from rabbit_runtime.qos import diagnostics_qos

    clock = default_clock()
    log_dir = tmp_path / "watchdog"
    final = log_dir / "final.json"
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
    observe = QoSProfile(depth=2000, reliability=ReliabilityPolicy.BEST_EFFORT)
    seen, plant, velocity, diagnostics = set(), {}, {}, []
    with commander("silent_commander", qos) as (node, pub, ex):
        def on_sensors(m):
            c = int(m.cycle)
            if c in seen:
                return
            seen.add(c)
            if not SILENT[0] <= c < SILENT[1]:
                pub.publish(MotorCommand(cycle=c, effort=_effort_of(c), mode=MotorCommand.MODE_PASSIVE))

        node.create_subscription(RawSensors, "/rabbit/hw/sensors", on_sensors, qos)
        node.create_subscription(PlantState, "/rabbit/sim/plant",
                                 lambda m: plant.__setitem__(int(m.cycle), list(m.applied_effort)), observe)
        node.create_subscription(JointState, "/rabbit/sim/joint_states",
                                 lambda m: velocity.__setitem__(clock.cycle_of(m.header.stamp), list(m.velocity)),
                                 observe)
        node.create_subscription(DiagnosticArray, "/diagnostics", diagnostics.append, diagnostics_qos())
        with ProcessGroup(log_dir) as group:
            group.start("sim_bridge", "rabbit_sim_bridge", "sim_bridge",
                        ros_args("sim_bridge", {"mode": "realtime", "executor": "events",
                                                "max_cycles": WD_END + 50, "final_status_file": str(final),
                                                "joint_friction": False, "watchdog_cycles": WD_CYCLES,
                                                "watchdog_torque": "damping", "watchdog_damping_nms_rad": WD_K,
                                                "wait_for_start": True}))
            t0 = start_bridge(node, ex, pub, publishing=("/rabbit/sim/plant",), settle_spins=10)
            while max(seen, default=-1) < WD_END and time.monotonic() - t0 < 60:
                ex.spin_once(timeout_sec=0.0005)
                group.check_alive()
            for _ in range(20):
                ex.spin_once(timeout_sec=0.02)
            group.stop()
    return {"final": json.loads(final.read_text()), "plant": plant, "velocity": velocity,
            "diagnostics": diagnostics}


@pytest.fixture(scope="module")
def silent_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("rt_watchdog")
    with isolated_domain(localhost_only=True):   # no command from another host's graph
        return _run_silent_commander(tmp)


def _periods(run) -> dict:
    """The effort held over period j (from the PlantState of sample j + 1), for every period observed."""
    return {c - 1: e for c, e in run["plant"].items() if c >= 1}


def test_watchdog_applies_the_damping_law_within_watchdog_cycles_of_the_last_command(silent_run):
    periods, v = _periods(silent_run), silent_run["velocity"]
    in_silence = [j for j in sorted(periods) if SILENT[0] <= j < SILENT[1] + 50]
    safe = [j for j in in_silence if _cycle_of_effort(periods[j]) < 0]
    assert len(safe) > 100, (f"only {len(safe)} periods without a commander's effort in the silence "
                             f"({len(periods)} periods observed); final counters {silent_run['final']}")
    # the trip: the first safe period after a commander's one (a loaded machine may have tripped it before too)
    j_s = next(j for j in safe if j - 1 in periods and _cycle_of_effort(periods[j - 1]) >= 0)
    # the command held just before: it acted from some period j_a on, then held for watchdog_cycles - 1 periods
    held = _cycle_of_effort(periods[j_s - 1])
    assert 0 <= held < SILENT[0]
    j_a = min(j for j, e in periods.items() if _cycle_of_effort(e) == held)
    assert all(j in periods for j in range(j_a, j_s)), "observation gap around the trip"
    assert j_s - j_a == WD_CYCLES
    # every safe period: u = -K qdot at the period's start (joint friction off: applied = motor torque), not the
    # last command held
    checked = 0
    for j in safe:
        if j in v:
            expected = [max(-150.0, min(150.0, -WD_K * w)) for w in v[j][3:]]
            assert periods[j] == pytest.approx(expected, abs=1e-9), j
            checked += 1
    assert checked > 100
    assert max(abs(w) for j in safe if j in v for w in v[j][3:]) > 0.05   # the joints move: damping is not zero
    assert any(abs(periods[j][0] - periods[j_s - 1][0]) > 1e-3 for j in safe)  # it is not the held command


def test_watchdog_clears_when_the_commander_resumes_and_is_reported(silent_run):
    final, periods = silent_run["final"], _periods(silent_run)
    assert final["watchdog_trips"] >= 1
    assert final["cycles_under_watchdog"] >= 100
    assert not final["watchdog_active"]
    # the commander's answers act again after the silence
    resumed = [j for j, e in periods.items() if _cycle_of_effort(e) >= SILENT[1]]
    assert len(resumed) > 100
    # reported on /diagnostics as an error naming the topic and the commander
    errors = [s for a in silent_run["diagnostics"] for s in a.status
              if s.level == b"\x02" and "watchdog tripped" in s.message]
    assert errors, "no watchdog error on /diagnostics"
    assert "/rabbit/hw/command" in errors[0].message and "/silent_commander" in errors[0].message
