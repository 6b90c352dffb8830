"""What `rabbit walk` measures of a run: steps, falls, speed, step length, convergence, tracking.

A plain object fed, cycle by cycle, with the ground truth (the bridge's seven
coordinates), the commutation's phase and the controller's status; it never reads a
clock. ``summary()`` gives the JSON of ``rabbit walk --summary``.

Definitions (README, "What a run reports"):
- a step is an impact (a commutation transition between single-support phases);
- step length = forward distance between the two feet at the impact [m];
- speed = hip displacement between two impacts / the sim time between them [m/s];
  ``mean_speed_mps`` and ``mean_step_length_m`` average the steps after
  ``settle_steps`` (the push start's transient), over the rest of the run;
- pre-impact theta-dot = d/dt of the old stance leg's virtual-leg angle one sample
  before the impact, from the ground truth [rad/s];
- tracking RMS = RMS over steady-state samples and the four outputs of
  y = h0(q) - hd(theta) [rad] from /rabbit/hzd/status.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

from rabbit_description.model import RabbitModel

PHASE_SINGLE_LEFT, PHASE_SINGLE_RIGHT, PHASE_FALLEN = 1, 2, 3


@dataclass
class Impact:
    step: int
    cycle: int
    t_s: float
    hip_x_m: float
    step_length_m: float
    theta_dot_minus: float
    new_stance: int


@dataclass
class WalkMonitor:
    model: RabbitModel
    settle_steps: int = 10
    period_s: float = 0.0015
    impacts: List[Impact] = field(default_factory=list)
    fell: bool = False
    fall_reason: str = ""
    cycles: int = 0
    last_phase: int = 0
    _prev_q: Optional[np.ndarray] = None
    _prev_v: Optional[np.ndarray] = None
    _y_sq_sum: float = 0.0
    _y_count: int = 0
    _y_max: float = 0.0
    max_effort_nm: float = 0.0
    first_walk_cycle: Optional[int] = None

    def __post_init__(self) -> None:
        self._data = self.model.create_data()

    def on_cycle(self, cycle: int) -> None:
        self.cycles = max(self.cycles, cycle + 1)

    def on_phase(self, cycle: int, phase: int, previous: int, transition: bool, step: int, reason: str = "",
                 truth_before: Optional[tuple] = None) -> None:
        """Phase of sample ``cycle``; ``truth_before`` = (q, v) of sample cycle - 1 (the pre-impact state)."""
        if truth_before is not None:
            self._prev_q, self._prev_v = truth_before
        if phase in (PHASE_SINGLE_LEFT, PHASE_SINGLE_RIGHT) and self.first_walk_cycle is None:
            self.first_walk_cycle = cycle
        if phase == PHASE_FALLEN and not self.fell:
            self.fell = True
            self.fall_reason = reason or "commutation reported a fall"
        if (transition and phase in (PHASE_SINGLE_LEFT, PHASE_SINGLE_RIGHT)
                and previous in (PHASE_SINGLE_LEFT, PHASE_SINGLE_RIGHT) and self._prev_q is not None):
            old_stance = 0 if previous == PHASE_SINGLE_LEFT else 1
            new_stance = 1 - old_stance
            q, v = self._prev_q, self._prev_v
            feet = self.model.foot_positions(self._data, q)
            _, theta_dot = self.model.virtual_leg_angle_rate(self._data, q, v, old_stance)
            self.impacts.append(Impact(step=step, cycle=cycle, t_s=cycle * self.period_s, hip_x_m=float(q[0]),
                                       step_length_m=float(feet[new_stance][0] - feet[old_stance][0]),
                                       theta_dot_minus=float(theta_dot), new_stance=new_stance))
        self.last_phase = phase

    def on_status(self, y: np.ndarray, steady: bool) -> None:
        if steady:
            y = np.asarray(y, dtype=float)
            self._y_sq_sum += float(y @ y)
            self._y_count += len(y)
            self._y_max = max(self._y_max, float(np.max(np.abs(y))))

    def on_command(self, effort: np.ndarray) -> None:
        self.max_effort_nm = max(self.max_effort_nm, float(np.max(np.abs(effort))))

    @property
    def steps(self) -> int:
        return len(self.impacts)

    def steady(self) -> bool:
        return self.steps >= self.settle_steps

    def summary(self) -> dict:
        imp = self.impacts
        steady = imp[self.settle_steps:] if len(imp) > self.settle_steps + 1 else imp
        speeds = [(b.hip_x_m - a.hip_x_m) / (b.t_s - a.t_s) for a, b in zip(steady, steady[1:]) if b.t_s > a.t_s]
        lengths = [i.step_length_m for i in steady[1:]] if len(steady) > 1 else []
        thd = [i.theta_dot_minus for i in imp]
        rel_change = [abs(b - a) / abs(a) for a, b in zip(thd, thd[1:]) if a != 0.0]
        return {
            "steps": self.steps,
            "fell": self.fell,
            "fall_reason": self.fall_reason,
            "mean_speed_mps": float(np.mean(speeds)) if speeds else 0.0,
            "mean_step_length_m": float(np.mean(lengths)) if lengths else 0.0,
            "speed_std_mps": float(np.std(speeds)) if speeds else 0.0,
            "settle_steps": self.settle_steps,
            "cycles": self.cycles,
            "sim_time_s": self.cycles * self.period_s,
            "tracking_rms_rad": math.sqrt(self._y_sq_sum / self._y_count) if self._y_count else None,
            "tracking_max_rad": self._y_max if self._y_count else None,
            "max_effort_nm": self.max_effort_nm,
            "theta_dot_minus": thd,
            "theta_dot_minus_rel_change": rel_change,
            "step_lengths_m": [i.step_length_m for i in imp],
            "impact_cycles": [i.cycle for i in imp],
        }
