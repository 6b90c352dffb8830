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
from rabbit_description.urdf import JOINT_NAMES
from rabbit_control.nodes.specs import ENCODER_DRIVER
from rabbit_runtime.executor import run_node
from rabbit_runtime.node import RabbitNode
from rabbit_runtime.window import CycleWindowConfig, Supervisor, with_window


class EncoderDriverNode(RabbitNode):
    SPEC = with_window(ENCODER_DRIVER)

    def __init__(self, **kwargs):
        super().__init__(self.SPEC, **kwargs)
        self.core = EncoderDriver(self.robot_parameters, self.config(EncoderDriverConfig))
        self.pub_joints = self.advertise(JointState, topics.JOINT_STATES)
        self.pub_contacts = self.advertise(ContactState, topics.CONTACTS)
        self.subscribe(RawSensors, topics.HW_SENSORS, self.on_sensors)
        self._js = JointState()
        self._js.name = list(JOINT_NAMES)
        self._cs = ContactState()
        self._last_cycle = -1
        self.supervisor = Supervisor(self, self.config(CycleWindowConfig).cycle_window, owned=(topics.HW_SENSORS,))

    def on_sensors(self, msg: RawSensors) -> None:
        if msg.cycle == self._last_cycle:  # the bridge re-published a sample: re-send our answer, compute nothing
            self.pub_joints.publish(self._js)
            self.pub_contacts.publish(self._cs)
            return
        if not self.supervisor.take(topics.HW_SENSORS, "cycle", msg.cycle):
            return   # outside the window: rejected and reported (or a duplicate); "now" does not move
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        try:
            out = self.core.step(t, int(msg.cycle), joint_counts=msg.joint_counts, motor_counts=msg.motor_counts,
                                 torso_counts=msg.torso_counts, boom_surge_counts=msg.boom_surge_counts,
                                 boom_pitch_counts=msg.boom_pitch_counts, contact=tuple(msg.contact))
        except InputError as exc:
            self.diag.error("rejected_samples", f"{topics.HW_SENSORS} (cycle {msg.cycle}): {exc}")
            return
        js, cs = self._js, self._cs
        js.header.stamp = msg.header.stamp
        js.position = out.position.tolist()
        js.velocity = out.velocity.tolist()
        cs.header.stamp = msg.header.stamp
        cs.cycle = out.cycle
        cs.raw = list(out.raw_contact)
        cs.contact = list(out.contact)
        cs.bounces = list(out.bounces)
        self._last_cycle = out.cycle
        self.pub_joints.publish(js)
        self.pub_contacts.publish(cs)
        if out.gap:
            self.diag.count("gaps")
        self.diag.tick(out.cycle, msg.header.stamp, {"missed_cycles": out.missed_cycles, "bounces_left": out.bounces[0],
                                                     "bounces_right": out.bounces[1]})


def main(args=None) -> int:
    return run_node(EncoderDriverNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
