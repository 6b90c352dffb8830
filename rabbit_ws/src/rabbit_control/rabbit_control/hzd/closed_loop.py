"""Closed-loop Poincare analysis: the full-order return map of plant + controller + 1.5 ms sampling.

The closed loop is the offline loop (rabbit_control.graph.offline: encoder driver, estimator,
commutation, HZD controller, the simulator's plant and sensors), walked from ``start`` (the push
start, as ``rabbit walk``, or on the gait's orbit) for ``settle_steps`` steps and on until one step
moves the section state by less than ``tolerance`` (in units of h; at most ``max_settle_steps``,
else flagged). The section is theta = theta_sec, a sample just before impact (s ~ ``s_section``) in
single support. The map's state is the plant's, in stance-relative coordinates,

    z = (pitch, hip_st, knee_st, hip_sw, knee_sw, and their five rates)      (the stance foot pinned)

and P(z) = the state at the next crossing of theta_sec one step later, interpolated linearly
in theta between the two samples bracketing it, relabelled to the new stance leg. A
perturbed start is a deep copy of the whole loop at a section sample with its plant state moved;
the encoder driver's velocity window is moved with it (as if the plant had been on the moved
state all along), so that the controller's memory is consistent and an angle perturbation is not
read as a velocity spike.

The map is not smooth: the impact falls at a varying phase of the 1.5 ms samples and is seen a few
samples late, encoders count 0.4 mrad. With perturbations of a few h, which move the impact by
several samples, a small-h central difference measures that sawtooth as much as the map (the old
14-step, one-pair estimate put walk_0p50 under PD at |lambda| 1.36, anywhere in 0.72-1.52 with
settle_steps and h). So the Jacobian is a least-squares fit over ``bases`` successive section
samples (each its own sample phase), every coordinate moved by +-a h for each a in
``amplitudes``: Y = c_base + J x + Q x^2 (Q diagonal: the curvature, which the +- design keeps out
of J). Reported: the rms of what no smooth fit explains (``fit_residual`` [h], the non-smoothness),
a bootstrap of the fit over its perturbations and the spread of the dominant |lambda| fitted at
each base alone; the larger, with the spread of the fits at each amplitude alone added in
quadrature, is the dominant eigenvalue's uncertainty. As a cross-check with no
derivatives, the largest-amplitude walks of the first base go on for ``transient_steps`` steps and
the slow eigenvalues of their own decay from step 1 on are fitted (exact DMD on the leading
singular directions of the deviations from the unperturbed walk; bootstrap over the walks).

Under input-output linearisation with fast output dynamics one eigenvalue lies near delta^2_zero
(the restricted Poincare map of the hybrid zero dynamics) and the rest near 0 (the test). Under
joint PD the outputs are not zeroed and the map is far less smooth (fit residual ~1 h against ~0.1 h
under IOL): the dominant figure is then flagged unreliable (``problems``) rather than printed as if
it were known.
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
    eigenvalues: np.ndarray          # of the fitted Jacobian, largest |lambda| first
    fixed_point: np.ndarray          # the first base's section state
    residual: float                  # max over the bases of |P(z_b) - z_b| / h
    theta_section_rad: float
    step_of_section: int
    eigenvalues_sd: np.ndarray = None       # bootstrap sd of each |lambda| (sorted by size)
    dominant_bootstrap_sd: float = 0.0      # of the dominant |lambda|: bootstrap over the perturbations
    dominant_by_base: np.ndarray = None     # the dominant |lambda| fitted at each base alone
    dominant_base_sd: float = 0.0           # their spread (the dependence on the sample phase)
    dominant_by_amplitude: np.ndarray = None   # the dominant |lambda| fitted at each amplitude alone
    dominant_amplitude_sd: float = 0.0      # their spread (what linear + quadratic does not capture)
    fit_residual: float = 0.0               # rms misfit of the linear fit [h]: the map's non-smoothness
    fit_scale: float = 0.0                  # rms perturbation [h]
    converged: bool = True
    settle_moved: float = 0.0               # the last settling step's move [h]
    transient_abs: float = float("nan")     # the walk's own decay ratio (no derivatives)
    transient_sd: float = float("nan")
    start: str = "rest"
    max_sd: float = 0.05
    amplitudes: tuple = ()
    bases: int = 0
    transient_steps: int = 0
    rows: list = None                       # (base, perturbation [h], response [h]) of every walked step
    failed: int = 0                         # perturbations whose step did not reach the section cleanly
    transient_eigenvalues: np.ndarray = None   # the DMD's, largest first
    walks: list = None

    @property
    def dominant_abs(self) -> float:
        return float(np.max(np.abs(self.eigenvalues)))

    @property
    def dominant_sd(self) -> float:
        """Uncertainty of the dominant |lambda|: the larger of the bootstrap's and the bases' spread (the
        non-smoothness, the sample phase), with the amplitudes' spread (the fit's model) added in quadrature."""
        return float(np.hypot(max(self.dominant_bootstrap_sd, self.dominant_base_sd), self.dominant_amplitude_sd))

    @property
    def dominant_is_real(self) -> bool:
        e = self.eigenvalues[0]
        return bool(abs(np.imag(e)) <= max(self.dominant_sd, 1e-9))

    @property
    def transient_agrees(self) -> bool:
        """The transient's ratio within 2 sigma (both uncertainties) of the dominant eigenvalue (a real one)."""
        tol = 2.0 * np.hypot(self.dominant_sd, self.transient_sd)
        return bool(abs(self.transient_abs - self.dominant_abs) <= tol)

    def problems(self) -> list:
        """Why the dominant figure should not be trusted ([] = it can be)."""
        out = []
        if not self.converged:
            out.append(f"fixed point not converged (last step moved {self.settle_moved:.2g} h)")
        if self.dominant_sd > self.max_sd:
            out.append(f"dominant |lambda| uncertain: sd {self.dominant_sd:.2g} > {self.max_sd:g} (per base "
                       f"{', '.join(f'{x:.3f}' for x in self.dominant_by_base)}; per amplitude "
                       f"{', '.join(f'{x:.3f}' for x in self.dominant_by_amplitude)})")
        if self.dominant_is_real and not self.transient_agrees:
            out.append(f"the walk's transient ratio {self.transient_abs:.3f} +- {self.transient_sd:.2g} disagrees")
        return out

    def to_json(self) -> dict:
        ev, sd = self.eigenvalues, self.eigenvalues_sd
        return {"law": self.law + ("+u*" if self.feedforward else ""),
                "eigenvalues_abs": [float(abs(e)) for e in ev],
                "eigenvalues_abs_sd": [float(x) for x in sd] if sd is not None else None,
                "eigenvalues": [[float(np.real(e)), float(np.imag(e))] for e in ev],
                "dominant_abs": self.dominant_abs,
                "dominant_abs_sd": self.dominant_sd,
                "reliable": not self.problems(),
                "problems": self.problems(),
                "jacobian_fit": {"bases": self.bases, "amplitudes_h": list(self.amplitudes),
                                 "dominant_abs_by_base": [float(x) for x in self.dominant_by_base],
                                 "dominant_abs_bootstrap_sd": self.dominant_bootstrap_sd,
                                 "dominant_abs_by_amplitude": [float(x) for x in self.dominant_by_amplitude],
                                 "residual_rms_h": self.fit_residual, "perturbation_rms_h": self.fit_scale},
                "transient": {"ratio": _num(self.transient_abs), "sd": _num(self.transient_sd),
                              "steps": self.transient_steps, "agrees": self.transient_agrees,
                              "eigenvalues": [[_num(np.real(e)), _num(np.imag(e))]
                                              for e in (self.transient_eigenvalues if self.transient_eigenvalues
                                                        is not None else [])]},
                "fixed_point": {"z": [float(x) for x in self.fixed_point],
                                "coordinates": "pitch, hip_st, knee_st, hip_sw, knee_sw [rad], then their rates "
                                               "[rad/s]", "theta_section_rad": self.theta_section_rad,
                                "residual": self.residual, "after_steps": self.step_of_section,
                                "start": self.start, "converged": self.converged,
                                "last_settling_move_h": self.settle_moved}}


