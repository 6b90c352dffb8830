"""The control graph in one loop, without ROS: the same cores, in the nodes' order.

    sensors k -> EncoderDriver -> Estimator (stance leg of phase k-1) -> LegCommutation
      -> HzdController -> command k -> Simulator integrates [t_k, t_k+1)

This is what the lockstep ROS graph computes, message for message, minus the
transport; it serves sweeps and studies that need many headless runs (a process pool
of these), and it is the reference the graph tests compare the ROS graph against.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Callable, List, Optional

import numpy as np

from rabbit_control.commutation.leg_commutation import CommutationConfig, LegCommutation
from rabbit_control.control.hzd_controller import ControllerConfig, HzdController
from rabbit_control.driver.encoder_driver import EncoderDriver, EncoderDriverConfig
from rabbit_control.estimation.estimator import Estimator, EstimatorConfig
from rabbit_control.graph.initial import initial_state
from rabbit_control.graph.monitor import WalkMonitor
from rabbit_control.graph.scenario import Scenario
from rabbit_control.hzd.gait import Gait
from rabbit_description.model import RabbitModel
from rabbit_description.parameters import RabbitParameters
from rabbit_sim_bridge.simulator import InitialState, SimConfig, Simulator


@dataclass
class OfflineRun:
    gait: Gait
    params: RabbitParameters
    plant_params: Optional[RabbitParameters] = None
    sim_config: SimConfig = field(default_factory=SimConfig)
    driver_config: EncoderDriverConfig = field(default_factory=EncoderDriverConfig)
    estimator_config: EstimatorConfig = field(default_factory=EstimatorConfig)
    commutation_config: CommutationConfig = field(default_factory=CommutationConfig)
    controller_config: ControllerConfig = field(default_factory=ControllerConfig)
    scenario: Scenario = field(default_factory=Scenario)   # start, push, walk time: as `rabbit walk`
    settle_steps: int = 10

    def __post_init__(self) -> None:
        self.rabbit = RabbitModel(self.params)
        sc = self.scenario
        if sc.pushes or any(sc.initial_offset_rad) or any(sc.initial_offset_rad_s):
            sens = self.sim_config.sensors
            self.sim_config = dataclasses.replace(self.sim_config, sensors=dataclasses.replace(
                sens, pushes=tuple(sens.pushes) + tuple(sc.pushes),
                initial_offset_rad=tuple(a + b for a, b in zip(sens.initial_offset_rad, sc.initial_offset_rad)),
                initial_offset_rad_s=tuple(a + b for a, b in zip(sens.initial_offset_rad_s,
                                                                  sc.initial_offset_rad_s))))
        self.sim = Simulator(self.sim_config, self.plant_params or self.params)
        q, v, contact = initial_state(self.gait, self.scenario.start, self.rabbit)
        self.sim.reset(InitialState(tuple(q), tuple(v), contact))
        self.driver = EncoderDriver(self.params, self.driver_config)
        self.estimator = Estimator(self.rabbit, self.estimator_config)
        self.commutation = LegCommutation(self.params, self.gait, self.commutation_config)
        self.controller = HzdController(self.rabbit, self.gait, self.controller_config)
        self.monitor = WalkMonitor(RabbitModel(self.sim.params), settle_steps=self.settle_steps,
                                   period_s=self.sim.config.period_s)
        self.stance_prev = None
        self.commands: List[np.ndarray] = []
        self.events: List[tuple] = []          # (cycle, event text): the plant's events, kept
        self.invalid_estimates = 0
        self.backward_steps = 0
        self.rejected_touchdowns = 0
        self.first_single_support_cycle: Optional[int] = None   # the first sample estimated in single support
        period = self.sim.config.period_s
        self.walk_cycle = int(round(self.scenario.walk_time_s / period))   # walking is requested at this sample
        push = self.scenario.push
        self.push_cycle = int(round(push[0] / period)) if push is not None else -1   # the scheduled push, from it

    def control(self, k: int):
        """Sample ``k`` through the graph's cores, up to its command (the plant not yet stepped): the walk
        request and the push at their samples, the sensors read, encoder driver, estimator (stance leg of
        phase k-1), commutation, controller. ``(est, phase, controller output)``; ``advance`` then applies
        the command and integrates [t_k, t_k+1). The cycle of every loop of these cores (``run``, the
        closed-loop analysis' loop, rabbit_control.hzd.closed_loop)."""
        t = k * self.sim.config.period_s
        if k == self.walk_cycle:
            self.commutation.request_walk()
        if k == self.push_cycle:
            push = self.scenario.push
            self.sim.push(push[1], push[2])
        r = self.sim.read_sensors()
        d = self.driver.step(t, k, joint_counts=r.joint_counts, motor_counts=r.motor_counts,
                             torso_counts=r.torso_counts, boom_surge_counts=r.boom_surge_counts,
                             boom_pitch_counts=r.boom_pitch_counts, contact=r.contact)
        est = self.estimator.step(t, k, d.position, d.velocity, self.stance_prev)
        ph = self.commutation.step(t, k, est, d.contact)
        return est, ph, self.controller.step(t, k, est, ph)

    def advance(self, k: int, ph, out):
        """The command ``out`` of sample ``k`` applied, the plant integrated over [t_k, t_k+1), the stance leg of
        phase ``ph`` kept for the estimator's next sample: the simulator's StepReport."""
        self.sim.apply_command(k, out.effort)
        report = self.sim.step()
        self.stance_prev = ph.stance_leg
        return report

    def run(self, *, steps: int = 100, max_time_s: float = 120.0,
            on_cycle: Optional[Callable[[int, object, object, object], None]] = None) -> dict:
        period = self.sim.config.period_s
        previous_truth = None
        for k in range(int(max_time_s / period)):
            est, ph, out = self.control(k)
            truth = self.sim.truth()   # of sample k: the plant is stepped by advance()
            self.monitor.on_cycle(k)
            self.monitor.on_truth(k, truth.q)
            self.monitor.on_phase(k, int(ph.phase), int(ph.previous_phase), ph.transition, ph.step, ph.reason,
                                  truth_before=previous_truth)
            self.monitor.on_status(k, out.y, out.mode == 2)
            self.monitor.on_command(out.effort)
            self.commands.append(out.effort)
            if on_cycle is not None:
                on_cycle(k, est, ph, out)
            if self.first_single_support_cycle is None and self.stance_prev is not None and self.stance_prev >= 0 \
                    and self.stance_prev <= 1:
                self.first_single_support_cycle = k
            report = self.advance(k, ph, out)
            if report.events:
                self.events.extend((k, str(e)) for e in report.events if e.kind != "saturated")
            if not est.valid:
                self.invalid_estimates += 1
            previous_truth = (np.array(truth.q), np.array(truth.v))
            if self.monitor.fell or truth.fallen or self.monitor.steps >= steps:
                if truth.fallen and not self.monitor.fell:
                    self.monitor.fell, self.monitor.fall_reason = True, "plant: " + ", ".join(truth.events)
                break
        return self.summary()

    def summary(self) -> dict:
        """The monitor's summary plus what only the offline loop sees: saturation, rejected touchdowns,
        backward steps, invalid estimates, the plant's events and what was applied to the plant."""
        out = self.monitor.summary()
        c = self.commutation
        limit = self.sim.plant.torque_limit_nm
        u = np.abs(np.asarray(self.commands, dtype=float)) if self.commands else np.zeros((0, 4))
        out.update(efforts_saturated=self.sim.counters.saturated,
                   commands_at_limit=int(np.sum(u >= limit * (1.0 - 1e-9))),
                   rejected_touchdowns=int(getattr(c, "rejected_touchdowns", 0)),
                   backward_steps=int(getattr(c, "backward_steps", 0)),
                   invalid_estimates=self.invalid_estimates,
                   plant_events=[f"{k}: {e}" for k, e in self.events],
                   perturbations=self.sim.perturbations())
        out.update(sensor_faults=self.sensor_faults())
        return out

    def sensor_faults(self) -> List[dict]:
        """Every sensor fault the driver and the estimator declared (rabbit_control.supervision.faults), in the
        order of detection: which, when (cycle, t_s), the fault's value and tolerance, the reaction, and -- when
        the simulator injected a matching fault (SensorConfig's fault_* fields) -- ``injected_at_s`` (when the
        injected error reached the detector's tolerance: a bias at once, a drift later, a lost count at
        fault_lost_count_at_s), ``observable_at_s`` (not before the first single-support sample for the torso and
        boom check) and the detection delay ``delay_s`` / ``delay_cycles`` from then. A fault with no matching
        injection has ``injected_at_s`` None (a false alarm, or a real fault of the plant)."""
        period = self.sim.config.period_s
        sens = self.sim.config.sensors
        ss = self.first_single_support_cycle
        ss_t = ss * period if ss is not None else None
        rows = []
        for f in sorted(list(self.driver.faults) + list(self.estimator.faults), key=lambda f: (f.cycle, f.fault)):
            row = f.as_dict()
            injected = observable = None
            if f.fault == "torso_encoder":
                injected = _crossing_s(float(sens.fault_bias_rad[0]), float(sens.fault_drift_rad_s[0]), f.threshold)
                if injected is not None and ss_t is not None:
                    observable = max(injected, ss_t)
            elif f.fault.startswith("motor_joint_encoder:"):
                joint = f.fault.split(":", 1)[1]
                if sens.fault_lost_count_joint == joint and sens.fault_lost_counts:
                    injected = observable = float(sens.fault_lost_count_at_s)
            row.update(injected_at_s=injected, observable_at_s=observable,
                       delay_s=(f.t_s - observable) if observable is not None else None,
                       delay_cycles=(f.cycle - int(round(observable / period))) if observable is not None else None)
            rows.append(row)
        return rows


def _crossing_s(bias: float, drift: float, tol: float) -> Optional[float]:
    """First t >= 0 with |bias + drift t| > tol [s], or None (never)."""
    if abs(bias) > tol:
        return 0.0
    if drift == 0.0:
        return None
    return min(t for t in ((tol - bias) / drift, (-tol - bias) / drift) if t >= 0.0)
