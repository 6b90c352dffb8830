"""What `rabbit walk` measures of a run: steps, falls, speed, step length, convergence, tracking.

A plain object fed, cycle by cycle, with the ground truth (the bridge's seven
coordinates), the commutation's phase and the controller's status; it never reads a
clock. ``summary()`` gives the JSON of ``rabbit walk --summary``.

Definitions (of the figures the README's "`rabbit walk`" section lists for ``--summary``; they are
defined here):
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

The end of a walk (``end_steps``, ``end_time_s``, or a fall) is a cycle: the Nth step's impact, the
first phase at or past the duration, the sample a fall was seen on. The monitor may be fed samples past
it (a lockstep bridge stopped after the decision still publishes what it had in hand, a real-time one
runs on): those count towards ``cycles`` (what a recording holds) and their impacts are listed apart
(``impact_cycles_after_end``); no step, fall, tracking sample or effort of them enters the figures.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple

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


def is_step(phase: int, previous: int, transition: bool) -> bool:
    """A step (an impact): a commutation transition from one single-support phase to the other."""
    return bool(transition) and phase in (PHASE_SINGLE_LEFT, PHASE_SINGLE_RIGHT) \
        and previous in (PHASE_SINGLE_LEFT, PHASE_SINGLE_RIGHT)


def pre_impact_figures(model: RabbitModel, data, q, v, old_stance: int) -> Tuple[float, float, float]:
    """(hip x [m], step length [m], theta-dot minus [rad/s]) of an impact from the true (q, v) of the
    sample before it; NaN each when that sample was not seen (the step counts, its figures do not)."""
    nan = float("nan")
    if q is None:
        return nan, nan, nan
    q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
    feet = model.foot_positions(data, q)
    _, theta_dot = model.virtual_leg_angle_rate(data, q, v, old_stance)
    return float(q[0]), float(feet[1 - old_stance][0] - feet[old_stance][0]), float(theta_dot)


def step_speeds(impacts: Sequence[Impact]) -> List[float]:
    """Speed of each step between consecutive impacts: hip displacement / sim time between them [m/s]."""
    return [(b.hip_x_m - a.hip_x_m) / (b.t_s - a.t_s) for a, b in zip(impacts, impacts[1:])
            if b.t_s > a.t_s and math.isfinite(a.hip_x_m + b.hip_x_m)]


def walk_figures(impacts: Sequence[Impact], settle_steps: int) -> dict:
    """The run's speed and step length: THE definition (``rabbit walk`` and ``rabbit report`` both call it).

    Averaged over the impacts after the first ``settle_steps`` (all of them when the run is
    not longer than ``settle_steps + 1``)."""
    imp = list(impacts)
    steady = imp[settle_steps:] if len(imp) > settle_steps + 1 else imp
    speeds = step_speeds(steady)
    lengths = [i.step_length_m for i in steady[1:] if math.isfinite(i.step_length_m)] if len(steady) > 1 else []
    return {"steps": len(imp),
            "mean_speed_mps": float(np.mean(speeds)) if speeds else 0.0,
            "mean_step_length_m": float(np.mean(lengths)) if lengths else 0.0,
            "speed_std_mps": float(np.std(speeds)) if speeds else 0.0}


def segment_figures(impacts: Sequence[Impact], switches: Sequence[Tuple[int, str]], first_gait: str,
                    settle_steps: int = 2) -> List[dict]:
    """Per gait segment of a run with gait switches: ``switches`` = (first step walked on the new gait,
    gait name), ascending. Each segment's speed is walk_figures() over its own impacts (its first
    ``settle_steps`` skipped: the transient after the switch)."""
    bounds = [(1, first_gait)] + [(int(s), g) for s, g in switches]
    out = []
    for n, (start, gait) in enumerate(bounds):
        end = bounds[n + 1][0] if n + 1 < len(bounds) else 1 << 62
        seg = [i for i in impacts if start - 1 <= i.step < end]  # from the impact that began its first step
        fig = walk_figures(seg, settle_steps)
        out.append({"gait": gait, "first_step": start, "steps": sum(1 for i in seg if i.step >= start),
                    "mean_speed_mps": fig["mean_speed_mps"], "mean_step_length_m": fig["mean_step_length_m"]})
    return out


def sim_time_s(cycles: int, period_s: float) -> float:
    """Sim time covered by ``cycles`` samples (cycles = the highest sample index seen + 1)."""
    return cycles * period_s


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
    end_steps: Optional[int] = None    # the walk ends at this step's impact (None: no limit)
    end_time_s: float = 0.0            # ... or at the first phase at or past this sim time [s] (0: no limit)
    end_cycle: Optional[int] = None    # the cycle the walk ended on (None: not over)
    end_reason: str = ""               # "steps", "duration", "fell" ("" while not over)
    impact_cycles_after_end: List[int] = field(default_factory=list)
    _fall_cycle: Optional[int] = None

    def __post_init__(self) -> None:
        self._data = self.model.create_data()

    def on_cycle(self, cycle: int) -> None:
        self.cycles = max(self.cycles, cycle + 1)

    def after_end(self, cycle: int) -> bool:
        """Sample ``cycle`` lies past the walk's end (module docstring)."""
        return self.end_cycle is not None and cycle > self.end_cycle

    def _end(self, cycle: int, reason: str) -> None:
        """The walk ends at ``cycle`` unless it ended earlier; a fall seen on a later truth is then past the end."""
        if self.end_cycle is not None and self.end_cycle <= cycle:
            return
        self.end_cycle, self.end_reason = cycle, reason
        if self.fell and self._fall_cycle is not None and self._fall_cycle > cycle:
            self.fell, self.fall_reason, self._fall_cycle = False, "", None

    def on_truth(self, cycle: int, q) -> None:
        """The true coordinates of sample ``cycle``: a fall is declared from them too, whatever the
        graph says (a dead or frozen controller cannot report FALLEN)."""
        if self.fell or self.after_end(cycle):
            return
        hip_z, pitch = float(q[1]), float(q[2])
        if hip_z < TRUTH_FALL_HIP_M or abs(pitch) > TRUTH_FALL_PITCH_RAD:
            self.fell, self._fall_cycle = True, cycle
            self.fall_reason = (f"ground truth at cycle {cycle}: hip at {hip_z:.2f} m, torso pitch {pitch:.2f} rad "
                                f"(fall below {TRUTH_FALL_HIP_M} m or beyond {TRUTH_FALL_PITCH_RAD} rad)")
            self._end(cycle, "fell")

    def on_phase(self, cycle: int, phase: int, previous: int, transition: bool, step: int, reason: str = "",
                 truth_before: Optional[tuple] = None) -> None:
        """Phase of sample ``cycle``; ``truth_before`` = (q, v) of sample cycle - 1 (the pre-impact state).
        Phases come in cycle order; one past the walk's end only lists its impact."""
        if self.after_end(cycle):
            if is_step(phase, previous, transition):
                self.impact_cycles_after_end.append(int(cycle))
            return
        self._prev_q, self._prev_v = truth_before if truth_before is not None else (None, None)
        if phase == PHASE_FALLEN and not self.fell:
            self.fell, self._fall_cycle = True, cycle
            self.fall_reason = reason or "commutation reported a fall"
            self._end(cycle, "fell")
        if is_step(phase, previous, transition):
            old_stance = 0 if previous == PHASE_SINGLE_LEFT else 1
            new_stance = 1 - old_stance
            hip_x, length, theta_dot = pre_impact_figures(self.model, self._data, self._prev_q, self._prev_v,
                                                          old_stance)
            self.impacts.append(Impact(step=step, cycle=cycle, t_s=cycle * self.period_s, hip_x_m=hip_x,
                                       step_length_m=length, theta_dot_minus=float(theta_dot), new_stance=new_stance))
            if self.end_steps is not None and self.steps >= self.end_steps:
                self._end(cycle, "steps")
        if self.end_time_s and cycle * self.period_s >= self.end_time_s:
            self._end(cycle, "duration")
        self.last_phase = phase

    def on_status(self, cycle: int, y: np.ndarray, walking: bool) -> None:
        """The controller's outputs y of sample ``cycle`` [rad]; ``walking``: MODE_WALK."""
        if walking and not self.after_end(cycle):
            self._y.append((int(cycle), np.asarray(y, dtype=float).copy()))

    def on_command(self, effort: np.ndarray, cycle: Optional[int] = None) -> None:
        """The command answering sample ``cycle`` (None: not known, taken as inside the walk)."""
        if cycle is None or not self.after_end(cycle):
            self.max_effort_nm = max(self.max_effort_nm, float(np.max(np.abs(effort))))

    @property
    def steps(self) -> int:
        return len(self.impacts)

    def summary(self) -> dict:
        imp = self.impacts
        figures = walk_figures(imp, self.settle_steps)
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
            "mean_speed_mps": figures["mean_speed_mps"],
            "mean_step_length_m": figures["mean_step_length_m"],
            "speed_std_mps": figures["speed_std_mps"],
            "settle_steps": self.settle_steps,
            "cycles": self.cycles,
            "sim_time_s": sim_time_s(self.cycles, self.period_s),
            "tracking_rms_rad": float(np.sqrt(np.mean(ys**2))) if ys.size else None,
            "tracking_max_rad": float(np.max(np.abs(ys))) if ys.size else None,
            "tracking_samples": int(ys.shape[0]),
            "max_effort_nm": self.max_effort_nm,
            "theta_dot_minus": thd,
            "theta_dot_minus_rel_change": rel_change,
            "step_lengths_m": [i.step_length_m for i in imp],
            "impact_cycles": [i.cycle for i in imp],
            "impact_hip_x_m": [i.hip_x_m for i in imp],
            "impact_cycles_after_end": list(self.impact_cycles_after_end),
        }
