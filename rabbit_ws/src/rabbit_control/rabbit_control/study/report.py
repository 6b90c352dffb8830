"""``rabbit study report DIR -o FIGDIR``: the study's figures (matplotlib Agg) and summary.txt.

- survival.png: survival rate against the perturbation size (the study's ``size`` column, binned);
- speed_step.png: distributions of mean speed and mean step length of the runs that survived;
- pushes.png: largest push survived forward (+) and backward (-) against the push's phase s;
- saturation.png: torque-saturation counts (joint-periods at the limit) per run.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Dict, List

import numpy as np

from rabbit_control.study.engine import read_results


def _f(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return float("nan")


def summarise(rows: List[dict]) -> Dict[str, object]:
    """The figures of the report table: runs, survival, speed range, largest pushes survived."""
    surv = [r for r in rows if r["survived"] == "true"]
    speeds = [_f(r["mean_speed_mps"]) for r in surv]
    out: Dict[str, object] = {"runs": len(rows), "survived": len(surv),
                              "survival": len(surv) / len(rows) if rows else float("nan"),
                              "speed_min": min(speeds) if speeds else float("nan"),
                              "speed_max": max(speeds) if speeds else float("nan"),
                              "saturated_runs": sum(1 for r in rows if _f(r.get("efforts_saturated")) > 0)}
    fwd = [_f(r["p.push0_force_n"]) for r in surv if "p.push0_force_n" in r and _f(r["p.push0_force_n"]) > 0]
    bwd = [_f(r["p.push0_force_n"]) for r in surv if "p.push0_force_n" in r and _f(r["p.push0_force_n"]) < 0]
    out["largest_push_fwd_n"] = max(fwd) if fwd else None
    out["largest_push_bwd_n"] = min(bwd) if bwd else None
    return out


def make_report(study_dir: Path, fig_dir: Path) -> List[Path]:
    import os
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = read_results(Path(study_dir))
    fig_dir = Path(fig_dir)
    fig_dir.mkdir(parents=True, exist_ok=True)
    paths: List[Path] = []
    alive = np.array([r["survived"] == "true" for r in rows])
    size = np.array([_f(r["size"]) for r in rows])

    # survival against size
    fig, ax = plt.subplots(figsize=(6, 4))
    finite = np.isfinite(size)
    if finite.any():
        edges = np.unique(np.quantile(size[finite], np.linspace(0, 1, min(8, max(2, finite.sum() // 3)) + 1)))
        if len(edges) < 2:
            edges = np.array([size[finite].min() - 0.5, size[finite].max() + 0.5])
        idx = np.clip(np.searchsorted(edges, size, side="right") - 1, 0, len(edges) - 2)
        xs, ys, ns = [], [], []
        for b in range(len(edges) - 1):
            sel = finite & (idx == b)
            if sel.any():
                xs.append(float(np.mean(size[sel])))
                ys.append(float(np.mean(alive[sel])))
                ns.append(int(sel.sum()))
        ax.plot(xs, ys, "o-")
        for x, y, n in zip(xs, ys, ns):
            ax.annotate(str(n), (x, y), textcoords="offset points", xytext=(0, 6), fontsize=7, ha="center")
    ax.set_ylim(-0.05, 1.05)
    ax.set_xlabel("perturbation size")
    ax.set_ylabel("survival rate")
    ax.set_title("survival against perturbation size (n per bin)")
    paths.append(_save(fig, fig_dir / "survival.png"))

    # speed and step length of survivors
    fig, axs = plt.subplots(1, 2, figsize=(9, 3.5))
    sp = [_f(r["mean_speed_mps"]) for r, a in zip(rows, alive) if a]
    sl = [_f(r["mean_step_length_m"]) for r, a in zip(rows, alive) if a]
    axs[0].hist(sp, bins=15)
    axs[0].set_xlabel("mean speed [m/s]")
    axs[1].hist(sl, bins=15)
    axs[1].set_xlabel("mean step length [m]")
    for a in axs:
        a.set_ylabel("runs")
    paths.append(_save(fig, fig_dir / "speed_step.png"))

    # largest push survived against phase
    fig, ax = plt.subplots(figsize=(6, 4))
    if rows and "p.push0_s" in rows[0]:
        by_s: Dict[float, Dict[str, float]] = {}
        for r, a in zip(rows, alive):
            s, f = _f(r["p.push0_s"]), _f(r["p.push0_force_n"])
            d = by_s.setdefault(s, {"fwd": 0.0, "bwd": 0.0})
            if a and f > 0:
                d["fwd"] = max(d["fwd"], f)
            if a and f < 0:
                d["bwd"] = min(d["bwd"], f)
        ss = sorted(by_s)
        ax.plot(ss, [by_s[s]["fwd"] for s in ss], "o-", label="forward")
        ax.plot(ss, [by_s[s]["bwd"] for s in ss], "s-", label="backward")
        ax.axhline(0, color="k", lw=0.5)
        ax.legend()
    ax.set_xlabel("push phase s")
    ax.set_ylabel("largest push survived [N]")
    paths.append(_save(fig, fig_dir / "pushes.png"))

    # saturation
    fig, ax = plt.subplots(figsize=(6, 3.5))
    sat = [_f(r.get("efforts_saturated")) for r in rows]
    ax.hist([s for s in sat if math.isfinite(s)], bins=20)
    ax.set_xlabel("torque saturation count (joint-periods)")
    ax.set_ylabel("runs")
    paths.append(_save(fig, fig_dir / "saturation.png"))

    s = summarise(rows)
    text = "\n".join(f"{k:20s} {v}" for k, v in s.items()) + "\n"
    (fig_dir / "summary.txt").write_text(text)
    paths.append(fig_dir / "summary.txt")
    return paths


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    import matplotlib.pyplot as plt
    plt.close(fig)
    return path
