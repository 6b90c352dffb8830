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
from rabbit_runtime.cycles import NS_PER_S
from rabbit_runtime.executor import run_node
from rabbit_runtime.lean import as_record, codec_of
from rabbit_runtime.node import RabbitNode
from rabbit_description.urdf import JOINT_NAMES
from rabbit_runtime.window import ACCEPT, DUPLICATE, CycleWindowConfig, Supervisor, with_window

_PHASES = frozenset(v for k, v in vars(GaitPhase).items() if k.startswith("PHASE_") and isinstance(v, int))
_STANCE = {GaitPhase.PHASE_SINGLE_LEFT: HybridState.LEG_LEFT, GaitPhase.PHASE_SINGLE_RIGHT: HybridState.LEG_RIGHT}


class EstimatorNode(RabbitNode):
    SPEC = with_window(ESTIMATOR)
    lean_clock = True   # sim time from the samples' stamps (rabbit_runtime.lean.SampleClock)

    def __init__(self, **kwargs):
        super().__init__(self.SPEC, **kwargs)
        self.core = Estimator(RabbitModel(self.robot_parameters), self.config(EstimatorConfig))
        # the lean hot path: raw CDR in, codec records out (rabbit_runtime.lean)
        self.pub = self.advertise_records(HybridState, topics.STATE)
        self._in_js, self._in_phase = codec_of(JointState), codec_of(GaitPhase)
        self._HS = codec_of(HybridState).Record
        self._names = tuple(JOINT_NAMES)
        self.subscribe_records(JointState, topics.JOINT_STATES, self.on_joints)
        self.subscribe_records(GaitPhase, topics.PHASE, self.on_phase)
        self._msg = codec_of(HybridState).defaults()
        self._last_cycle = -1
        self._faults_seen = 0   # sensor faults of the core already on /diagnostics
        self._phase_cycle: Optional[int] = None   # cycle of the newest phase received
        self._stance: Optional[int] = None
        self._waiting: Optional[tuple] = None
        self.supervisor = Supervisor(self, self.config(CycleWindowConfig).cycle_window,
                                     owned=(topics.JOINT_STATES, topics.PHASE))
        self.supervisor.starved_checks.append(self._starved)
        self.follow_window(self.supervisor)

    def _starved(self) -> Optional[str]:
        if self._waiting is not None:
            return (f"{self.name_of(topics.JOINT_STATES)} of cycle {self._waiting[0]} waits for "
                    f"{self.name_of(topics.PHASE)} of cycle {self._waiting[0] - 1} (newest phase: {self._phase_cycle})")
        return None

    def on_phase(self, msg) -> None:
        """A GaitPhase: a codec record (the raw subscription, the bus) or a message object (tools, tests)."""
        if type(msg) is not self._in_phase.Record:
            msg = as_record(self._in_phase, msg)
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

    def on_joints(self, msg) -> None:
        """A JointState: a codec record (the raw subscription, the bus) or a message object (tools, tests)."""
        if type(msg) is not self._in_js.Record:
            msg = as_record(self._in_js, msg)
        cycle = self.cycles.cycle_of_ns(msg.header_stamp_sec * NS_PER_S + msg.header_stamp_nanosec)
        if cycle == self._last_cycle:  # a re-published sample: re-send the answer
            self.pub.publish(self._msg)
            return
        if not self.supervisor.take(topics.JOINT_STATES, "header.stamp", cycle):
            return
        if msg.name != self._names or len(msg.position) != 7 or len(msg.velocity) != 7:
            self.diag.error("rejected_joint_states", f"{self.name_of(topics.JOINT_STATES)} (cycle {cycle}): expected the "
                                                     f"7 joints {JOINT_NAMES} with positions and velocities; dropped")
            return
        if self.lockstep and self._phase_cycle is not None and self._phase_cycle < cycle - 1:
            self._waiting = (cycle, msg)  # phase k-1 not in yet
            return
        self._estimate(cycle, msg)

    def _estimate(self, cycle: int, js) -> None:
        sec, nsec = js.header_stamp_sec, js.header_stamp_nanosec
        t = sec + nsec * 1e-9
        try:
            est = self.core.step(t, cycle, np.asarray(js.position, dtype=float), np.asarray(js.velocity, dtype=float),
                                 self._stance)
        except InputError as exc:
            self.sample_time(sec, nsec)
            self.diag.error("rejected_joint_states", f"{self.name_of(topics.JOINT_STATES)}: {exc}")
            return
        # the estimate's vectors are read-only views (the core's output block): shared, never copied
        self._msg = m = self._HS(sec, nsec, "", est.cycle, est.stance_leg, est.q, est.v, est.theta, est.theta_dot,
                                 est.sigma, est.com, est.com_velocity, est.hip, est.hip_velocity, est.swing_foot,
                                 est.swing_foot_velocity, est.boom_height_error, est.valid)
        self._last_cycle = cycle
        self.pub.publish(m)
        self.sample_time(sec, nsec)   # after the answer: the clock is off the critical path (nothing above reads it)
        if len(self.core.faults) != self._faults_seen:   # a sensor fault: rare, reported at once
            self._report_faults((sec, nsec))
        if not est.valid:
            self.diag.count("invalid_estimates")
            self.diag.last_error = est.reason
        if self.diag.due(cycle):
            self.diag.publish((sec, nsec), {"leg_switches": est.leg_switches})

    def _report_faults(self, stamp) -> None:
        """Every newly declared sensor fault (rabbit_control.supervision.faults) on /diagnostics, now."""
        new = self.core.faults[self._faults_seen:]
        self._faults_seen = len(self.core.faults)
        for f in new:
            self.diag.error("sensor_faults", f.text(), throttle_s=0.0)
            self.diag.level = max(self.diag.level, 2)
        self.diag.publish(stamp, {"sensor_fault_" + f.fault: f"cycle {f.cycle} t {f.t_s:.4f} s value {f.value:+.5f} "
                                  f"{f.unit}" for f in self.core.faults})


def main(args=None) -> int:
    return run_node(EstimatorNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
