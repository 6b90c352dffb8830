"""Figures of a gait's hybrid zero dynamics (seed Figs. 12c-d, 14) as PNG files (matplotlib Agg).

    phase_portrait.png    theta vs theta_dot on the orbit, the impact jump, and steps from
                          perturbed starts converging to it (seed Fig. 12c)
    poincare_map.png      sigma-_{k+1} against sigma-_k with the fixed point (seed Fig. 12d)
    energy.png            V_zero(theta), the zero-dynamics kinetic term and their constant sum (seed Fig. 14)
    virtual_constraints.png  hd(theta) for the four joints with the Bézier coefficients
    torques.png           u*(theta) for the four joints with the torque limit
    contact.png           F_N, F_T/F_N of the stance foot and the swing-foot height
    stick_figure.png      the robot at a few instants of the step
"""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after choosing the backend)
import numpy as np  # noqa: E402

from rabbit_description.model import RabbitModel  # noqa: E402
from rabbit_control.hzd.analysis import GaitAnalysis, geometry_of  # noqa: E402
from rabbit_control.hzd.outputs import OUTPUT_NAMES  # noqa: E402
from rabbit_control.hzd.surface import surface_points  # noqa: E402

LABELS = {"stance_hip": "stance hip", "stance_knee": "stance knee", "swing_hip": "swing hip", "swing_knee": "swing knee"}


def _title(a: GaitAnalysis, what: str) -> str:
    return (f"{a.gait.name}: {what}\n{a.speed_mps:.2f} m/s, step {a.step_length_m:.3f} m, "
            f"period {a.step_period_s:.3f} s, $\\delta^2_{{zero}}$ = {a.delta_zero_sq:.3f}")


def _zero_dynamics_step(a: GaitAnalysis, sigma_plus: float) -> tuple[np.ndarray, np.ndarray] | None:
    """(theta, theta_dot) over one step of the HZD from sigma+ (energy of seed eq. 15), or None if it falls back."""
    sigma_sq = sigma_plus**2 - 2.0 * a.v_zero
    if np.any(sigma_sq <= 0):
        return None
    return a.theta, np.sqrt(sigma_sq) / a.dynamics.inertia


