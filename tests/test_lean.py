"""The lean hot path (issue 11) sends what the typed shells sent: every control-path message the
nodes and the bridge publish as codec-encoded bytes decodes with rclpy's deserialize_message to the
values the typed path put into its message objects.

One recorded lockstep walk per arrangement (processes, composed), against the offline loop of the
same cores: for each cycle the typed messages are built from the cores' outputs exactly as the
typed shells built them (the code before issue 11), and compared field by field -- bit for bit,
NaN included (``repr`` of the plain values) -- with the recorded bytes decoded by rclpy. The cores
get the shells' time (``sec + nanosec * 1e-9`` of the stamp), not the offline loop's ``k * period``.
"""
from __future__ import annotations

from typing import Dict, List

import pytest

from walking import walk

pytestmark = pytest.mark.graph

PERIOD_S = 0.0015


def _typed_reference(n_cycles: int) -> Dict[str, Dict[int, object]]:
    """topic -> cycle -> the message object the typed shells would have published for that cycle."""
    from rabbit_msgs.msg import ContactState, GaitPhase, HybridState, HzdStatus, MotorCommand, RawSensors
    from sensor_msgs.msg import JointState

    from rabbit_control.graph.offline import OfflineRun
    from rabbit_control.graph.scenario import Scenario
    from rabbit_control.graph.bringup import WalkOptions
    from rabbit_control.hzd.gait import library_gait_path, load_gait
    from rabbit_description.parameters import load_parameters
    from rabbit_description.urdf import JOINT_NAMES
    from rabbit_runtime.topics import absolute as T   # the recording's names
    from rabbit_runtime.cycles import default_clock

    clock = default_clock()
    p = load_parameters()
    run = OfflineRun(load_gait(library_gait_path(WalkOptions().gait), expected_fingerprint=p.fingerprint()), p,
                     scenario=Scenario(start="orbit"))
    ref: Dict[str, Dict[int, object]] = {t: {} for t in (T.HW_SENSORS, T.JOINT_STATES, T.CONTACTS, T.STATE, T.PHASE,
                                                          T.HW_COMMAND, T.HZD_STATUS)}
    driver_step, read_sensors = run.driver.step, run.sim.read_sensors

    def sensors():
        r = read_sensors()
        k = run.sim.cycle
        if k not in ref[T.HW_SENSORS]:
            m = RawSensors()
            clock.set_stamp(m.header, k)
            m.cycle = k
            m.joint_counts, m.motor_counts = r.joint_counts, r.motor_counts
            m.torso_counts, m.boom_surge_counts, m.boom_pitch_counts = (r.torso_counts, r.boom_surge_counts,
                                                                        r.boom_pitch_counts)
            m.contact = list(r.contact)
            ref[T.HW_SENSORS][k] = m
        return r

    def driver(t, k, **kw):
        out = driver_step(t, k, **kw)
        js = JointState()
        clock.set_stamp(js.header, k)
        js.name = list(JOINT_NAMES)
        js.position, js.velocity = out.position.tolist(), out.velocity.tolist()
        cs = ContactState()
        clock.set_stamp(cs.header, k)
        cs.cycle = out.cycle
        cs.raw, cs.contact, cs.bounces = list(out.raw_contact), list(out.contact), list(out.bounces)
        ref[T.JOINT_STATES][k], ref[T.CONTACTS][k] = js, cs
        return out

    def on_cycle(k, est, ph, out):
        m = HybridState()
        clock.set_stamp(m.header, k)
        m.cycle, m.stance_leg = est.cycle, est.stance_leg
        m.q, m.v = est.q, est.v
        m.theta, m.theta_dot, m.sigma = est.theta, est.theta_dot, est.sigma
        m.com, m.com_velocity = est.com, est.com_velocity
        m.hip, m.hip_velocity = est.hip, est.hip_velocity
        m.swing_foot, m.swing_foot_velocity = est.swing_foot, est.swing_foot_velocity
        m.boom_height_error, m.valid = est.boom_height_error, est.valid
        g = GaitPhase()
        clock.set_stamp(g.header, k)
        g.cycle = k
        g.phase, g.previous_phase = int(ph.phase), int(ph.previous_phase)
        g.transition, g.step, g.time_in_phase = ph.transition, ph.step, ph.time_in_phase
        g.theta_at_transition, g.reason = ph.theta_at_transition, ph.reason
        cmd, st = MotorCommand(), HzdStatus()
        clock.set_stamp(cmd.header, k)
        clock.set_stamp(st.header, k)
        cmd.cycle = st.cycle = k
        cmd.effort = out.effort
        cmd.mode = st.mode = out.mode
        st.gait, st.theta, st.s = out.gait, out.theta, out.s
        st.y, st.dy, st.h_desired, st.h_actual = out.y, out.dy, out.h_desired, out.h_actual
        st.torso_offset, st.saturated = out.torso_offset, out.saturated
        ref[T.STATE][k], ref[T.PHASE][k], ref[T.HW_COMMAND][k], ref[T.HZD_STATUS][k] = m, g, cmd, st

    # the shells' time: t = sec + nanosec * 1e-9 of the sample's stamp (the offline loop's k * period differs in
    # the last bit for some k, which shows in GaitPhase.time_in_phase)
    def shell_time(step):
        def at(t, k, *a, **kw):
            sec, nsec = clock.time(k)
            return step(sec + nsec * 1e-9, k, *a, **kw)
        return at

    run.estimator.step = shell_time(run.estimator.step)
    run.commutation.step = shell_time(run.commutation.step)
    run.controller.step = shell_time(run.controller.step)
    driver_step = shell_time(driver_step)
    run.driver.step, run.sim.read_sensors = driver, sensors
    run.run(steps=100, max_time_s=n_cycles * PERIOD_S, on_cycle=on_cycle)
    return ref


