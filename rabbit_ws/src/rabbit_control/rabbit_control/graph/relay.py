"""Executable `transport_relay`: the graph's ring of topics with trivial relays in place of the real nodes.

    ros2 run rabbit_control transport_relay bridge  --ros-args -p max_cycles:=5000
    ros2 run rabbit_control transport_relay encoder_driver   (estimator, leg_commutation, hzd_controller)
    ros2 run rabbit_control transport_relay control          # the four relays composed in one process
                                                             # (as control_container: in-process delivery)

The transport limit of `rabbit bench`: every relay subscribes and publishes exactly the
topics, message types, sizes, QoS and cycle joins of the node it stands for, but computes
nothing -- it copies the cycle and the stamp into preallocated messages of the real
sizes. The relay bridge answers the command of cycle k by publishing /clock, the sensors,
the truth and the plant state of cycle k + 1 (lockstep, no plant), and /rabbit/sim/status
every ``status_period_cycles``, as sim_bridge does. Whatever the real graph adds to this
ring's cycle time is compute and the nodes' own bookkeeping.
"""
from __future__ import annotations

import sys
import time
from typing import Optional

from rabbit_msgs.msg import BridgeStatus, ContactState, GaitPhase, HybridState, HzdStatus, MotorCommand, PlantState, RawSensors
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from rabbit_runtime import topics
from dataclasses import dataclass

from rabbit_description.urdf import JOINT_NAMES
from rabbit_runtime.common import node_spec
from rabbit_runtime.join import CycleJoin
from rabbit_runtime.node import RabbitNode
from rabbit_runtime.qos import latched_qos
from rabbit_runtime.settings import setting, validate_config


@dataclass(frozen=True)
class RelayBridgeConfig:
    max_cycles: int = setting(0, "cycles", "stop after this many cycles; 0 = never", lo=0, hi=2**62, integer=True)
    status_period_cycles: int = setting(667, "cycles", "cycles between /rabbit/sim/status messages", lo=1, hi=10**7,
                                        integer=True)
    wait_for_start: bool = setting(False, "bool", "publish sample 0 only after a std_msgs/Empty on /rabbit/sim/start")
    republish_period_s: float = setting(0.1, "s", "re-publish the waiting sample after this much wall time",
                                        lo=0.005, hi=10.0)

    def __post_init__(self) -> None:
        validate_config(self)

ROLES = ("bridge", "encoder_driver", "estimator", "leg_commutation", "hzd_controller")


