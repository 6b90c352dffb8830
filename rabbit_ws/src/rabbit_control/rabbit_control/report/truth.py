"""The walk's quantities from a recording, with the same definitions as `rabbit walk`.

Steps, speed, step length and the per-impact figures are graph.monitor's functions
(``is_step``, ``pre_impact_figures``, ``walk_figures``, ``segment_figures``) applied to the
recorded /rabbit/phase and the pre-impact sample's state, so ``rabbit report`` prints the
speed ``rabbit walk`` printed for the same run.

State source: the plant's ground truth (/rabbit/sim/joint_states: the true q, v) when the
recording has it; otherwise the estimator's /rabbit/state (q, v), named ``estimate`` in
every figure and summary that uses it.

theta, theta-dot and sigma along the walk are computed about the stance foot (the
commutation's stance leg of that sample) with rabbit_description.model from the true q, v.
Without the truth, sigma at impact is estimated from the zero dynamics rather than read off
the differentiated encoder signal: over a step sigma-dot = m g x_c(q) depends on q only
(seed eq. 15), so sigma(t) = c + integral of m g x_c dt, the constant c fitted (least
squares) to the estimator's sigma over the whole step, which averages its noise out.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, List, Optional

import numpy as np

from rabbit_control.graph.monitor import (PHASE_SINGLE_LEFT, PHASE_SINGLE_RIGHT, Impact, is_step,
                                          pre_impact_figures, segment_figures, sim_time_s, walk_figures)
from rabbit_control.report.data import T_HZD, T_PHASE, T_SIM_JOINTS, T_STATE, RunData

TRUTH, ESTIMATE = "ground truth (/rabbit/sim/joint_states)", "estimate (/rabbit/state)"
DEFAULT_SETTLE_STEPS = 10   # rabbit walk's default (WalkOptions.settle_steps)


def period_s(run: RunData, default: float = 0.0015) -> float:
    """The sample period [s]: stamp / cycle of the phase messages (lockstep: exactly k * period)."""
    ph = run.get(T_PHASE)
    if ph is None:
        return default
    c = ph["cycle"].astype(float)
    ok = c > 0
    return float(np.median(ph["t_s"][ok] / c[ok])) if ok.any() else default


@dataclass
class StateTrack:
    """q, v per cycle (rows), from the truth or the estimate."""

    source: str
    cycles: np.ndarray
    q: np.ndarray
    v: np.ndarray

    def at(self, cycle: int) -> Optional[tuple]:
        i = int(np.searchsorted(self.cycles, cycle))
        if i < len(self.cycles) and self.cycles[i] == cycle:
            return self.q[i], self.v[i]
        return None


def state_track(run: RunData) -> Optional[StateTrack]:
    period = period_s(run)
    js = run.get(T_SIM_JOINTS)
    if js is not None and js["position"].ndim == 2 and js["position"].shape[1] == 7 and js["velocity"].shape[1] == 7:
        cyc = np.rint(js["t_s"] / period).astype(np.int64)
        return _unique(TRUTH, cyc, js["position"], js["velocity"])
    st = run.get(T_STATE)
    if st is not None and st["q"].ndim == 2 and st["q"].shape[1] == 7:
        ok = st["valid"]
        return _unique(ESTIMATE, st["cycle"][ok].astype(np.int64), st["q"][ok], st["v"][ok])
    return None


def _unique(source: str, cycles: np.ndarray, q: np.ndarray, v: np.ndarray) -> StateTrack:
    """One row per cycle (a re-published sample is recorded twice), ascending."""
    order = np.argsort(cycles, kind="stable")
    cycles, q, v = cycles[order], q[order], v[order]
    keep = np.ones(len(cycles), bool)
    keep[1:] = np.diff(cycles) != 0
    return StateTrack(source, cycles[keep], np.asarray(q[keep], float), np.asarray(v[keep], float))


def phase_rows(run: RunData) -> List[tuple]:
    """(cycle, phase, previous, transition, step) of each distinct cycle, ascending."""
    ph = run.get(T_PHASE)
    if ph is None:
        return []
    prev = ph.get("previous", np.zeros_like(ph["phase"]))
    rows, seen = [], set()
    for c, p, pp, tr, s in zip(ph["cycle"], ph["phase"], prev, ph["transition"], ph["step"]):
        if int(c) in seen:
            continue
        seen.add(int(c))
        rows.append((int(c), int(p), int(pp), bool(tr), int(s)))
    rows.sort()
    return rows


def impacts(run: RunData, model: Any, track: Optional[StateTrack] = None) -> List[Impact]:
    """Every step of the run, as WalkMonitor records it (figures from the pre-impact sample)."""
    track = track if track is not None else state_track(run)
    data = model.create_data()
    period = period_s(run)
    out = []
    for cycle, phase, previous, transition, step in phase_rows(run):
        if not is_step(phase, previous, transition):
            continue
        old = 0 if previous == PHASE_SINGLE_LEFT else 1
        before = track.at(cycle - 1) if track is not None else None
        q, v = before if before is not None else (None, None)
        hip_x, length, theta_dot = pre_impact_figures(model, data, q, v, old)
        out.append(Impact(step=step, cycle=cycle, t_s=cycle * period, hip_x_m=hip_x, step_length_m=length,
                          theta_dot_minus=theta_dot, new_stance=1 - old))
    return out


def gait_switches(run: RunData, imp: List[Impact]) -> tuple[str, List[tuple[int, str]]]:
    """(first gait, [(first step walked on the new gait, gait)]) from the controller's status."""
    hzd = run.get(T_HZD)
    if hzd is None or "gait" not in hzd or len(hzd["gait"]) == 0:
        return run.gait or "", []
    order = np.argsort(hzd["cycle"], kind="stable")
    cyc, gaits = hzd["cycle"][order], hzd["gait"][order]
    switches = []
    for i in np.flatnonzero(gaits[1:] != gaits[:-1]) + 1:
        c = int(cyc[i])
        done = sum(1 for m in imp if m.cycle <= c)   # steps completed when the new gait took over
        switches.append((done + 1, str(gaits[i])))
    return str(gaits[0]), switches


