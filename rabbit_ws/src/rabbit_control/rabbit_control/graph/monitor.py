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
- tracking RMS = RMS over the walking samples from the settle_steps-th impact to the last one,
  and the four outputs of
  y = h0(q) - hd(theta) [rad] from /rabbit/hzd/status.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

from rabbit_description.model import RabbitModel

PHASE_SINGLE_LEFT, PHASE_SINGLE_RIGHT, PHASE_FALLEN = 1, 2, 3
# A fall seen from outside the graph, on the ground truth: lower than the commutation's own
# FALLEN thresholds (hip 0.5 m, |pitch| 0.7 rad), so a working graph reports its fall first.
TRUTH_FALL_HIP_M = 0.45
TRUTH_FALL_PITCH_RAD = 0.8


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
    _y: List[tuple] = field(default_factory=list)
    max_effort_nm: float = 0.0

    def __post_init__(self) -> None:
        self._data = self.model.create_data()

    def on_cycle(self, cycle: int) -> None:
        self.cycles = max(self.cycles, cycle + 1)

    def on_truth(self, cycle: int, q) -> None:
        """The true coordinates of sample ``cycle``: a fall is declared from them too, whatever the
        graph says (a dead or frozen controller cannot report FALLEN)."""
        if self.fell:
            return
        hip_z, pitch = float(q[1]), float(q[2])
        if hip_z < TRUTH_FALL_HIP_M or abs(pitch) > TRUTH_FALL_PITCH_RAD:
            self.fell = True
            self.fall_reason = (f"ground truth at cycle {cycle}: hip at {hip_z:.2f} m, torso pitch {pitch:.2f} rad "
                                f"(fall below {TRUTH_FALL_HIP_M} m or beyond {TRUTH_FALL_PITCH_RAD} rad)")

    def on_phase(self, cycle: int, phase: int, previous: int, transition: bool, step: int, reason: str = "",
                 truth_before: Optional[tuple] = None) -> None:
        """Phase of sample ``cycle``; ``truth_before`` = (q, v) of sample cycle - 1 (the pre-impact state)."""
        self._prev_q, self._prev_v = truth_before if truth_before is not None else (None, None)
        if phase == PHASE_FALLEN and not self.fell:
            self.fell = True
            self.fall_reason = reason or "commutation reported a fall"
        if (transition and phase in (PHASE_SINGLE_LEFT, PHASE_SINGLE_RIGHT)
                and previous in (PHASE_SINGLE_LEFT, PHASE_SINGLE_RIGHT)):
            old_stance = 0 if previous == PHASE_SINGLE_LEFT else 1
            new_stance = 1 - old_stance
            nan = float("nan")
            hip_x = length = theta_dot = nan  # the pre-impact sample was not seen: the step counts, its figures not
            if self._prev_q is not None:
                q, v = self._prev_q, self._prev_v
                feet = self.model.foot_positions(self._data, q)
                _, theta_dot = self.model.virtual_leg_angle_rate(self._data, q, v, old_stance)
                hip_x, length = float(q[0]), float(feet[new_stance][0] - feet[old_stance][0])
            self.impacts.append(Impact(step=step, cycle=cycle, t_s=cycle * self.period_s, hip_x_m=hip_x,
                                       step_length_m=length, theta_dot_minus=float(theta_dot), new_stance=new_stance))
        self.last_phase = phase

    def on_status(self, cycle: int, y: np.ndarray, walking: bool) -> None:
        """The controller's outputs y of sample ``cycle`` [rad]; ``walking``: MODE_WALK."""
        if walking:
            self._y.append((int(cycle), np.asarray(y, dtype=float).copy()))

    def on_command(self, effort: np.ndarray) -> None:
        self.max_effort_nm = max(self.max_effort_nm, float(np.max(np.abs(effort))))

    @property
    def steps(self) -> int:
        return len(self.impacts)

    def summary(self) -> dict:
        imp = self.impacts
        steady = imp[self.settle_steps:] if len(imp) > self.settle_steps + 1 else imp
        speeds = [(b.hip_x_m - a.hip_x_m) / (b.t_s - a.t_s) for a, b in zip(steady, steady[1:])
                  if b.t_s > a.t_s and math.isfinite(a.hip_x_m + b.hip_x_m)]
        lengths = [i.step_length_m for i in steady[1:] if math.isfinite(i.step_length_m)] if len(steady) > 1 else []
        thd = [i.theta_dot_minus for i in imp]
        rel_change = [abs(b - a) / abs(a) for a, b in zip(thd, thd[1:]) if a != 0.0]  # NaN where a sample was missed
        # tracking over the steady state: every walking sample from the settle_steps-th impact on
        t0 = imp[self.settle_steps - 1].cycle if len(imp) >= self.settle_steps and self.settle_steps > 0 else 0
        t1 = imp[-1].cycle if imp else 1 << 62  # ... to the last impact: the run's end depends on when it was stopped
        ys = np.array([y for c, y in self._y if t0 <= c < t1]) if self._y else np.zeros((0, 4))
        return {
            "steps": self.steps,
            "impacts_without_truth": sum(1 for i in imp if not math.isfinite(i.hip_x_m)),
            "fell": self.fell,
            "fall_reason": self.fall_reason,
            "mean_speed_mps": float(np.mean(speeds)) if speeds else 0.0,
            "mean_step_length_m": float(np.mean(lengths)) if lengths else 0.0,
            "speed_std_mps": float(np.std(speeds)) if speeds else 0.0,
            "settle_steps": self.settle_steps,
            "cycles": self.cycles,
            "sim_time_s": self.cycles * self.period_s,
            "tracking_rms_rad": float(np.sqrt(np.mean(ys**2))) if ys.size else None,
            "tracking_max_rad": float(np.max(np.abs(ys))) if ys.size else None,
            "tracking_samples": int(ys.shape[0]),
            "max_effort_nm": self.max_effort_nm,
            "theta_dot_minus": thd,
            "theta_dot_minus_rel_change": rel_change,
            "step_lengths_m": [i.step_length_m for i in imp],
            "impact_cycles": [i.cycle for i in imp],
            "impact_hip_x_m": [i.hip_x_m for i in imp],
        }
