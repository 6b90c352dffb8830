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

    def run(self, *, steps: int = 100, max_time_s: float = 120.0,
            on_cycle: Optional[Callable[[int, object, object, object], None]] = None) -> dict:
        period = self.sim.config.period_s
        walk_cycle = int(round(self.scenario.walk_time_s / period))
        push = self.scenario.push
        push_cycle = int(round(push[0] / period)) if push is not None else -1
        previous_truth = None
        for k in range(int(max_time_s / period)):
            t = k * period
            if k == walk_cycle:
                self.commutation.request_walk()
            if k == push_cycle:
                self.sim.push(push[1], push[2])
            r = self.sim.read_sensors()
            truth = self.sim.truth()
            self.monitor.on_cycle(k)
            self.monitor.on_truth(k, truth.q)
            d = self.driver.step(t, k, joint_counts=r.joint_counts, motor_counts=r.motor_counts,
                                 torso_counts=r.torso_counts, boom_surge_counts=r.boom_surge_counts,
                                 boom_pitch_counts=r.boom_pitch_counts, contact=r.contact)
            est = self.estimator.step(t, k, d.position, d.velocity, self.stance_prev)
            ph = self.commutation.step(t, k, est, d.contact)
            out = self.controller.step(t, k, est, ph)
            self.monitor.on_phase(k, int(ph.phase), int(ph.previous_phase), ph.transition, ph.step, ph.reason,
                                  truth_before=previous_truth)
            self.monitor.on_status(k, out.y, out.mode == 2)
            self.monitor.on_command(out.effort)
            self.commands.append(out.effort)
            if on_cycle is not None:
                on_cycle(k, est, ph, out)
            self.sim.apply_command(k, out.effort)
            report = self.sim.step()
            if report.events:
                self.events.extend((k, str(e)) for e in report.events if e.kind != "saturated")
            if not est.valid:
                self.invalid_estimates += 1
            self.stance_prev = ph.stance_leg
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
        return out