def design_speed(gait: str) -> Optional[float]:
    """The gait's design speed [m/s] from its file (a library name or a path), None if not found."""
    try:
        from pathlib import Path

        from rabbit_control.hzd.gait import library_gait_path, load_gait
        path = gait if Path(gait).is_file() else library_gait_path(Path(gait).stem)
        v = load_gait(path).figures.get("speed_mps")
        return float(v) if v is not None else None
    except Exception:  # noqa: BLE001 - a gait of another model or a missing file: no design figure
        return None


def walk_summary(run: RunData, model: Any, settle_steps: int = DEFAULT_SETTLE_STEPS) -> dict:
    """steps, mean speed and step length (monitor.walk_figures), cycles, sim time, and per gait segment
    the design and the measured speed."""
    track = state_track(run)
    imp = impacts(run, model, track)
    fig = walk_figures(imp, settle_steps)
    rows = phase_rows(run)
    cycles = rows[-1][0] + 1 if rows else 0
    out = {"steps": fig["steps"], "mean_speed_mps": fig["mean_speed_mps"],
           "mean_step_length_m": fig["mean_step_length_m"], "speed_std_mps": fig["speed_std_mps"],
           "settle_steps": settle_steps,
           # the recording's extent: it runs on past the cycle `rabbit walk` stopped watching at, so these are
           # named apart from the walk summary's `cycles` / `sim_time_s` (same definition, other span)
           "cycles_recorded": cycles, "sim_time_recorded_s": sim_time_s(cycles, period_s(run)),
           "walk_figures_source": track.source if track is not None else None}
    first, switches = gait_switches(run, imp)
    if switches:
        segs = segment_figures(imp, switches, first)
        for s in segs:
            s["design_speed_mps"] = design_speed(s["gait"])
        out["gait_segments"] = segs
    return out


# ----------------------------------------------------------------- the limit cycle and the Poincaré section

def stance_of(run: RunData) -> dict:
    """cycle -> stance leg (0 left, 1 right) of the single-support samples."""
    return {c: (0 if p == PHASE_SINGLE_LEFT else 1) for c, p, *_ in phase_rows(run)
            if p in (PHASE_SINGLE_LEFT, PHASE_SINGLE_RIGHT)}


