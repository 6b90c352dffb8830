"""Node `estimator`: measured joint states + the stance leg -> the full hybrid state (Pinocchio).

    ros2 run rabbit_control estimator --ros-args -p use_sim_time:=true

Subscribes /rabbit/joint_states (sensor_msgs/JointState from encoder_driver) and
/rabbit/phase (rabbit_msgs/GaitPhase); publishes /rabbit/state (rabbit_msgs/HybridState).
The stance leg used for sample k is the phase decided on sample k - 1 (the commutation
decides phase k from this very estimate). In lockstep (``reliable``: true) sample k
waits until phase k - 1 is in, so the result does not depend on DDS delivery order; in
real time the newest phase is used. The core is rabbit_control.estimation.Estimator.
"""
from __future__ import annotations

from typing import Optional

import numpy as np
from rabbit_msgs.msg import GaitPhase, HybridState
from sensor_msgs.msg import JointState

from rabbit_control.errors import InputError
from rabbit_control.estimation.estimator import Estimator, EstimatorConfig
from rabbit_runtime import topics
from rabbit_description.model import RabbitModel
from rabbit_control.nodes.specs import ESTIMATOR
from rabbit_runtime.executor import run_node
from rabbit_runtime.node import RabbitNode
from rabbit_description.urdf import JOINT_NAMES
from rabbit_runtime.window import ACCEPT, DUPLICATE, CycleWindowConfig, Supervisor, with_window

_PHASES = frozenset(v for k, v in vars(GaitPhase).items() if k.startswith("PHASE_") and isinstance(v, int))
_STANCE = {GaitPhase.PHASE_SINGLE_LEFT: HybridState.LEG_LEFT, GaitPhase.PHASE_SINGLE_RIGHT: HybridState.LEG_RIGHT}


class EstimatorNode(RabbitNode):
    SPEC = with_window(ESTIMATOR)

    def __init__(self, **kwargs):
        super().__init__(self.SPEC, **kwargs)
        self.core = Estimator(RabbitModel(self.robot_parameters), self.config(EstimatorConfig))
        self.pub = self.advertise(HybridState, topics.STATE)
        self.subscribe(JointState, topics.JOINT_STATES, self.on_joints)
        self.subscribe(GaitPhase, topics.PHASE, self.on_phase)
        self._msg = HybridState()
        self._last_cycle = -1
        self._phase_cycle: Optional[int] = None   # cycle of the newest phase received
        self._stance: Optional[int] = None
        self._waiting: Optional[tuple[int, JointState]] = None
        self.supervisor = Supervisor(self, self.config(CycleWindowConfig).cycle_window,
                                     owned=(topics.JOINT_STATES, topics.PHASE))
        self.supervisor.starved_checks.append(self._starved)

    def _starved(self) -> Optional[str]:
        if self._waiting is not None:
            return (f"{topics.JOINT_STATES} of cycle {self._waiting[0]} waits for {topics.PHASE} of cycle "
                    f"{self._waiting[0] - 1} (newest phase: {self._phase_cycle})")
        return None

    def on_phase(self, msg: GaitPhase) -> None:
        if self._phase_cycle is not None and msg.cycle <= self._phase_cycle:
            return
        # phase c serves sample c + 1: it must be within the window of the samples taken
        now = self.supervisor.window.now
        if not (now is not None and now - 1 <= msg.cycle <= now) \
                and self.supervisor.admit(topics.PHASE, "cycle", msg.cycle, offset=1) not in (ACCEPT, DUPLICATE):
            return
        if msg.phase not in _PHASES:
            self.supervisor.reject(topics.PHASE, "phase", msg.phase, f"cycle {msg.cycle}: not a GaitPhase.PHASE_* value")
            return
        self._phase_cycle = int(msg.cycle)
        self._stance = _STANCE.get(msg.phase)
        if self._waiting is not None and self._waiting[0] == self._phase_cycle + 1:
            cycle, js = self._waiting
            self._waiting = None
            self._estimate(cycle, js)

    def on_joints(self, msg: JointState) -> None:
        cycle = self.cycles.cycle_of(msg.header.stamp)
        if cycle == self._last_cycle:  # a re-published sample: re-send the answer
            self.pub.publish(self._msg)
            return
        if not self.supervisor.take(topics.JOINT_STATES, "header.stamp", cycle):
            return
        if list(msg.name) != list(JOINT_NAMES) or len(msg.position) != 7 or len(msg.velocity) != 7:
            self.diag.error("rejected_joint_states", f"{topics.JOINT_STATES} (cycle {cycle}): expected the 7 joints "
                                                     f"{JOINT_NAMES} with positions and velocities; dropped")
            return
        if self.lockstep and self._phase_cycle is not None and self._phase_cycle < cycle - 1:
            self._waiting = (cycle, msg)  # phase k-1 not in yet
            return
        self._estimate(cycle, msg)

    def _estimate(self, cycle: int, js: JointState) -> None:
        t = js.header.stamp.sec + js.header.stamp.nanosec * 1e-9
        try:
            est = self.core.step(t, cycle, np.asarray(js.position, dtype=float), np.asarray(js.velocity, dtype=float),
                                 self._stance)
        except InputError as exc:
            self.diag.error("rejected_joint_states", f"{topics.JOINT_STATES}: {exc}")
            return
        m = self._msg
        m.header.stamp = js.header.stamp
        m.cycle = est.cycle
        m.stance_leg = est.stance_leg
        m.q, m.v = est.q, est.v
        m.theta, m.theta_dot, m.sigma = est.theta, est.theta_dot, est.sigma
        m.com, m.com_velocity = est.com, est.com_velocity
        m.hip, m.hip_velocity = est.hip, est.hip_velocity
        m.swing_foot, m.swing_foot_velocity = est.swing_foot, est.swing_foot_velocity
        m.boom_height_error = est.boom_height_error
        m.valid = est.valid
        self._last_cycle = cycle
        self.pub.publish(m)
        if not est.valid:
            self.diag.count("invalid_estimates")
            self.diag.last_error = est.reason
        self.diag.tick(cycle, js.header.stamp, {"leg_switches": est.leg_switches})


def main(args=None) -> int:
    return run_node(EstimatorNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
