"""Closed-loop Poincare analysis: the full-order return map of plant + controller + 1.5 ms sampling.

The closed loop is the offline loop (rabbit_control.graph.offline: encoder driver, estimator,
commutation, HZD controller, the simulator's plant and sensors), walked from the seed's push
start for ``settle_steps`` steps -- repeated steps converge on the fixed point. The section
is theta = theta_sec, a sample just before impact (s ~ ``s_section``) in single support. The
map's state is the plant's, in stance-relative coordinates,

    z = (pitch, hip_st, knee_st, hip_sw, knee_sw, and their five rates)      (the stance foot pinned)

and P(z) = the state at the next crossing of theta_sec one step later, interpolated linearly
in theta between the two samples bracketing it, relabelled to the new stance leg. The
Jacobian is taken by central finite differences: a deep copy of the whole loop at the
fixed point's sample, its plant state moved by +-h along each coordinate (the controller's
internal state -- velocity-filter history, held command -- is the nominal one: those memory
directions decay within a few samples), walked one step. The map has one eigenvalue near 0
(the flow direction through the section) and, under input-output linearisation with fast
output dynamics, one eigenvalue near delta^2_zero (the restricted Poincare map of the
hybrid zero dynamics) with the rest near 0; under joint PD the outputs are not zeroed, so
the transverse eigenvalues are what the PD leaves of them and the zero dynamics' one moves.

Sampling and quantisation make the map slightly non-smooth (the sample phase relative to
the crossing, encoder counts of 0.4 mrad), hence perturbations of a few counts (h) and
central differences; the residual |P(z*) - z*| of the fixed point is reported.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Optional

import numpy as np

from rabbit_description.model import HIP, IPITCH, KNEE


@dataclass
class ClosedLoopResult:
    law: str
    feedforward: bool
    eigenvalues: np.ndarray
    fixed_point: np.ndarray
    residual: float
    theta_section_rad: float
    step_of_section: int

    @property
    def dominant_abs(self) -> float:
        return float(np.max(np.abs(self.eigenvalues)))

    def to_json(self) -> dict:
        ev = sorted(self.eigenvalues, key=lambda x: -abs(x))
        return {"law": self.law + ("+u*" if self.feedforward else ""),
                "eigenvalues_abs": [float(abs(e)) for e in ev],
                "eigenvalues": [[float(np.real(e)), float(np.imag(e))] for e in ev],
                "dominant_abs": self.dominant_abs,
                "fixed_point": {"z": [float(x) for x in self.fixed_point],
                                "coordinates": "pitch, hip_st, knee_st, hip_sw, knee_sw [rad], then their rates "
                                               "[rad/s]", "theta_section_rad": self.theta_section_rad,
                                "residual": self.residual, "after_steps": self.step_of_section}}


def _idx(st: int):
    sw = 1 - st
    return (IPITCH, HIP[st], KNEE[st], HIP[sw], KNEE[sw])


class _Loop:
    """The offline loop, one cycle at a time (the body of OfflineRun.run, without the monitor)."""

    def __init__(self, off):
        self.off = off
        self.k = 0
        self.stance = None
        self.steps = 0
        period = off.sim.config.period_s
        self.walk_cycle = int(round(off.scenario.walk_time_s / period))
        push = off.scenario.push
        self.push = push
        self.push_cycle = int(round(push[0] / period)) if push is not None else -1

    def copy(self) -> "_Loop":
        """An independent copy (every core survives copy.deepcopy bit for bit: test_core_copies)."""
        return copy.deepcopy(self)

    def theta(self, leg: int) -> float:
        p = self.off.sim.plant
        if not hasattr(self, "_data"):
            self._data = p.rabbit.create_data()
        return float(p.rabbit.virtual_leg_angle(self._data, p.q, leg))

    def cycle(self) -> None:
        off, k = self.off, self.k
        t = k * off.sim.config.period_s
        if k == self.walk_cycle:
            off.commutation.request_walk()
        if k == self.push_cycle:
            off.sim.push(self.push[1], self.push[2])
        r = off.sim.read_sensors()
        d = off.driver.step(t, k, joint_counts=r.joint_counts, motor_counts=r.motor_counts,
                            torso_counts=r.torso_counts, boom_surge_counts=r.boom_surge_counts,
                            boom_pitch_counts=r.boom_pitch_counts, contact=r.contact)
        est = off.estimator.step(t, k, d.position, d.velocity, off.stance_prev)
        ph = off.commutation.step(t, k, est, d.contact)
        out = off.controller.step(t, k, est, ph)
        off.sim.apply_command(k, out.effort)
        off.sim.step()
        off.stance_prev = ph.stance_leg
        if int(ph.phase) in (1, 2):
            st = 0 if int(ph.phase) == 1 else 1
            if self.stance is not None and st != self.stance:
                self.steps += 1
            self.stance = st
        if off.sim.plant.fallen:
            raise RuntimeError(f"closed loop: the robot fell at cycle {k}")
        self.k += 1

    def z(self) -> np.ndarray:
        p = self.off.sim.plant
        i = _idx(self.stance)
        return np.array([p.q[j] for j in i] + [p.v[j] for j in i])


def _set_state(loop: _Loop, z: np.ndarray) -> None:
    sim = loop.off.sim
    st = loop.stance
    p = sim.plant
    foot_x = float(p.rabbit.foot_positions(p.rabbit.create_data(), p.q)[st][0])
    i = _idx(st)
    order = (IPITCH, HIP[0], KNEE[0], HIP[1], KNEE[1])
    angles = [z[i.index(j)] for j in order]
    rates = [z[5 + i.index(j)] for j in order]
    init = sim.pinned_state(st, angles, rates, foot_x_m=foot_x)
    p.reset(np.array(init.q), np.array(init.v), init.in_contact, t_s=sim.time_s)
    sim._reading = None
    sim._truth = None


def _next_crossing(loop: _Loop, theta_sec: float, max_cycles: int = 4000) -> np.ndarray:
    start_steps = loop.steps
    prev = None
    for _ in range(max_cycles):
        loop.cycle()
        if loop.steps == start_steps:
            continue
        if loop.steps > start_steps + 1:
            raise RuntimeError("closed loop: two impacts before the section was crossed again")
        th, z = loop.theta(loop.stance), loop.z()
        if prev is not None and prev[0] < theta_sec <= th:
            a = (theta_sec - prev[0]) / (th - prev[0])
            return prev[1] + a * (z - prev[1])
        prev = (th, z)
    raise RuntimeError("closed loop: the section was not crossed again")


def closed_loop_analysis(gait, law: str = "pd", *, feedforward: bool = False, params=None, settle_steps: int = 14,
                         s_section: float = 0.9, h_angle: float = 4e-3, h_rate: float = 4e-2,
                         progress: Optional[callable] = None) -> ClosedLoopResult:
    """Eigenvalues of the closed loop's full-order Poincare map at its fixed point (see the module)."""
    from rabbit_control.control.hzd_controller import ControllerConfig
    from rabbit_control.graph.offline import OfflineRun
    from rabbit_description.parameters import load_parameters

    params = params if params is not None else load_parameters()
    off = OfflineRun(gait, params, controller_config=ControllerConfig(law=law, pd_feedforward=feedforward),
                     settle_steps=2)
    loop = _Loop(off)
    th_sec = gait.theta_plus + s_section * (gait.theta_minus - gait.theta_plus)
    # repeated steps to the fixed point; stop at the first sample past the section of step settle_steps
    while True:
        loop.cycle()
        if loop.steps >= settle_steps and loop.theta(loop.stance) >= th_sec:
            break
        if loop.k > 200000:
            raise RuntimeError("closed loop: no walking gait reached")
    theta0 = loop.theta(loop.stance)     # the section through this sample: the nominal input lies on it
    z0 = loop.z()

    def P(z):
        lp = loop.copy()
        _set_state(lp, z)
        return _next_crossing(lp, theta0)

    pz0 = P(z0)
    h = np.array([h_angle] * 5 + [h_rate] * 5)
    J = np.zeros((10, 10))
    for j in range(10):
        e = np.zeros(10)
        e[j] = h[j]
        J[:, j] = (P(z0 + e) - P(z0 - e)) / (2 * h[j])
        if progress:
            progress(f"  column {j + 1}/10")
    # scale-free eigenvalues: in coordinates scaled by h (similar matrix: same eigenvalues)
    ev = np.linalg.eigvals(J)
    res = float(np.max(np.abs((pz0 - z0) / h)))
    return ClosedLoopResult(law, feedforward, ev, z0, res, theta0, loop.steps)