def _plain(codec, msg) -> str:
    """Every leaf field of a message object as exact text (repr: bit-exact floats, NaN, -0.0)."""
    return repr(codec.from_message(msg))


def _recorded(bag, topic: str, msg_type) -> Dict[int, List[object]]:
    """cycle -> every message recorded on ``topic`` for it (re-sent answers included), decoded by rclpy."""
    from rclpy.serialization import deserialize_message

    from rabbit_control.recording.reader import BagReader
    from rabbit_runtime.cycles import default_clock
    clock = default_clock()
    out: Dict[int, List[object]] = {}
    for m in BagReader(bag).messages([topic]):
        msg = deserialize_message(m.data, msg_type)
        c = int(msg.cycle) if hasattr(msg, "cycle") else clock.cycle_of(msg.header.stamp)
        out.setdefault(c, []).append(msg)
    return out


@pytest.mark.parametrize("container", ["processes", "composed"])
def test_lean_bytes_decode_with_rclpy_to_the_typed_paths_values(tmp_path, ros_domain, container):
    from rabbit_msgs.msg import ContactState, GaitPhase, HybridState, HzdStatus, MotorCommand, RawSensors
    from sensor_msgs.msg import JointState

    from rabbit_runtime.topics import absolute as T   # the recording's names
    from rabbit_runtime.codec import codec_for

    bag = tmp_path / f"{container}.mcap"
    s = walk(tmp_path, container, steps=2, container=container, record=str(bag), start="orbit")
    assert not s["fell"]
    types = {T.HW_SENSORS: RawSensors, T.JOINT_STATES: JointState, T.CONTACTS: ContactState, T.STATE: HybridState,
             T.PHASE: GaitPhase, T.HW_COMMAND: MotorCommand, T.HZD_STATUS: HzdStatus}
    recorded = {t: _recorded(bag, t, cls) for t, cls in types.items()}
    n = min(max(r) for r in recorded.values()) + 1
    assert n > 500
    ref = _typed_reference(n)
    for topic, cls in types.items():
        codec = codec_for(cls)
        rec, exp = recorded[topic], ref[topic]
        cycles = [k for k in range(n) if k in exp]
        assert len(cycles) > 500, topic
        missing = [k for k in cycles if k not in rec]
        assert not missing, f"{topic}: cycles {missing[:5]} not recorded"
        for k in cycles:
            want = _plain(codec, exp[k])
            for got in rec[k]:     # a re-sent answer must be the same message
                assert _plain(codec, got) == want, f"{topic} cycle {k}: {_plain(codec, got)} != typed {want}"
