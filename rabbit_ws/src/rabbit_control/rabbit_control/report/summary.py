"""The run's figures of merit: steps, speed, step length, peak torques, energy, deadlines.

Energy: the actuators' mechanical work is W = sum_k sum_j |tau_j,k * qdot_j,k| dt [J]
(absolute work: braking is paid for too), with tau the torque applied by the plant
(/rabbit/sim/plant applied_effort; the commanded effort if not recorded) and qdot the
true joint rates (/rabbit/sim/joint_states). Per metre: W / d [J/m]; specific cost of
transport: W / (m g d) [1], with d the distance the hip travelled forward.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Optional

import numpy as np

from rabbit_control.report.data import (T_COMMAND, T_HZD, T_PHASE, T_PLANT, T_SIM_JOINTS, T_STATE,
                                        RunData, impact_times_s)
from rabbit_control.graph.monitor import is_step
from rabbit_control.report import truth
from rabbit_control.report.figures import JOINT_LABELS, poincare_points

# Bridge counters that mean something only in real time (lockstep: the bridge waits for every command).
REALTIME_ONLY = ("latency_p50_ms", "latency_p99_ms", "latency_max_ms", "commands_late", "commands_missing")

ACTUATED_Q = slice(3, 7)  # left_hip, left_knee, right_hip, right_knee in the URDF order


def _hip_track(run: RunData) -> Optional[tuple[np.ndarray, np.ndarray]]:
    """(t [s], hip x [m]) from the simulator's truth, else from the estimate."""
    js = run.get(T_SIM_JOINTS)
    if js is not None and js["position"].ndim == 2 and js["position"].shape[1] >= 1:
        return js["t_s"], js["position"][:, 0]
    st = run.get(T_STATE)
    if st is not None:
        return st["t_s"], st["q"][:, 0]
    return None


def _gait_figures(run: RunData, model: Any = None, settle_steps: int = truth.DEFAULT_SETTLE_STEPS) -> dict[str, Any]:
    """Steps, speed, step length, cycles (graph.monitor's definitions, via report.truth), distance and period."""
    out: dict[str, Any] = {}
    if model is not None and run.get(T_PHASE) is not None:
        out.update(truth.walk_summary(run, model, settle_steps))
    else:  # no model: count the steps the same way, without their figures
        out["steps"] = len([r for r in truth.phase_rows(run) if is_step(r[1], r[2], r[3])]) \
            if run.get(T_PHASE) is not None else None
    track = _hip_track(run)
    impacts = impact_times_s(run)
    if track is None:
        return out
    t, x = track
    out["duration_s"] = float(t[-1] - t[0])
    out["distance_m"] = float(x[-1] - x[0])
    if len(impacts) >= 2:
        out["step_period_s"] = float(np.diff(impacts).mean())
    return out


def _aligned_rates(run: RunData, t_tau: np.ndarray) -> Optional[np.ndarray]:
    js = run.get(T_SIM_JOINTS)
    if js is None or js["velocity"].ndim != 2 or js["velocity"].shape[1] != 7:
        return None
    i = np.searchsorted(js["t_s"], t_tau).clip(0, len(js["t_s"]) - 1)
    return js["velocity"][i, ACTUATED_Q]


def _energy(run: RunData, distance_m: Optional[float], mass_kg: Optional[float],
            g_mps2: Optional[float]) -> dict[str, Any]:
    plant, cmd = run.get(T_PLANT), run.get(T_COMMAND)
    src, series, key = (("applied (plant)", plant, "applied_effort") if plant is not None
                        else ("commanded", cmd, "effort") if cmd is not None else (None, None, None))
    if series is None:
        return {}
    tau, t = series[key], series["t_s"]
    qdot = _aligned_rates(run, t)
    if qdot is None or len(t) < 2:
        return {"torque_source": src}
    dt = float(np.median(np.diff(t)))
    work = float(np.sum(np.abs(tau * qdot)) * dt)
    out: dict[str, Any] = {"torque_source": src, "actuator_work_J": work, "sample_period_s": dt}
    if distance_m and distance_m > 0:
        out["energy_per_metre_J_per_m"] = work / distance_m
        if mass_kg and g_mps2:
            out["specific_cost_of_transport"] = work / (mass_kg * g_mps2 * distance_m)
    return out


def _torque_figures(run: RunData) -> dict[str, Any]:
    out: dict[str, Any] = {}
    cmd = run.get(T_COMMAND)
    if cmd is not None:
        out["peak_commanded_torque_Nm"] = {n: float(np.abs(cmd["effort"][:, j]).max())
                                           for j, n in enumerate(JOINT_LABELS)}
    plant = run.get(T_PLANT)
    if plant is not None:
        out["peak_applied_torque_Nm"] = {n: float(np.abs(plant["applied_effort"][:, j]).max())
                                         for j, n in enumerate(JOINT_LABELS)}
        out["peak_normal_force_N"] = float(plant["normal_force"].max())
    hzd = run.get(T_HZD)
    if hzd is not None:
        out["output_error_rms_rad"] = float(np.sqrt(np.mean(hzd["y"] ** 2)))
        out["saturated_fraction"] = float(np.mean(hzd["saturated"]))
    return out


def summarise(run: RunData, *, mass_kg: Optional[float] = None, g_mps2: Optional[float] = None,
              model: Any = None, settle_steps: int = truth.DEFAULT_SETTLE_STEPS) -> dict[str, Any]:
    """Every figure of merit the recording allows (a key is absent when its topic is)."""
    s: dict[str, Any] = {"recording": run.source, "gait": run.gait or None}
    s.update(_gait_figures(run, model, settle_steps))
    s.update(_torque_figures(run))
    s["energy"] = _energy(run, s.get("distance_m"), mass_kg, g_mps2)
    sig, source = poincare_points(run, model)
    if len(sig):
        s["sigma_minus_kgm2_per_s"] = {"first": float(sig[0]), "last": float(sig[-1]), "count": int(len(sig)),
                                       "source": source}
    if run.status is not None:
        lockstep = run.status.get("mode") == "lockstep"
        s["bridge_status"] = {k: v for k, v in run.status.items() if not (lockstep and k in REALTIME_ONLY)}
    if mass_kg:
        s["robot_mass_kg"] = mass_kg
    if run.damage:
        s["damage"] = list(run.damage)
    if run.skipped:
        s["skipped_topics"] = dict(run.skipped)
    return s


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, dict):
        return ", ".join(f"{k} {_fmt(x)}" for k, x in v.items())
    return str(v)


def write_summary(summary: dict[str, Any], out: Path) -> tuple[Path, Path]:
    """summary.json (every value) and summary.txt (one line per figure of merit)."""
    jpath, tpath = out / "summary.json", out / "summary.txt"
    jpath.write_text(json.dumps(summary, indent=2, sort_keys=False) + "\n", encoding="utf-8")
    lines = []
    for k, v in summary.items():
        if v is None:
            continue
        if k == "gait_segments":
            for seg in v:
                design = seg.get("design_speed_mps")
                lines.append(f"gait segment {seg['gait']} from step {seg['first_step']} ({seg['steps']} steps): "
                             f"measured {seg['mean_speed_mps']:.4g} m/s, design "
                             + (f"{design:.4g} m/s" if design is not None else "unknown"))
            continue
        lines.append(f"{k.replace('_', ' ')}: {_fmt(v)}")
    tpath.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return jpath, tpath


__all__ = ["summarise", "write_summary"]