class RelayBridge(RabbitNode):
    """sim_bridge's topics without a plant: command k in -> sample k + 1 out."""

    def __init__(self, **kwargs):
        super().__init__(node_spec("relay_bridge", RelayBridgeConfig), **kwargs)
        p = self.config(RelayBridgeConfig)
        self.max_cycles, self.status_every = p.max_cycles, p.status_period_cycles
        self.cycle = 0
        self._started = not p.wait_for_start
        self._stopped = False
        self.pub_sensors = self.create_publisher(RawSensors, topics.HW_SENSORS, self.qos)
        self.pub_clock = self.create_publisher(Clock, topics.CLOCK, self.qos)
        self.pub_truth = self.create_publisher(JointState, topics.SIM_JOINT_STATES, self.qos)
        self.pub_plant = self.create_publisher(PlantState, topics.SIM_PLANT, self.qos)
        self.pub_status = self.create_publisher(BridgeStatus, topics.SIM_STATUS, latched_qos())
        self.create_subscription(MotorCommand, topics.HW_COMMAND, self.on_command, self.reader_qos)
        self._sensors, self._clock_msg, self._truth, self._plant = RawSensors(), Clock(), JointState(), PlantState()
        self._truth.name = list(JOINT_NAMES)
        self._truth.position = self._truth.velocity = self._truth.effort = [0.0] * 7
        self._sensors.contact = [True, False]
        self._plant.events = []
        self._status = BridgeStatus(mode="lockstep")
        self._published_at = time.monotonic()
        if p.wait_for_start:
            from std_msgs.msg import Empty
            self.create_subscription(Empty, topics.SIM_START, self._on_start, latched_qos())
        else:
            self._publish()
        self.republish_period_s = p.republish_period_s
        self.create_timer(self.republish_period_s, self._maybe_republish)

    def _on_start(self, _msg) -> None:
        if not self._started:
            self._started = True
            self._publish()

    def _publish(self) -> None:
        k = self.cycle
        s = self._sensors
        self.cycles.set_stamp(s.header, k)
        s.cycle = k
        self._clock_msg.clock = s.header.stamp
        self.pub_clock.publish(self._clock_msg)
        self._published_at = time.monotonic()
        self.pub_sensors.publish(s)
        self._truth.header.stamp = s.header.stamp
        self._plant.header.stamp = s.header.stamp
        self._plant.cycle = k
        if self.pub_truth.get_subscription_count():  # as sim_bridge: the truth only for observers
            self.pub_truth.publish(self._truth)
        if self.pub_plant.get_subscription_count():
            self.pub_plant.publish(self._plant)
        if k % self.status_every == 0:
            self.publish_status()

    def publish_status(self) -> None:
        st = self._status
        self.cycles.set_stamp(st.header, self.cycle)
        st.cycle = st.commands_applied = self.cycle
        self.pub_status.publish(st)

    def on_command(self, msg: MotorCommand) -> None:
        if self._stopped or msg.cycle != self.cycle:
            return
        self.cycle += 1
        if self.max_cycles and self.cycle >= self.max_cycles:
            self._stopped = True
            self.publish_status()
        self._publish()

    def _maybe_republish(self) -> None:
        if self._started and not self._stopped and time.monotonic() - self._published_at > 0.5 * self.republish_period_s:
            self.pub_clock.publish(self._clock_msg)
            self.pub_sensors.publish(self._sensors)
            self._published_at = time.monotonic()


class RelayDriver(RabbitNode):
    """encoder_driver's topics: RawSensors k -> JointState k (7 joints), ContactState k."""

    def __init__(self, **kwargs):
        super().__init__(node_spec("relay_encoder_driver"), **kwargs)
        self.pub_joints = self.advertise(JointState, topics.JOINT_STATES)
        self.pub_contacts = self.advertise(ContactState, topics.CONTACTS)
        self.subscribe(RawSensors, topics.HW_SENSORS, self.on_sensors)
        self._js, self._cs = JointState(), ContactState()
        self._js.name = list(JOINT_NAMES)
        self._js.position = self._js.velocity = [0.0] * 7

    def on_sensors(self, msg: RawSensors) -> None:
        self._js.header.stamp = self._cs.header.stamp = msg.header.stamp
        self._cs.cycle = msg.cycle
        self.pub_joints.publish(self._js)
        self.pub_contacts.publish(self._cs)


class RelayEstimator(RabbitNode):
    """estimator's topics: JointState k (+ GaitPhase k - 1, waited for in lockstep) -> HybridState k."""

    def __init__(self, **kwargs):
        super().__init__(node_spec("relay_estimator"), **kwargs)
        self.lockstep = self.qos.reliability.name == "RELIABLE"
        self.pub = self.advertise(HybridState, topics.STATE)
        self.subscribe(JointState, topics.JOINT_STATES, self.on_joints)
        self.subscribe(GaitPhase, topics.PHASE, self.on_phase)
        self._msg = HybridState()
        self._phase_cycle: Optional[int] = None
        self._waiting: Optional[tuple] = None

    def on_phase(self, msg: GaitPhase) -> None:
        self._phase_cycle = int(msg.cycle)
        if self._waiting is not None and self._waiting[0] == self._phase_cycle + 1:
            cycle, js = self._waiting
            self._waiting = None
            self._send(cycle, js)

    def on_joints(self, msg: JointState) -> None:
        cycle = self.cycles.cycle_of(msg.header.stamp)
        if self.lockstep and self._phase_cycle is not None and self._phase_cycle < cycle - 1:
            self._waiting = (cycle, msg)
            return
        self._send(cycle, msg)

    def _send(self, cycle: int, js: JointState) -> None:
        self._msg.header.stamp = js.header.stamp
        self._msg.cycle = cycle
        self.pub.publish(self._msg)


