"""The report's figures (PNG, matplotlib Agg), each after one of the seed's figures.

Every function takes the run's data and an output directory, writes one PNG and returns
its path, or returns None when the recording lacks the topic it needs (the caller
notes the skip). Time axes are the sample times [s]; angles in rad, torques in N m,
forces in N, angular momentum in kg m^2/s.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rabbit_control.report.data import (T_COMMAND, T_HZD, T_PLANT, T_SIM_JOINTS, T_STATE,  # noqa: E402
                                        RunData, impact_cycles, impact_times_s)
from rabbit_control.report import truth  # noqa: E402

OUTPUT_NAMES = ("stance hip", "stance knee", "swing hip", "swing knee")  # HzdStatus order
JOINT_LABELS = ("left hip", "left knee", "right hip", "right knee")       # actuated order
LEG_COLOURS = ("C0", "C3")  # left, right (as in the stick figures)
DPI = 110


def step_window(run: RunData, n_steps: int, t_end_s: float) -> tuple[float, float]:
    """[t0, t1] [s] spanning the last ``n_steps`` complete steps; the last 1 s if there are fewer."""
    impacts = impact_times_s(run)
    if len(impacts) > n_steps:
        return float(impacts[-1 - n_steps]), float(impacts[-1])
    return max(0.0, t_end_s - 1.0), t_end_s


def _in(t: np.ndarray, window: tuple[float, float]) -> np.ndarray:
    return (t >= window[0]) & (t <= window[1])


def _mark_impacts(ax: plt.Axes, run: RunData, window: tuple[float, float]) -> None:
    for ti in impact_times_s(run):
        if window[0] <= ti <= window[1]:
            ax.axvline(ti, color="0.6", lw=0.8, ls=":")


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def joint_tracking(run: RunData, out: Path, n_steps: int = 3) -> Optional[Path]:
    """Fig. 17: each output's joint angle h0(q) against its target hd(theta), last steps."""
    hzd = run.get(T_HZD)
    if hzd is None:
        return None
    window = step_window(run, n_steps, float(hzd["t_s"][-1]))
    sel = _in(hzd["t_s"], window)
    t = hzd["t_s"][sel]
    fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
    for i, ax in enumerate(axes.flat):
        ax.plot(t, hzd["h_desired"][sel, i], "k--", lw=1.2, label="target $h_d(\\theta)$")
        ax.plot(t, hzd["h_actual"][sel, i], "C0", lw=1.2, label="measured $h_0(q)$")
        _mark_impacts(ax, run, window)
        ax.set_title(OUTPUT_NAMES[i])
        ax.set_ylabel("angle [rad]")
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time [s]")
    axes[0, 0].legend(loc="best", fontsize=8)
    fig.suptitle(f"Joint angles and their virtual-constraint targets (seed Fig. 17){_gait(run)}\n"
                 "dotted lines: impacts; outputs relabelled at each impact")
    return _save(fig, out / "joint_tracking.png")


def _gait(run: RunData) -> str:
    return f", gait {run.gait}" if run.gait else ""


def torques(run: RunData, out: Path, n_steps: int = 2, limit_nm: Optional[float] = None) -> Optional[Path]:
    """Fig. 18: commanded joint torques over the last two steps."""
    cmd = run.get(T_COMMAND)
    if cmd is None:
        return None
    window = step_window(run, n_steps, float(cmd["t_s"][-1]))
    sel = _in(cmd["t_s"], window)
    fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for leg, ax in enumerate(axes):
        for j, style in ((0, "C0"), (1, "C3")):
            k = 2 * leg + j
            ax.plot(cmd["t_s"][sel], cmd["effort"][sel, k], style, lw=1.0, label=JOINT_LABELS[k])
        if limit_nm is not None:
            for sgn in (1, -1):
                ax.axhline(sgn * limit_nm, color="k", lw=0.8, ls="--")
        _mark_impacts(ax, run, window)
        ax.set_ylabel("torque [N m]")
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    lim = f"; dashed: torque limit ±{limit_nm:g} N m" if limit_nm is not None else ""
    fig.suptitle(f"Commanded torques over {n_steps} steps (seed Fig. 18){lim}")
    return _save(fig, out / "torques.png")


def limit_cycle(run: RunData, out: Path, model=None) -> Optional[Path]:
    """Fig. 12(d): the walk on (theta, theta_dot) about the stance foot, coloured by time.

    From the plant's ground truth (true q, v through the model) when recorded, else the
    estimator's theta, theta_dot; the title names the source."""
    orb = truth.orbit(run, model) if model is not None else None
    if orb is None:
        st = run.get(T_STATE)
        if st is None:
            return None
        ok = st["valid"]
        orb = {"source": truth.ESTIMATE, "t_s": st["t_s"][ok], "theta": st["theta"][ok],
               "theta_dot": st["theta_dot"][ok]}
    if len(orb["t_s"]) == 0:
        return None
    fig, ax = plt.subplots(figsize=(7, 5.5))
    sc = ax.scatter(orb["theta"], orb["theta_dot"], c=orb["t_s"], s=2, cmap="viridis")
    fig.colorbar(sc, ax=ax, label="time [s]")
    ax.set_xlabel(r"virtual-leg angle $\theta$ about the stance foot [rad]")
    ax.set_ylabel(r"$\dot\theta$ [rad/s]")
    ax.set_title("Limit cycle projected on $(\\theta, \\dot\\theta)$ (seed Fig. 12d); each step runs\n"
                 f"left to right, impacts jump back. Source: {orb['source']}", fontsize=9)
    ax.grid(alpha=0.3)
    return _save(fig, out / "limit_cycle.png")