def _num(x) -> Optional[float]:
    x = float(x)
    return None if np.isnan(x) else x


def _idx(st: int):
    sw = 1 - st
    return (IPITCH, HIP[st], KNEE[st], HIP[sw], KNEE[sw])


class _Loop:
    """The offline loop, one cycle at a time: OfflineRun's own cycle (``control`` then ``advance``, as its
    ``run``), without the monitor; steps counted by the stance leg, a fall raised."""

    def __init__(self, off):
        self.off = off
        self.k = 0
        self.stance = None
        self.steps = 0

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
        _, ph, out = off.control(k)
        off.advance(k, ph, out)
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


def _set_state(loop: _Loop, z: np.ndarray, *, consistent_memory: bool = True) -> None:
    """Move the plant to the stance-relative state z (the stance foot where it is).

    ``consistent_memory``: also move the encoder driver's velocity window (its last ``window``
    positions) as if the plant had been on the perturbed state all along (each past sample j
    periods back shifted by dq - j T dv), so a perturbation of an angle is not read as a velocity
    spike by the least-squares slope: the map is then that of the closed loop on the manifold of
    consistent controller memory, the one the walk itself iterates.
    """
    sim = loop.off.sim
    st = loop.stance
    p = sim.plant
    q0, v0 = np.array(p.q, dtype=float), np.array(p.v, dtype=float)
    foot_x = float(p.rabbit.foot_positions(p.rabbit.create_data(), p.q)[st][0])
    i = _idx(st)
    order = (IPITCH, HIP[0], KNEE[0], HIP[1], KNEE[1])
    angles = [z[i.index(j)] for j in order]
    rates = [z[5 + i.index(j)] for j in order]
    init = sim.pinned_state(st, angles, rates, foot_x_m=foot_x)
    sim.move_to(init)
    if consistent_memory:
        loop.off.driver.shift_history(np.asarray(init.q) - q0, np.asarray(init.v) - v0)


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


