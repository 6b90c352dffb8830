"""Per-cycle cost of the control cores (driver, estimator, commutation, controller laws).

    python -m rabbit_control.control.bench [--cycles 4000] [--gait walk_0p75] [--json out.json]

Feeds every core a synthetic walk: states on the gait's constraint surface (theta swept
from theta_plus to theta_minus in 0.5 s, legs alternating) with small output errors,
turned into ideal encoder counts for the driver. Each core's step is timed alone
(time.perf_counter_ns) and p50/p99 are printed in microseconds. The goal is a p99 under
50 us per core per cycle (1.5 ms cycle, four cores plus messaging; issue 11). Timing only:
nothing here checks correctness (the unit tests do); on a shared machine the figures are
noisy -- compare two versions in the same minute, alternating.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from types import SimpleNamespace
from typing import Callable, Optional

import numpy as np

from rabbit_control.commutation import LegCommutation, Phase
from rabbit_control.control.demo_gait import hand_built_gait
from rabbit_control.control.hzd_controller import ControllerConfig, HzdController
from rabbit_control.hzd.fast import GaitEvaluator, constraint_surface_state
from rabbit_control.driver import EncoderDriver
from rabbit_control.estimation import Estimator
from rabbit_control.hzd.gait import Gait, load_gait, library_gait_path
from rabbit_description.model import RabbitModel


def _ideal_counts(p, q: np.ndarray, contact: tuple) -> dict:
    res_j = 2 * math.pi / p.joint_encoder_counts_per_rev
    res_b = 2 * math.pi / p.boom_encoder_counts_per_rev
    return dict(joint_counts=np.round(q[3:] / res_j).astype(np.int32),
                motor_counts=np.round(q[3:] / (2 * math.pi / (p.motor_encoder_counts_per_rev * p.gear_ratio))).astype(np.int32),
                torso_counts=int(round(q[2] / (2 * math.pi / p.torso_encoder_counts_per_rev))),
                boom_surge_counts=int(round(q[0] / p.boom_radius_m / res_b)),
                boom_pitch_counts=int(round(math.asin((q[1] - p.boom_pivot_height_m) / p.boom_radius_m) / res_b)),
                contact=contact)


def _timed(samples: list, fn: Callable, *args, **kwargs):
    t0 = time.perf_counter_ns()
    out = fn(*args, **kwargs)
    samples.append(time.perf_counter_ns() - t0)
    return out


def run(cycles: int = 4000, gait: Optional[Gait] = None) -> dict:
    """{core: {"p50_us", "p99_us", "max_us"}} over ``cycles`` cycles of the synthetic walk."""
    rabbit = RabbitModel()
    p = rabbit.params
    gait = gait if gait is not None else hand_built_gait(p)
    dt, step_s = p.sample_period_s, 0.5
    driver, estimator = EncoderDriver(p), Estimator(rabbit)
    commutation = LegCommutation(p, gait)
    laws = {"controller pd": ControllerConfig(law="pd"), "controller pd+u*": ControllerConfig(law="pd", pd_feedforward=True),
            "controller iol": ControllerConfig(law="iol")}
    controllers = {name: HzdController(rabbit, gait, cfg) for name, cfg in laws.items()}
    stand = HzdController(rabbit, gait)
    times: dict = {k: [] for k in ["driver", "estimator", "commutation", *laws, "controller stand"]}
    span = gait.theta_minus - gait.theta_plus
    surface = GaitEvaluator(gait)
    rng = np.random.default_rng(0)
    commutation.step(0.0, 0, SimpleNamespace(q=np.zeros(7), v=np.zeros(7), valid=False), (True, True))
    commutation.request_walk()
    anchor_x = 0.0
    for k in range(1, cycles + 1):
        t = k * dt
        n_step, frac = divmod(t / step_s, 1.0)
        st = int(n_step) % 2
        if frac < dt / step_s:
            anchor_x += 0.3
        q, v = constraint_surface_state(estimator.geometry, surface, st, gait.theta_plus + frac * span, span / step_s,
                                        anchor_xz=(anchor_x, 0.0))
        q[3:] += 0.01 * np.sin(7.0 * t + np.arange(4)) + rng.normal(0.0, 1e-4, 4)
        contact = (True, True) if frac > 0.97 or frac < 0.05 else ((True, False) if st == 0 else (False, True))
        meas = _timed(times["driver"], driver.step, t, k, **_ideal_counts(p, q, contact))
        est = _timed(times["estimator"], estimator.step, t, k, meas.position,
                     np.nan_to_num(meas.velocity), st)
        ph = _timed(times["commutation"], commutation.step, t, k, est, meas.contact)
        walking = SimpleNamespace(phase=int(Phase.SINGLE_LEFT if st == 0 else Phase.SINGLE_RIGHT), step=int(n_step))
        for name, c in controllers.items():
            _timed(times[name], c.step, t, k, est, walking)
        _timed(times["controller stand"], stand.step, t, k, est, SimpleNamespace(phase=int(Phase.STANDING), step=0))
    del ph
    out = {}
    for name, ns in times.items():
        us = np.asarray(ns[50:], dtype=float) / 1e3         # skip warm-up
        out[name] = {"p50_us": float(np.percentile(us, 50)), "p99_us": float(np.percentile(us, 99)),
                     "max_us": float(us.max())}
    return out


def main(argv: Optional[list[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rabbit_control.control.bench", description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=4000, help="cycles to run (default 4000 = 6 s of walking)")
    ap.add_argument("--gait", default=None, help="gait name or file (default: the hand-built test gait)")
    ap.add_argument("--json", default=None, help="also write the figures to this JSON file")
    args = ap.parse_args(argv)
    gait = load_gait(library_gait_path(args.gait)) if args.gait else None
    res = run(args.cycles, gait)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"{'core':<20} {'p50 [us]':>9} {'p99 [us]':>9} {'max [us]':>9}   ({args.cycles} cycles, "
          f"load average {load:.2f} on {os.cpu_count()} cpus)")
    for name, r in res.items():
        print(f"{name:<20} {r['p50_us']:9.1f} {r['p99_us']:9.1f} {r['max_us']:9.1f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"cycles": args.cycles, "load_average": load, "cores": res}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
