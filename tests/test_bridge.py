"""The simulator bridge as a ROS 2 process, driven in lockstep by a zero-torque commander."""
import json
import math
import time

import numpy as np
import pytest
from bridge_harness import commander, isolated_domain, start_bridge

pytestmark = pytest.mark.graph

CYCLES = 700  # 1.05 s: enough for the unpowered robot to collapse


def _drive(tmp_path, name, *, nan_at=None):
    """Start sim_bridge (its ros2 run executable); answer every sample with zero torque."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rabbit_msgs.msg import MotorCommand, RawSensors
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from rabbit_control.graph.processes import ProcessGroup, ros_args

    log_dir = tmp_path / name
    final = log_dir / "final.json"
    sensors, clocks, truth = [], [], []
    qos = QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)
    with commander("zero_commander", qos) as (node, pub, ex):
        def on_sensors(m):
            sensors.append(m)   # a re-publication too: recorded, answered again (the bridge ignores duplicates)
            cmd = MotorCommand(cycle=m.cycle, mode=MotorCommand.MODE_PASSIVE)
            cmd.header.stamp = m.header.stamp
            if nan_at is not None and m.cycle == nan_at:
                cmd.effort = [0.0, float("nan"), 0.0, 0.0]
            pub.publish(cmd)

        node.create_subscription(RawSensors, "/rabbit/hw/sensors", on_sensors, qos)
        node.create_subscription(Clock, "/clock", clocks.append, qos)
        node.create_subscription(JointState, "/rabbit/sim/joint_states", truth.append, qos)
        with ProcessGroup(log_dir) as group:
            group.start("sim_bridge", "rabbit_sim_bridge", "sim_bridge",
                        # gear friction off: with it, RABBIT's Coulomb friction (15 N m at the hips) holds the
                        # open stance up without torque
                        ros_args("sim_bridge", {"max_cycles": CYCLES, "final_status_file": str(final),
                                                "joint_friction": False,
                                                "wait_for_start": True, "start_delay_s": 0.3}))
            t0 = start_bridge(node, ex, pub, publishing=("/rabbit/sim/joint_states",), settle_spins=10)
            while (not truth or truth[-1].header.stamp.sec * 1e9 + truth[-1].header.stamp.nanosec < CYCLES * 1.5e6) \
                    and time.monotonic() - t0 < 120:
                ex.spin_once(timeout_sec=0.05)
                group.check_alive()
            for _ in range(10):
                ex.spin_once(timeout_sec=0.02)
            group.stop()
    return sensors, clocks, truth, json.loads(final.read_text())


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("bridge")
    with isolated_domain():
        return [_drive(tmp, name) for name in ("a", "b")]


def test_one_sample_per_command_cycles_consecutive_clock_advancing_1p5_ms(two_runs):
    sensors, clocks, truth, final = two_runs[0]
    cycles = sorted({m.cycle for m in sensors})
    assert cycles == list(range(CYCLES + 1))
    assert final["commands_applied"] == CYCLES and final["commands_rejected"] == 0
    assert final["samples_published"] == CYCLES + 1
    stamps = sorted({c.clock.sec * 10**9 + c.clock.nanosec for c in clocks})
    assert stamps == [k * 1_500_000 for k in range(CYCLES + 1)]


def test_unpowered_robot_collapses_without_a_foot_below_the_ground(two_runs):
    from rabbit_description.model import RabbitModel
    _, _, truth, _ = two_runs[0]
    rabbit = RabbitModel()
    data = rabbit.create_data()
    hip_z = [m.position[1] for m in truth]
    assert hip_z[-1] < hip_z[0] - 0.2, "the robot did not collapse"
    lowest = min(float(rabbit.foot_positions(data, np.array(m.position))[:, 1].min()) for m in truth)
    assert lowest >= -1e-9


def test_two_runs_with_the_same_commands_give_identical_truth(two_runs):
    (_, _, ta, _), (_, _, tb, _) = two_runs
    pa = [(m.header.stamp.sec, m.header.stamp.nanosec, tuple(m.position), tuple(m.velocity)) for m in ta]
    pb = [(m.header.stamp.sec, m.header.stamp.nanosec, tuple(m.position), tuple(m.velocity)) for m in tb]
    assert len(pa) == CYCLES + 1
    assert pa == pb


def test_a_nan_command_is_rejected_counted_and_the_plant_keeps_integrating(tmp_path, ros_domain):
    sensors, _, truth, final = _drive(tmp_path, "nan", nan_at=100)
    assert final["commands_rejected"] == 1 and "not finite" in final["last_error"]
    assert final["commands_applied"] == CYCLES - 1
    assert all(math.isfinite(x) for m in truth for x in m.position)
    assert sorted({m.cycle for m in sensors}) == list(range(CYCLES + 1))


STALL_AT = 50
STALL_TIMEOUT_S = 1.0


def test_a_commander_that_never_answers_a_cycle_is_reported_as_a_stall_naming_topic_and_node(tmp_path, ros_domain):
    """Lockstep: the commander answers samples 0..49, then not 50. Within stall_timeout_s (+ the
    100 ms re-publication timer and some slack) the bridge reports the stall on /rabbit/sim/status,
    naming the input (the command of cycle 50 on /rabbit/hw/command) and the commander's node; the
    stall ends when the answer comes; the final counters keep it."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rabbit_msgs.msg import BridgeStatus, MotorCommand, RawSensors
    from rabbit_control.graph.processes import ProcessGroup, ros_args
    from rabbit_runtime.qos import latched_qos

    final = tmp_path / "final.json"
    qos = QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)
    state = {"answer_stall": False, "first_50_at": None}
    statuses = []
    with commander("stuck_commander", qos) as (node, pub, ex):
        def on_sensors(m):
            if m.cycle == STALL_AT and state["first_50_at"] is None:
                state["first_50_at"] = time.monotonic()
            if m.cycle != STALL_AT or state["answer_stall"]:
                pub.publish(MotorCommand(cycle=m.cycle, mode=MotorCommand.MODE_PASSIVE))

        node.create_subscription(RawSensors, "/rabbit/hw/sensors", on_sensors, qos)
        node.create_subscription(BridgeStatus, "/rabbit/sim/status", lambda m: statuses.append((time.monotonic(), m)),
                                 latched_qos())
        with ProcessGroup(tmp_path / "stall") as group:
            group.start("sim_bridge", "rabbit_sim_bridge", "sim_bridge",
                        ros_args("sim_bridge", {"max_cycles": 2 * STALL_AT, "final_status_file": str(final),
                                                "stall_timeout_s": STALL_TIMEOUT_S, "wait_for_start": True}))
            t0 = start_bridge(node, ex, pub)
            while not any(m.stalled for _, m in statuses) and time.monotonic() - t0 < 60:
                ex.spin_once(timeout_sec=0.05)
                group.check_alive()
            stalled = [(t, m) for t, m in statuses if m.stalled]
            assert stalled, "no stall reported"
            t_report, report = stalled[0]
            waited = t_report - state["first_50_at"]
            assert STALL_TIMEOUT_S - 0.05 < waited < STALL_TIMEOUT_S + 3.0, waited
            assert report.cycle == STALL_AT and report.stalls == 1
            assert f"the command answering sample {STALL_AT} on /rabbit/hw/command" in report.stall_reason
            assert "/stuck_commander" in report.stall_reason
            # the answer comes: the stall ends, the loop goes on
            state["answer_stall"] = True
            while (not statuses or statuses[-1][1].stalled or statuses[-1][1].cycle < 2 * STALL_AT) \
                    and time.monotonic() - t0 < 60:
                ex.spin_once(timeout_sec=0.05)
                group.check_alive()
            assert not statuses[-1][1].stalled and statuses[-1][1].stalls == 1
            assert statuses[-1][1].stall_reason == ""   # the status says the current stall only
            group.stop()
    f = json.loads(final.read_text())
    assert f["stalls"] == 1 and not f["stalled"] and f["cycle"] == 2 * STALL_AT
    assert f["stall_cycle"] == STALL_AT and f["stall_waiting_for"] == "/rabbit/hw/command"
    assert "/stuck_commander" in f["stall_publishers"]
    assert "/stuck_commander" in f["stall_reason"]


