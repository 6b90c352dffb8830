"""Node `encoder_driver`: RawSensors -> measured joint states and debounced contacts.

    ros2 run rabbit_control encoder_driver --ros-args -p use_sim_time:=true

Subscribes /rabbit/hw/sensors (rabbit_msgs/RawSensors); publishes /rabbit/joint_states
(sensor_msgs/JointState: base_x, base_z from the boom, base_pitch from the torso
encoder, the four joints; velocities estimated, NaN until the filter is primed) and
/rabbit/contacts (rabbit_msgs/ContactState). The conversions, filter and debounce are
rabbit_control.driver.EncoderDriver; parameters are its config's fields.
"""
from __future__ import annotations

from rabbit_msgs.msg import ContactState, RawSensors
from sensor_msgs.msg import JointState

from rabbit_control.driver.encoder_driver import EncoderDriver, EncoderDriverConfig
from rabbit_control.errors import InputError
from rabbit_runtime import topics
from rabbit_control.nodes.specs import ENCODER_DRIVER
from rabbit_runtime.executor import run_node
from rabbit_runtime.codec import joint_state_codec
from rabbit_runtime.lean import as_record, codec_of
from rabbit_runtime.node import RabbitNode
from rabbit_runtime.window import CycleWindowConfig, Supervisor, with_window


class EncoderDriverNode(RabbitNode):
    SPEC = with_window(ENCODER_DRIVER)
    lean_clock = True   # sim time from the samples' stamps (rabbit_runtime.lean.SampleClock)

    def __init__(self, **kwargs):
        super().__init__(self.SPEC, **kwargs)
        self.core = EncoderDriver(self.robot_parameters, self.config(EncoderDriverConfig))
        # the lean hot path: raw CDR in, codec records out (rabbit_runtime.lean)
        self.pub_joints = self.advertise_records(JointState, topics.JOINT_STATES)
        self.pub_contacts = self.advertise_records(ContactState, topics.CONTACTS)
        self._in = codec_of(RawSensors)
        self._JS = joint_state_codec().Record
        self._names = joint_state_codec().defaults().name   # the codec's template (spliced in whole)
        self._CS = codec_of(ContactState).Record
        self.subscribe_records(RawSensors, topics.HW_SENSORS, self.on_sensors)
        self._js = self._JS(0, 0, "", self._names, (), (), ())
        self._cs = self._CS(0, 0, "", 0, (False, False), (False, False), (0, 0))
        self._last_cycle = -1
        self._faults_seen = 0   # sensor faults of the core already on /diagnostics
        self.supervisor = Supervisor(self, self.config(CycleWindowConfig).cycle_window, owned=(topics.HW_SENSORS,))
        self.follow_window(self.supervisor)

    def on_sensors(self, msg) -> None:
        """A RawSensors sample: a codec record (the raw subscription) or a message object (tools, tests)."""
        if type(msg) is not self._in.Record:
            msg = as_record(self._in, msg)
        cycle = msg.cycle
        if cycle == self._last_cycle:  # the bridge re-published a sample: re-send our answer, compute nothing
            self.pub_joints.publish(self._js)
            self.pub_contacts.publish(self._cs)
            return
        if not self.supervisor.take(topics.HW_SENSORS, "cycle", cycle):
            return   # outside the window: rejected and reported (or a duplicate); "now" does not move
        sec, nsec = msg.header_stamp_sec, msg.header_stamp_nanosec
        t = sec + nsec * 1e-9
        try:
            out = self.core.step(t, int(cycle), joint_counts=msg.joint_counts, motor_counts=msg.motor_counts,
                                 torso_counts=msg.torso_counts, boom_surge_counts=msg.boom_surge_counts,
                                 boom_pitch_counts=msg.boom_pitch_counts, contact=msg.contact)
        except InputError as exc:
            self.sample_time(sec, nsec)
            self.diag.error("rejected_samples", f"{self.name_of(topics.HW_SENSORS)} (cycle {cycle}): {exc}")
            return
        self._js = js = self._JS(sec, nsec, "", self._names, out.position.tolist(), out.velocity.tolist(), ())
        self._cs = cs = self._CS(sec, nsec, "", out.cycle, tuple(out.raw_contact), tuple(out.contact),
                                 tuple(out.bounces))
        self._last_cycle = out.cycle
        self.pub_joints.publish(js)
        self.pub_contacts.publish(cs)
        self.sample_time(sec, nsec)   # after the answer: the clock is off the critical path (nothing above reads it)
        if len(self.core.faults) != self._faults_seen:   # a sensor fault: rare, reported at once
            self._report_faults((sec, nsec))
        if out.gap:
            self.diag.count("gaps")
        if self.diag.due(out.cycle):
            self.diag.publish((sec, nsec), {"missed_cycles": out.missed_cycles, "bounces_left": out.bounces[0],
                                            "bounces_right": out.bounces[1]})

    def _report_faults(self, stamp) -> None:
        """Every newly declared sensor fault (rabbit_control.supervision.faults) on /diagnostics, now."""
        new = self.core.faults[self._faults_seen:]
        self._faults_seen = len(self.core.faults)
        for f in new:
            self.diag.error("sensor_faults", f.text(), throttle_s=0.0)
            self.diag.level = max(self.diag.level, 1)
        self.diag.publish(stamp, {"sensor_fault_" + f.fault: f"cycle {f.cycle} t {f.t_s:.4f} s value {f.value:+.5f} "
                                  f"{f.unit}" for f in self.core.faults})


def main(args=None) -> int:
    return run_node(EncoderDriverNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