def plot_phase_portrait(a: GaitAnalysis, path: Path, *, steps: int = 4) -> None:
    fig, ax = plt.subplots(figsize=(7, 5))
    imp_rate = a.impact.theta_dot_plus_rate
    for factor, style in ((1.35, "tab:orange"), (0.85, "tab:green")):
        sigma = factor * a.sigma_minus
        for k in range(steps):
            step = _zero_dynamics_step(a, a.delta_zero * sigma)
            if step is None:
                break
            th, th_dot = step
            ax.plot(th, th_dot, color=style, lw=1.0, alpha=0.8,
                    label=f"from $\\sigma^-_0$ = {factor:.2f} $\\sigma^*$" if k == 0 else None)
            ax.plot([th[-1], th[0]], [th_dot[-1], th_dot[-1] * imp_rate], ":", color=style, lw=0.7, alpha=0.6)
            sigma = a.poincare_map(sigma)
    ax.plot(a.theta, a.theta_dot, "k", lw=2.2, label="periodic orbit")
    ax.plot([a.theta[-1], a.theta[0]], [a.theta_dot[-1], a.theta_dot[0]], "k:", lw=1.5, label="impact")
    ax.set_xlabel(r"virtual-leg angle $\theta$ [rad]")
    ax.set_ylabel(r"$\dot\theta$ [rad/s]")
    ax.set_title(_title(a, "hybrid zero dynamics, phase portrait"))
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_poincare_map(a: GaitAnalysis, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(6, 5.5))
    s_min = math.sqrt(2.0 * max(a.v_zero_max, 0.0)) / abs(a.delta_zero)   # below: the step falls back
    s = np.linspace(s_min * 1.0001, 2.0 * a.sigma_minus, 300)
    rho = np.array([a.poincare_map(x) for x in s])
    ax.plot(s, rho, "b", lw=2, label=r"$\rho_{zero}(\sigma^-_k)$")
    ax.plot(s, s, "k--", lw=1, label="identity")
    ax.plot([a.sigma_minus], [a.sigma_minus], "ro", label=f"fixed point $\\sigma^*$ = {a.sigma_minus:.2f}")
    ax.axvline(s_min, color="gray", ls=":", label="smallest $\\sigma^-$ that completes a step")
    x = 1.6 * a.sigma_minus   # cobweb from a perturbed start
    for _ in range(6):
        y = a.poincare_map(x)
        ax.plot([x, x, y], [x, y, y], color="tab:orange", lw=0.8)
        x = y
    ax.set_xlabel(r"$\sigma^-_k$, angular momentum before impact $k$ [kg m$^2$/s]")
    ax.set_ylabel(r"$\sigma^-_{k+1}$ [kg m$^2$/s]")
    ax.set_title(_title(a, "restricted Poincaré map"))
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_energy(a: GaitAnalysis, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(7, 5))
    kinetic = 0.5 * a.sigma**2
    ax.plot(a.theta, a.v_zero, "b", lw=2, label=r"$V_{zero}(\theta)$")
    ax.plot(a.theta, kinetic, "g", lw=1.5, label=r"$K_{zero} = \sigma^2/2$")
    ax.plot(a.theta, kinetic + a.v_zero, "k--", lw=1.5, label=r"$K_{zero} + V_{zero}$ (constant)")
    ax.axhline(a.v_zero_max, color="b", ls=":", lw=1, label=f"$V^{{max}}_{{zero}}$ = {a.v_zero_max:.1f}")
    ax.plot([a.theta[-1]], [a.v_zero_minus], "bs", label=f"$V_{{zero}}(\\theta^-)$ = {a.v_zero_minus:.1f}")
    ax.set_xlabel(r"$\theta$ [rad]")
    ax.set_ylabel(r"zero-dynamics energy [kg$^2$ m$^4$/s$^2$]")
    ax.set_title(_title(a, "energy of the zero dynamics over the orbit"))
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _four_panels(a: GaitAnalysis, values: np.ndarray, ylabel: str, what: str, path: Path,
                 coefficients: np.ndarray | None = None, limit: float | None = None) -> None:
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.5), sharex=True)
    M = a.gait.degree
    for i, (ax, name) in enumerate(zip(axes.ravel(), OUTPUT_NAMES)):
        ax.plot(a.theta, values[i], "b", lw=2)
        if coefficients is not None:
            th_k = a.gait.theta_plus + (a.gait.theta_minus - a.gait.theta_plus) * np.arange(M + 1) / M
            ax.plot(th_k, coefficients[i], "o:", color="gray", ms=4, lw=0.8, label="Bézier coefficients")
            ax.legend(fontsize=7, loc="best")
        if limit is not None:
            for sgn in (1, -1):
                ax.axhline(sgn * limit, color="r", ls="--", lw=1)
        ax.set_title(LABELS[name])
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel(r"$\theta$ [rad]")
    fig.suptitle(_title(a, what), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_virtual_constraints(a: GaitAnalysis, path: Path) -> None:
    _four_panels(a, a.hd, "angle [rad]", r"virtual constraints $h_d(\theta)$", path, coefficients=a.gait.alpha)


def plot_torques(a: GaitAnalysis, path: Path, *, limit_nm: float | None = None) -> None:
    _four_panels(a, a.u_star.T, "torque [N m]", r"constraint torques $u^*(\theta)$ on the orbit (frictionless model)",
                 path, limit=limit_nm)


def plot_contact(a: GaitAnalysis, path: Path, *, mu: float | None = None) -> None:
    fig, axes = plt.subplots(3, 1, figsize=(7, 7.5), sharex=True)
    axes[0].plot(a.theta, a.ground_force[:, 1], "b", lw=2, label="$F_N$")
    axes[0].plot(a.theta, a.ground_force[:, 0], "g", lw=1.5, label="$F_T$")
    axes[0].set_ylabel("stance-foot force [N]")
    axes[0].legend(fontsize=8)
    axes[1].plot(a.theta, a.friction_ratio, "b", lw=2)
    if mu is not None:
        for sgn in (1, -1):
            axes[1].axhline(sgn * mu, color="r", ls="--", lw=1, label=r"$\pm\mu$" if sgn > 0 else None)
        axes[1].legend(fontsize=8)
    axes[1].set_ylabel("$F_T/F_N$ [-]")
    axes[2].plot(a.theta, 100 * a.swing_foot_height_m, "b", lw=2)
    axes[2].set_ylabel("swing-foot height [cm]")
    axes[2].set_xlabel(r"$\theta$ [rad]")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(_title(a, "contact conditions along the step"), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_stick_figure(a: GaitAnalysis, rabbit: RabbitModel, path: Path, *, frames: int = 5) -> None:
    data = rabbit.create_data()
    knee_frames = [rabbit.model.getFrameId(f"{leg}_knee") for leg in ("left", "right")]
    g = a.gait
    s = np.linspace(0.0, 1.0, frames)
    pts = surface_points(geometry_of(rabbit), g.alpha, g.theta_plus, g.theta_minus,
                         g.theta_plus + (g.theta_minus - g.theta_plus) * s)
    fig, ax = plt.subplots(figsize=(8, 6))
    colors = plt.cm.viridis(np.linspace(0, 0.9, frames))
    for q, sj, c in zip(pts.q, s, colors):
        rabbit.forward(data, q)
        hip = rabbit.hip_position(q)
        tip = rabbit.torso_tip_position(data, q)
        ax.plot([hip[0], tip[0]], [hip[1], tip[1]], color=c, lw=3, label=f"s = {sj:.2f}")
        for leg, ls in ((0, "-"), (1, "--")):
            knee = data.oMf[knee_frames[leg]].translation[[0, 2]]   # the knee joint's frame
            foot = rabbit.foot_position(data, q, leg)
            ax.plot([hip[0], knee[0], foot[0]], [hip[1], knee[1], foot[1]], ls, color=c, lw=2)
    ax.plot(a.dynamics.swing_foot[:, 0], a.dynamics.swing_foot[:, 1], ":", color="gray", lw=1, label="swing-foot path")
    ax.axhline(0.0, color="k", lw=1)
    ax.set_aspect("equal")
    ax.set_xlim(-0.6, 0.8)
    ax.set_xlabel("x [m] (stance foot at 0)")
    ax.set_ylabel("z [m]")
    ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=8)
    ax.set_title(_title(a, "the step (solid: stance leg, dashed: swing leg)"), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_all(a: GaitAnalysis, rabbit: RabbitModel, out_dir: Path, *, limit_nm: float | None = None,
             mu: float | None = None) -> list[Path]:
    """Write every figure into ``out_dir``; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {name: out / f"{name}.png" for name in ("phase_portrait", "poincare_map", "energy", "virtual_constraints",
                                                     "torques", "contact", "stick_figure")}
    plot_phase_portrait(a, paths["phase_portrait"])
    plot_poincare_map(a, paths["poincare_map"])
    plot_energy(a, paths["energy"])
    plot_virtual_constraints(a, paths["virtual_constraints"])
    plot_torques(a, paths["torques"], limit_nm=limit_nm)
    plot_contact(a, paths["contact"], mu=mu)
    plot_stick_figure(a, rabbit, paths["stick_figure"])
    return list(paths.values())