class RelayCommutation(RabbitNode):
    """leg_commutation's topics: HybridState k + ContactState k (joined by cycle) -> GaitPhase k."""

    def __init__(self, **kwargs):
        super().__init__(node_spec("relay_leg_commutation"), **kwargs)
        self.pub = self.advertise(GaitPhase, topics.PHASE)
        self.join = CycleJoin(("state", "contacts"), self._send)
        self.subscribe(HybridState, topics.STATE, lambda m: self.join.add("state", int(m.cycle), m))
        self.subscribe(ContactState, topics.CONTACTS, lambda m: self.join.add("contacts", int(m.cycle), m))
        self._msg = GaitPhase(phase=GaitPhase.PHASE_SINGLE_LEFT, reason="")

    def _send(self, cycle: int, msgs) -> None:
        self._msg.header.stamp = msgs["state"].header.stamp
        self._msg.cycle = cycle
        self.pub.publish(self._msg)


class RelayController(RabbitNode):
    """hzd_controller's topics: HybridState k + GaitPhase k (joined) -> MotorCommand k, HzdStatus k."""

    def __init__(self, **kwargs):
        super().__init__(node_spec("relay_hzd_controller"), **kwargs)
        self.pub_cmd = self.create_publisher(MotorCommand, topics.HW_COMMAND, self.qos)
        self.pub_status = self.create_publisher(HzdStatus, topics.HZD_STATUS, self.qos)
        self.join = CycleJoin(("state", "phase"), self._send)
        self.subscribe(HybridState, topics.STATE, lambda m: self.join.add("state", int(m.cycle), m))
        self.subscribe(GaitPhase, topics.PHASE, lambda m: self.join.add("phase", int(m.cycle), m))
        self._cmd, self._status = MotorCommand(), HzdStatus(gait="walk_0p75")

    def _send(self, cycle: int, msgs) -> None:
        stamp = msgs["state"].header.stamp
        self._cmd.header.stamp = self._status.header.stamp = stamp
        self._cmd.cycle = self._status.cycle = cycle
        self.pub_cmd.publish(self._cmd)
        self.pub_status.publish(self._status)


CLASSES = {"bridge": RelayBridge, "encoder_driver": RelayDriver, "estimator": RelayEstimator,
           "leg_commutation": RelayCommutation, "hzd_controller": RelayController}


def make_nodes(role: str, local_delivery: bool = True, **kwargs):
    """The relay nodes of ``role``: one of ROLES, or ``control`` (the four control relays, composed
    as control_container composes the real ones: in-process delivery unless ``local_delivery`` is false)."""
    if role == "control":
        from rabbit_control.nodes.container import LOCAL_TOPICS
        from rabbit_runtime.bus import LocalBus
        from rabbit_runtime.executor import share_time_source
        bus = LocalBus(LOCAL_TOPICS) if local_delivery else None
        nodes = [CLASSES[r](bus=bus, **kwargs) for r in ROLES[1:]]
        share_time_source(nodes)
        return nodes
    return [CLASSES[role](**kwargs)]


def main(args=None) -> int:
    from rclpy.utilities import remove_ros_args

    from rabbit_runtime.executor import run_nodes

    argv = list(sys.argv if args is None else args)
    rest = remove_ros_args(argv)[1:]
    local = "--no-local-delivery" not in rest
    rest = [a for a in rest if a != "--no-local-delivery"]
    if len(rest) != 1 or rest[0] not in (*ROLES, "control"):
        print(f"usage: transport_relay {{{'|'.join((*ROLES, 'control'))}}} [--no-local-delivery] [--ros-args ...]",
              file=sys.stderr)
        return 2
    return run_nodes(lambda: make_nodes(rest[0], local_delivery=local), argv, name=f"transport_relay {rest[0]}")


if __name__ == "__main__":
    raise SystemExit(main())