def _walk_sections(loop: _Loop, theta_sec: float, steps: int) -> list:
    """The section states of the next ``steps`` steps (the loop walked on)."""
    return [_next_crossing(loop, theta_sec) for _ in range(steps)]


def _fit_jacobian(rows, n_bases: int):
    """Least squares Y = c_base + J X + Q X^2 (Q diagonal per perturbed coordinate) over rows (base, X, Y),
    in scaled coordinates: J and the residuals. The even terms take up the map's curvature, which the
    +- design keeps out of J anyway, so that the residual is what no smooth map explains."""
    X = np.array([np.concatenate([x, x * x, np.eye(n_bases)[b]]) for b, x, _ in rows])
    Y = np.array([y for _, _, y in rows])
    coef, *_ = np.linalg.lstsq(X, Y, rcond=None)
    return coef[:10].T, Y - X @ coef


def _sorted_ev(J):
    ev = np.linalg.eigvals(J)
    return ev[np.argsort(-np.abs(ev), kind="stable")]


def _dmd_dominant(walks, rank: Optional[int] = None, rel: float = 0.1):
    """The slow eigenvalues of the walks' own step-to-step transients (exact DMD, no derivatives).

    ``walks``: arrays (steps, 10) of deviations from the unperturbed walk [h], from step 1 on (the fast
    modes gone). Pairs (d_k, d_k+1) from every walk; the map on the span of the leading singular vectors
    of the d_k (those above ``rel`` of the largest, or ``rank``) is fitted; its eigenvalues, largest first.
    """
    X = np.concatenate([w[:-1] for w in walks]).T
    Y = np.concatenate([w[1:] for w in walks]).T
    U, S, Vt = np.linalg.svd(X, full_matrices=False)
    r = rank if rank is not None else max(1, int(np.sum(S >= rel * S[0])))
    A = U[:, :r].T @ Y @ Vt[:r].T / S[:r]
    return _sorted_ev(A), r


