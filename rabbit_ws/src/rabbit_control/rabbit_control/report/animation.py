"""Stick figures of the walk: a strip of poses (PNG) and an animated GIF.

Poses come from the simulator's true configuration q (/rabbit/sim/joint_states, URDF
joint order) through the RABBIT model of rabbit_description (link lengths from the
parameter file), so the figure is drawn with the same kinematics as the plant.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402

from rabbit_control.report.data import T_SIM_JOINTS, RunData  # noqa: E402

LEG_COLOURS = ("C0", "C3")  # left, right


class StickKinematics:
    """Points of the stick figure (x, z) [m] for a configuration q, from the RABBIT model."""

    def __init__(self, params: Optional[object] = None) -> None:
        from rabbit_description.model import RabbitModel

        self.model = RabbitModel(params)  # type: ignore[arg-type]
        self.data = self.model.create_data()
        self._knee = tuple(self.model.model.getJointId(f"{leg}_knee") for leg in ("left", "right"))

    def points(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """torso tip, hip, (knee, foot) per leg; each (x, z) [m]."""
        feet = self.model.foot_positions(self.data, q)  # runs forward kinematics
        knees = [self.data.oMi[j].translation[[0, 2]].copy() for j in self._knee]
        return {"torso": self.model.torso_tip_position(self.data, q), "hip": self.model.hip_position(q),
                "knee0": knees[0], "foot0": feet[0], "knee1": knees[1], "foot1": feet[1]}


def _draw(ax: plt.Axes, p: dict[str, np.ndarray], alpha: float = 1.0) -> list:
    artists = []
    seg = np.array([p["hip"], p["torso"]])
    artists += ax.plot(seg[:, 0], seg[:, 1], "k-", lw=3, alpha=alpha, solid_capstyle="round")
    for leg in (0, 1):
        seg = np.array([p["hip"], p[f"knee{leg}"], p[f"foot{leg}"]])
        artists += ax.plot(seg[:, 0], seg[:, 1], "-o", color=LEG_COLOURS[leg], lw=2, ms=3, alpha=alpha)
    return artists


def _poses(run: RunData) -> Optional[tuple[np.ndarray, np.ndarray]]:
    js = run.get(T_SIM_JOINTS)
    if js is None or js["position"].ndim != 2 or js["position"].shape[1] != 7:
        return None
    return js["t_s"], js["position"]


def stick_strip(run: RunData, out: Path, kin: StickKinematics, *, duration_s: float = 1.0,
                n_poses: int = 10) -> Optional[Path]:
    """A row of ``n_poses`` poses, evenly spaced over the last ``duration_s`` of the walk; each
    panel is centred on the hip, with the distance walked so far in its title."""
    poses = _poses(run)
    if poses is None:
        return None
    t, q = poses
    targets = np.linspace(max(t[0], t[-1] - duration_s), t[-1], n_poses)
    pick = np.searchsorted(t, targets).clip(0, len(t) - 1)
    fig, axes = plt.subplots(1, len(pick), figsize=(1.45 * len(pick), 3.2), sharey=True)
    for ax, i in zip(np.atleast_1d(axes), pick):
        p = kin.points(q[i])
        hip_x = float(p["hip"][0])
        _draw(ax, p)
        ax.axhline(0.0, color="0.3", lw=1)
        ax.set_xlim(hip_x - 0.55, hip_x + 0.55)
        ax.set_ylim(-0.05, 1.5)
        ax.set_aspect("equal")
        lo = np.ceil((hip_x - 0.5) / 0.5) * 0.5
        ax.set_xticks(np.arange(lo, hip_x + 0.55, 0.5))
        ax.tick_params(axis="x", labelsize=7)
        ax.set_xlabel("x [m]", fontsize=8)
        ax.set_title(f"t={t[i]:.2f} s\nhip x={hip_x:.2f} m", fontsize=8)
    np.atleast_1d(axes)[0].set_ylabel("z [m]")
    fig.suptitle(f"Poses every {1000 * duration_s / max(n_poses - 1, 1):.0f} ms over the last "
                 f"{duration_s:g} s (left leg blue, right leg red; panels centred on the hip)", fontsize=10)
    fig.tight_layout()
    path = out / "stick_strip.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def walk_gif(run: RunData, out: Path, kin: StickKinematics, *, fps: int = 20,
             max_frames: int = 120, dpi: int = 60) -> Optional[Path]:
    """An animated GIF of the last ``max_frames / fps`` seconds of the walk, in real time."""
    poses = _poses(run)
    if poses is None:
        return None
    t, q = poses
    times = np.arange(max(t[0], t[-1] - max_frames / fps), t[-1], 1.0 / fps)
    idx = np.searchsorted(t, times).clip(0, len(t) - 1)
    pts = [kin.points(q[i]) for i in idx]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.set_ylim(-0.05, 1.55)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ground, = ax.plot([], [], color="0.3", lw=1)
    torso, = ax.plot([], [], "k-", lw=3, solid_capstyle="round")
    legs = [ax.plot([], [], "-o", color=LEG_COLOURS[leg], lw=2, ms=3)[0] for leg in (0, 1)]
    title = ax.set_title("")

    def frame(k: int) -> list:
        p = pts[k]
        hip_x = float(p["hip"][0])
        ax.set_xlim(hip_x - 1.0, hip_x + 1.0)
        ground.set_data([hip_x - 1.0, hip_x + 1.0], [0.0, 0.0])
        torso.set_data([p["hip"][0], p["torso"][0]], [p["hip"][1], p["torso"][1]])
        for leg, line in enumerate(legs):
            chain = np.array([p["hip"], p[f"knee{leg}"], p[f"foot{leg}"]])
            line.set_data(chain[:, 0], chain[:, 1])
        title.set_text(f"RABBIT walking, t = {t[idx[k]]:.2f} s")
        return [ground, torso, *legs, title]

    anim = FuncAnimation(fig, frame, frames=len(pts), blit=False)
    path = out / "walk.gif"
    anim.save(path, writer=PillowWriter(fps=fps), dpi=dpi)
    plt.close(fig)
    return path


__all__ = ["StickKinematics", "stick_strip", "walk_gif"]