def sigma_before_impacts(run: RunData) -> np.ndarray:
    """The estimator's sigma [kg m^2/s] on the last valid state sample before each impact (the raw
    estimate; the Poincaré figure uses truth.sigma_minus, which prefers the ground truth)."""
    st = run.get(T_STATE)
    cycles = impact_cycles(run)
    if st is None or len(cycles) == 0:
        return np.array([])
    ok = st["valid"]
    c, sigma = st["cycle"][ok], st["sigma"][ok]
    idx = np.searchsorted(c, cycles, side="left") - 1  # last sample strictly before the impact cycle
    return sigma[idx[idx >= 0]]


def poincare_points(run: RunData, model=None) -> tuple[np.ndarray, Optional[str]]:
    """(sigma- per impact, source): truth.sigma_minus with a model, else the raw estimate."""
    if model is not None:
        s, src = truth.sigma_minus(run, model)
        if len(s):
            return s, src
    s = sigma_before_impacts(run)
    return s, (truth.ESTIMATE + ", last sample before the impact") if len(s) else None


def poincare(run: RunData, out: Path, model=None) -> Optional[Path]:
    """Fig. 13: step-to-step map of sigma-: sigma-(k+1) against sigma-(k), with the identity."""
    s, source = poincare_points(run, model)
    if len(s) < 2:
        return None
    fig, ax = plt.subplots(figsize=(6, 6.3))
    pad = max(0.15 * float(np.ptp(s)), 0.05 * float(np.abs(s).max()), 1e-3)
    lo, hi = float(s.min()) - pad, float(s.max()) + pad
    ax.plot([lo, hi], [lo, hi], "k--", lw=0.8, label="identity (fixed points)")
    ax.plot(s[:-1], s[1:], "C0-", lw=0.6, alpha=0.5)
    ax.scatter(s[:-1], s[1:], c=np.arange(len(s) - 1), cmap="plasma", s=18, zorder=3,
               label="step k → k+1 (colour: k)")
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_aspect("equal")
    ax.set_xlabel(r"$\sigma^-_k$ [kg m$^2$/s]")
    ax.set_ylabel(r"$\sigma^-_{k+1}$ [kg m$^2$/s]")
    ax.set_title("Poincaré map of the angular momentum about the stance foot\nbefore impact (seed Fig. 13); "
                 f"source: {source}", fontsize=9)
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, out / "poincare.png")


def ground_forces(run: RunData, out: Path, n_steps: int = 3, weight_n: Optional[float] = None) -> Optional[Path]:
    """Fig. 16: normal ground reaction force on each leg end."""
    plant = run.get(T_PLANT)
    if plant is None:
        return None
    window = step_window(run, n_steps, float(plant["t_s"][-1]))
    sel = _in(plant["t_s"], window)
    fig, ax = plt.subplots(figsize=(10, 4))
    for leg, name in enumerate(("left", "right")):
        ax.plot(plant["t_s"][sel], plant["normal_force"][sel, leg], LEG_COLOURS[leg], lw=1.0, label=f"{name} leg")
    if weight_n is not None:
        ax.axhline(weight_n, color="k", lw=0.8, ls="--", label=f"robot weight {weight_n:.0f} N")
    _mark_impacts(ax, run, window)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("normal force [N]")
    ax.set_title("Normal ground reaction forces (seed Fig. 16); a leg in the air carries 0 N")
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, out / "ground_forces.png")


def joint_angles(run: RunData, out: Path, n_steps: int = 3) -> Optional[Path]:
    """The simulator's true joint angles (used when the HZD status is not recorded)."""
    js = run.get(T_SIM_JOINTS)
    if js is None or len(run.joint_names) < 7:
        return None
    window = step_window(run, n_steps, float(js["t_s"][-1]))
    sel = _in(js["t_s"], window)
    fig, ax = plt.subplots(figsize=(10, 4))
    for j in range(2, 7):
        ax.plot(js["t_s"][sel], js["position"][sel, j], lw=1.0, label=run.joint_names[j])
    _mark_impacts(ax, run, window)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("angle [rad]")
    ax.set_title("True joint angles (simulator)")
    ax.legend(loc="upper right", fontsize=8, ncol=5)
    ax.grid(alpha=0.3)
    return _save(fig, out / "joint_angles.png")


__all__ = ["joint_tracking", "torques", "limit_cycle", "poincare", "ground_forces", "joint_angles",
           "sigma_before_impacts", "poincare_points", "step_window"]