def closed_loop_analysis(gait, law: str = "pd", *, feedforward: bool = False, params=None, start: str = "rest",
                         settle_steps: int = 8, max_settle_steps: int = 40, tolerance: float = 1.0,
                         s_section: float = 0.9, h_angle: float = 4e-3, h_rate: float = 4e-2,
                         amplitudes=(1.0, 2.0, 3.0), bases: int = 3, transient_steps: int = 6,
                         bootstrap: int = 200, max_sd: float = 0.05, consistent_memory: bool = True,
                         progress: Optional[callable] = None) -> ClosedLoopResult:
    """Eigenvalues of the closed loop's full-order Poincare map at its fixed point (see the module)."""
    from rabbit_control.control.hzd_controller import ControllerConfig
    from rabbit_control.graph.offline import OfflineRun
    from rabbit_control.graph.scenario import Scenario
    from rabbit_description.parameters import load_parameters

    params = params if params is not None else load_parameters()
    off = OfflineRun(gait, params, controller_config=ControllerConfig(law=law, pd_feedforward=feedforward),
                     scenario=Scenario(start=start), settle_steps=2)
    loop = _Loop(off)
    th_sec = gait.theta_plus + s_section * (gait.theta_minus - gait.theta_plus)
    h = np.array([h_angle] * 5 + [h_rate] * 5)
    say = progress or (lambda line: None)
    # 1. the fixed point: walk settle_steps, then on until one step moves the section state by less than
    #    ``tolerance`` (in units of h), at most max_settle_steps
    while True:
        loop.cycle()
        if loop.steps >= settle_steps and loop.theta(loop.stance) >= th_sec:
            break
        if loop.k > 200000:
            raise RuntimeError("closed loop: no walking gait reached")
    while True:
        theta_b = loop.theta(loop.stance)
        nxt = loop.copy()
        moved = float(np.max(np.abs((_next_crossing(nxt, theta_b) - loop.z()) / h)))
        if moved <= tolerance or loop.steps >= max_settle_steps:
            break
        loop = nxt
    converged = moved <= tolerance
    # 2. the Jacobian: at ``bases`` successive section samples (each with its own phase of the 1.5 ms samples
    #    against the impact), every coordinate moved by +-a h for each amplitude a, one step walked each; one
    #    least-squares fit of J (with an intercept per base) to all of them. At the first base the walks of
    #    the largest amplitude go on for ``transient_steps`` steps: the transient cross-check (3.)
    rows, base_info, per_base, walks, failed = [], [], [], [], 0
    a_long = max(amplitudes)
    for b in range(bases):
        theta_b, z_b = loop.theta(loop.stance), loop.z()

        def P(dx, steps=1, lp0=loop, th=theta_b, zb=z_b):
            lp = lp0.copy()
            _set_state(lp, zb + dx * h, consistent_memory=consistent_memory)
            return [(z - zb) / h for z in _walk_sections(lp, th, steps)]

        n_long = transient_steps if b == 0 else 1
        y0 = P(np.zeros(10), n_long)
        base_rows = [(b, np.zeros(10), y0[0])]
        for j in range(10):
            for a in amplitudes:
                for sign in (1.0, -1.0):
                    dx = np.zeros(10)
                    dx[j] = sign * a
                    try:
                        ys = P(dx, n_long if a == a_long else 1)
                    except RuntimeError:      # a second impact (a scuff) or a fall: outside the linear range
                        failed += 1
                        continue
                    base_rows.append((b, dx, ys[0]))
                    if len(ys) > 1:
                        walks.append(np.array(ys) - np.array(y0))
            say(f"  base {b + 1}/{bases}, column {j + 1}/10")
        rows += base_rows
        per_base.append(_sorted_ev(_fit_jacobian([(0, x, y) for _, x, y in base_rows], 1)[0]))
        base_info.append((theta_b, z_b, float(np.max(np.abs(y0[0]))), loop.steps))
        if b + 1 < bases:
            nxt = loop.copy()
            _next_crossing(nxt, theta_b)
            loop = nxt
    J, R = _fit_jacobian(rows, bases)
    ev = _sorted_ev(J)
    rng = np.random.default_rng(0)
    idx_by_base = [[i for i, r in enumerate(rows) if r[0] == b] for b in range(bases)]
    boot = []
    for _ in range(bootstrap):
        pick = [rows[i] for ids in idx_by_base for i in rng.choice(ids, len(ids))]
        boot.append(np.abs(_sorted_ev(_fit_jacobian(pick, bases)[0])))
    boot = np.array(boot)
    dom_base = np.array([abs(e[0]) for e in per_base])
    # the fit at each amplitude alone (all bases): how far the map is from linear + quadratic over the range
    dom_amp = np.array([abs(_sorted_ev(_fit_jacobian([r for r in rows if not np.any(r[1]) or
                                                      np.max(np.abs(r[1])) == a], bases)[0])[0])
                        for a in amplitudes]) if len(amplitudes) > 1 else np.array([abs(ev[0])])
    # 3. the transient cross-check: the walks' own decay from step 1 on, no derivatives (DMD), its spread
    #    by a bootstrap over the walks
    if len(walks) >= 2 and transient_steps >= 3:
        tr, rank = _dmd_dominant([w[1:] for w in walks])
        tr_boot = [abs(_dmd_dominant([walks[i][1:] for i in rng.choice(len(walks), len(walks))], rank)[0][0])
                   for _ in range(bootstrap)]
    else:
        tr, tr_boot = np.array([np.nan]), [np.nan]
    return ClosedLoopResult(
        law, feedforward, ev, base_info[0][1], max(i[2] for i in base_info), base_info[0][0], base_info[0][3],
        eigenvalues_sd=np.std(boot, axis=0), dominant_bootstrap_sd=float(np.std(boot[:, 0])),
        dominant_by_base=dom_base, dominant_base_sd=float(np.std(dom_base, ddof=1)) if bases > 1 else 0.0,
        dominant_by_amplitude=dom_amp, dominant_amplitude_sd=float(np.std(dom_amp, ddof=1)) if len(dom_amp) > 1 else 0.0,
        fit_residual=float(np.sqrt(np.mean(R ** 2))),
        fit_scale=float(np.sqrt(np.mean(np.array([x for _, x, _ in rows]) ** 2))), converged=converged,
        settle_moved=moved, transient_abs=float(abs(tr[0])), transient_sd=float(np.std(tr_boot)),
        transient_eigenvalues=tr, start=start, max_sd=max_sd, amplitudes=tuple(amplitudes), bases=bases,
        transient_steps=transient_steps, rows=rows, walks=walks, failed=failed)