def orbit(run: RunData, model: Any) -> Optional[dict]:
    """t, theta, theta_dot, sigma per single-support sample, about the stance foot, and the source.

    From the ground truth via the model; without it, the estimator's own theta, theta_dot and sigma."""
    track = state_track(run)
    if track is None:
        return None
    stance = stance_of(run)
    period = period_s(run)
    if track.source == TRUTH:
        data = model.create_data()
        # the samples between the true touchdown and the commutation's (debounced) transition belong to
        # the next step already: left out rather than drawn about the foot that has just lifted
        late = _late_samples(run, model, track, data)
        rows = []
        for c, q, v in zip(track.cycles, track.q, track.v):
            leg = stance.get(int(c))
            if leg is None or int(c) in late:
                continue
            th, thd = model.virtual_leg_angle_rate(data, q, v, leg)
            rows.append((c * period, th, thd, model.angular_momentum_about_foot(data, q, v, leg)))
        if not rows:
            return None
        t, th, thd, sg = map(np.asarray, zip(*rows))
        return {"source": TRUTH, "t_s": t, "theta": th, "theta_dot": thd, "sigma": sg}
    st = run.get(T_STATE)
    ok = st["valid"] & np.array([int(c) in stance for c in st["cycle"]], bool)
    if not ok.any():
        return None
    return {"source": ESTIMATE, "t_s": st["t_s"][ok], "theta": st["theta"][ok], "theta_dot": st["theta_dot"][ok],
            "sigma": st["sigma"][ok]}


def sigma_minus(run: RunData, model: Any) -> tuple[np.ndarray, Optional[str]]:
    """(sigma- of each impact [kg m^2/s], source): the angular momentum about the old stance foot on
    the sample before each impact -- true, or estimated from the zero dynamics (module text)."""
    track = state_track(run)
    imp = impacts(run, model, track)
    if track is None or not imp:
        return np.array([]), None
    data = model.create_data()
    if track.source == TRUTH:
        out = []
        for m in imp:
            before = true_pre_impact(track, model, data, m)
            if before is not None:
                out.append(model.angular_momentum_about_foot(data, before[0], before[1], 1 - m.new_stance))
        return np.asarray(out), TRUTH + ", last sample before touchdown"
    return _sigma_minus_from_zero_dynamics(run, model, imp), ESTIMATE + ", fitted to the zero dynamics"


def _late_samples(run: RunData, model: Any, track: StateTrack, data: Any) -> set:
    out = set()
    for m in impacts(run, model, track):
        c = pre_impact_cycle(track, model, data, m)
        if c is not None:
            out.update(range(c + 1, m.cycle))
    return out


def pre_impact_cycle(track: StateTrack, model: Any, data: Any, m: Impact, search: int = 200) -> Optional[int]:
    """The cycle of true_pre_impact()."""
    for c in range(m.cycle - 1, max(m.cycle - 1 - search, -1), -1):
        qv = track.at(c)
        if qv is not None and float(model.foot_velocity(data, qv[0], qv[1], m.new_stance)[1]) < -0.02:
            return c
    return None


def true_pre_impact(track: StateTrack, model: Any, data: Any, m: Impact, search: int = 200) -> Optional[tuple]:
    """(q, v) of the last true sample before the swing foot struck. The commutation sees the impact
    through the debounced contact switch, a few samples after the plant's impact: sample
    ``cycle - 1`` is then already post-impact. Walk back to the last sample with the new stance
    foot still descending (vertical velocity below -0.02 m/s)."""
    c = pre_impact_cycle(track, model, data, m, search)
    return track.at(c) if c is not None else None


def _sigma_minus_from_zero_dynamics(run: RunData, model: Any, imp: List[Impact]) -> np.ndarray:
    st = run.get(T_STATE)
    ok = st["valid"]
    cyc, q, sig = st["cycle"][ok].astype(np.int64), st["q"][ok], st["sigma"][ok]
    data = model.create_data()
    mg = float(model.total_mass * model.gravity) if hasattr(model, "total_mass") else None
    if mg is None:
        import pinocchio as pin
        mg = float(pin.computeTotalMass(model.model)) * float(np.linalg.norm(model.model.gravity.linear))
    period = period_s(run)
    out = []
    starts = [None] + [m.cycle for m in imp[:-1]]
    for m, c0 in zip(imp, starts):
        sel = (cyc < m.cycle) & ((cyc >= c0) if c0 is not None else (cyc >= m.cycle - 2000))
        if sel.sum() < 3:
            continue
        old = 1 - m.new_stance
        xc = np.array([model.center_of_mass(data, qi)[0] - model.foot_position(data, qi, old)[0] for qi in q[sel]])
        integral = np.concatenate([[0.0], np.cumsum(0.5 * (xc[1:] + xc[:-1]) * np.diff(cyc[sel]) * period)]) * mg
        c = float(np.mean(sig[sel] - integral))
        out.append(c + integral[-1])
    return np.asarray(out)


__all__ = ["TRUTH", "ESTIMATE", "state_track", "impacts", "walk_summary", "orbit", "sigma_minus", "period_s",
           "design_speed", "gait_switches"]