def test_a_run_ended_while_stalled_says_so_in_the_final_counters(tmp_path, ros_domain):
    """No answer to sample 0 at all, and the bridge is stopped while it waits: bridge_final.json
    has stalled = true, the reason, the publishers matched and how long it waited."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rabbit_msgs.msg import BridgeStatus
    from rabbit_control.graph.processes import ProcessGroup, ros_args
    from rabbit_runtime.qos import latched_qos

    final = tmp_path / "final.json"
    statuses = []
    with commander("mute_commander", QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)) as (node, pub, ex):
        node.create_subscription(BridgeStatus, "/rabbit/sim/status", statuses.append, latched_qos())
        with ProcessGroup(tmp_path / "mute") as group:
            group.start("sim_bridge", "rabbit_sim_bridge", "sim_bridge",
                        ros_args("sim_bridge", {"final_status_file": str(final), "stall_timeout_s": 0.5}))
            t0 = time.monotonic()
            # the stall is reported after 0.5 s, maybe before the bridge discovered this node; it names the
            # publishers it sees then, and again when they change
            while not any(m.stalled and "/mute_commander" in m.stall_reason for m in statuses) \
                    and time.monotonic() - t0 < 60:
                ex.spin_once(timeout_sec=0.05)
                group.check_alive()
            assert pub.get_subscription_count() == 1
            group.stop()
    f = json.loads(final.read_text())
    assert f["stalled"] and f["stalls"] == 1 and f["cycle"] == 0 and f["stall_cycle"] == 0   # one stall, reported
    # once (its publishers possibly updated)
    assert f["stall_waited_s"] >= 0.5
    assert "/mute_commander" in f["stall_publishers"]   # (a node of an earlier test may linger in discovery)
    assert "the command answering sample 0 on /rabbit/hw/command" in f["stall_reason"]


def test_a_silent_monitor_holds_the_loop_is_named_in_the_stall_and_a_stop_ends_the_run(tmp_path, ros_domain):
    """Lockstep flow control for the walk monitor: with monitor_window_cycles = 20 and no progress on
    /rabbit/monitor/progress the bridge publishes samples 0..20 and holds 21; the stall names the
    monitor's topic, its window and its progress; progress releases the loop (the stall ends); a
    message on /rabbit/sim/stop ends it for good: no sample after the one out, the bridge stays up."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rabbit_msgs.msg import BridgeStatus, MotorCommand, RawSensors
    from std_msgs.msg import Empty, UInt64
    from rabbit_control.graph.processes import ProcessGroup, ros_args
    from rabbit_runtime.qos import command_qos, latched_qos

    window = 20
    final = tmp_path / "final.json"
    qos = QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE)
    seen, statuses = [], []
    with commander("answering_commander", qos) as (node, pub, ex):
        def on_sensors(m):
            seen.append(m.cycle)
            pub.publish(MotorCommand(cycle=m.cycle, mode=MotorCommand.MODE_PASSIVE))

        node.create_subscription(RawSensors, "/rabbit/hw/sensors", on_sensors, qos)
        node.create_subscription(BridgeStatus, "/rabbit/sim/status", statuses.append, latched_qos())
        progress = node.create_publisher(UInt64, "/rabbit/monitor/progress", 10)
        stop = node.create_publisher(Empty, "/rabbit/sim/stop", command_qos())

        def spin_until(cond, what, timeout_s=30.0):
            t0 = time.monotonic()
            while not cond():
                ex.spin_once(timeout_sec=0.05)
                group.check_alive()
                assert time.monotonic() - t0 < timeout_s, what

        with ProcessGroup(tmp_path / "monitor") as group:
            group.start("sim_bridge", "rabbit_sim_bridge", "sim_bridge",
                        ros_args("sim_bridge", {"final_status_file": str(final), "stall_timeout_s": 0.5,
                                                "monitor_window_cycles": window, "status_period_cycles": 10,
                                                "wait_for_start": True}))
            while progress.get_subscription_count() < 1 or stop.get_subscription_count() < 1:
                ex.spin_once(timeout_sec=0.05)
            start_bridge(node, ex, pub)
            spin_until(lambda: any(m.stalled for m in statuses), "no stall while held for the monitor")
            report = next(m for m in statuses if m.stalled)
            assert max(seen) == window and report.cycle == window + 1   # 0..20 out, 21 held
            assert (f"the walk monitor's progress on /rabbit/monitor/progress (sample {window + 1} held while the "
                    f"walk monitor is more than {window} samples behind (monitor_window_cycles); it has consumed 0)"
                    ) in report.stall_reason, report.stall_reason
            assert "/answering_commander" in report.stall_reason
            progress.publish(UInt64(data=window))          # 21 - 20 <= 20 // 2: released, the stall over
            spin_until(lambda: statuses[-1].stalls == 2 and statuses[-1].stalled,
                       "not released by the monitor's progress, or not held again at 41")
            assert max(seen) == 2 * window and statuses[-1].cycle == 2 * window + 1   # 41 - 20 > 20
            assert "it has consumed 20)" in statuses[-1].stall_reason
            stop.publish(Empty())                           # the walk is over: the held sample 41 never goes out
            spin_until(lambda: not statuses[-1].stalled, "no status after the stop")
            n = len(seen)
            t0 = time.monotonic()
            while time.monotonic() - t0 < 1.0:              # stopped: nothing more, no stall reported, still up
                ex.spin_once(timeout_sec=0.05)
            progress.publish(UInt64(data=2 * window))
            ex.spin_once(timeout_sec=0.3)
            assert len(seen) == n and statuses[-1].stalls == 2 and group.procs[0].proc.poll() is None
            group.stop()
    f = json.loads(final.read_text())
    assert f["flow_control_holds"] == {"monitor": 2} and f["held_for"] == ""
    assert f["stalls"] == 2 and not f["stalled"] and f["stall_waiting_for"] == "/rabbit/monitor/progress"
    assert f["samples_published"] == 2 * window + 1 and f["cycle"] == 2 * window + 1 and max(seen) == 2 * window
