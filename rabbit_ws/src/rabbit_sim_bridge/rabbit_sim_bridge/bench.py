"""Plant benchmark: wall time of one 1.5 ms control period, and the real-time factor.

    python -m rabbit_sim_bridge.bench [--periods N] [--json PATH]

Scenarios (each timed period is a plain ``step``; the PD holding the posture, the resets
and the bookkeeping are outside the timed region):

* ``single support, rigid``: pinned on the left foot, swing leg folded, joints held by a
  PD; re-started every 0.3 s so every timed period is single support without events;
  with gear friction (the default) and without.
* ``double support, compliant``: standing on the Hunt-Crossley ground.
* ``simulator cycle, single support``: what the bridge node pays per cycle --
  read_sensors + apply_command + step + truth.

CPU time of the thread is the figure for "one core"; wall time is printed beside it
and depends on the machine's load (the load average is printed). The project's goal is
single support under 60 us a period (25x real time) on one core (issue 11; it was
75 us). On the shared VM the figures move 2x from minute to minute: compare versions in
the same minute, alternating. This is a measurement tool: it never fails on timing.
"""
from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from rabbit_description.parameters import load_parameters
from rabbit_sim_bridge.plant.config import PlantConfig
from rabbit_sim_bridge.plant.hybrid import HybridPlant
from rabbit_sim_bridge.plant.states import pinned_state, standing_state
from rabbit_sim_bridge.simulator import InitialState, SimConfig, Simulator

PERIOD_S = 0.0015
SEGMENT = 200                                       # periods between restarts (0.3 s)
KP = np.array([2000.0, 1500.0, 2000.0, 1500.0])     # IJRR joint PD gains [N m/rad]
KD = np.array([10.0, 10.0, 10.0, 10.0])             # [N m s/rad]
SWING_ANGLES = [0.05, 0.1, 0.15, -0.4, 1.3]         # base_pitch and joints: stance left, right leg folded


@dataclass(frozen=True)
class Figure:
    """Per-period times [us]: CPU time of this thread (what one core spends; immune to other
    processes taking the core) and wall time (what a lockstep loop sees on a loaded machine)."""

    name: str
    periods: int
    cpu_p50_us: float
    cpu_p99_us: float
    cpu_mean_us: float
    wall_p50_us: float
    wall_p99_us: float
    wall_mean_us: float

    @property
    def real_time_factor(self) -> float:
        """Simulated time per CPU time on one core."""
        return PERIOD_S * 1e6 / self.cpu_mean_us

    def line(self) -> str:
        return (f"{self.name:40s} cpu p50 {self.cpu_p50_us:7.1f}  p99 {self.cpu_p99_us:7.1f}  "
                f"| wall p50 {self.wall_p50_us:7.1f}  p99 {self.wall_p99_us:8.1f} us  "
                f"| {self.real_time_factor:5.1f}x real time  ({self.periods} periods)")


def _figure(name: str, samples: list[tuple[int, int]]) -> Figure:
    cpu = np.array([c for c, _ in samples], dtype=float) / 1e3
    wall = np.array([w for _, w in samples], dtype=float) / 1e3
    return Figure(name, len(cpu), float(np.percentile(cpu, 50)), float(np.percentile(cpu, 99)), float(cpu.mean()),
                  float(np.percentile(wall, 50)), float(np.percentile(wall, 99)), float(wall.mean()))


class _Timer:
    """CPU (thread) and wall time of one timed region [ns]."""

    def __enter__(self) -> "_Timer":
        self._c0, self._w0 = time.thread_time_ns(), time.perf_counter_ns()
        return self

    def __exit__(self, *exc: object) -> None:
        self.sample = (time.thread_time_ns() - self._c0, time.perf_counter_ns() - self._w0)


def _time_plant(plant: HybridPlant, restart: Callable[[], None], periods: int, *,
                single_support_only: bool) -> list[tuple[int, int]]:
    samples: list[tuple[int, int]] = []
    restart()
    q_ref = plant.q[3:]
    k = 0
    while len(samples) < periods:
        if k == SEGMENT or plant.fallen:
            restart()
            k = 0
        u = KP * (q_ref - plant.q[3:]) - KD * plant.v[3:]
        t_end = plant.t_s + PERIOD_S
        with _Timer() as timer:
            events = plant.step(u, t_end)
        k += 1
        if not events and (not single_support_only or len(plant.mode.grounded) == 1):
            samples.append(timer.sample)
    return samples


def bench_single_support(periods: int, *, joint_friction: bool) -> Figure:
    plant = HybridPlant(load_parameters(), PlantConfig(joint_friction=joint_friction))
    q, v, contact = pinned_state(plant.rabbit, 0, SWING_ANGLES, [0.0] * 5)

    def restart() -> None:
        plant.reset(q, v, contact)

    name = f"single support, rigid, friction {'on' if joint_friction else 'off'}"
    return _figure(name, _time_plant(plant, restart, periods, single_support_only=True))


def bench_compliant(periods: int) -> Figure:
    plant = HybridPlant(load_parameters(), PlantConfig(ground="compliant"))
    q, v, contact = standing_state(plant.rabbit, stance_width_m=0.35, knee_rad=0.0)

    def restart() -> None:
        plant.reset(q, v, contact)

    return _figure(f"double support, compliant ({plant.config.compliant_substeps} substeps)",
                   _time_plant(plant, restart, periods, single_support_only=False))


def bench_simulator_cycle(periods: int) -> Figure:
    sim = Simulator(SimConfig())
    start: InitialState = sim.pinned_state(0, SWING_ANGLES, [0.0] * 5)
    samples: list[tuple[int, int]] = []
    sim.reset(start)
    q_ref = np.array(start.q[3:])
    while len(samples) < periods:
        if sim.cycle == SEGMENT or sim.truth().fallen:
            sim.reset(start)
        with _Timer() as timer:
            reading = sim.read_sensors()
            truth = sim.truth()
            u = KP * (q_ref - np.array(truth.q[3:])) - KD * np.array(truth.v[3:])
            sim.apply_command(reading.cycle, u.tolist())
            report = sim.step()
        if not report.events:
            samples.append(timer.sample)
    return _figure("simulator cycle, single support (node)", samples)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rabbit_sim_bridge.bench", description=__doc__.split("\n")[0])
    parser.add_argument("--periods", type=int, default=3000, help="timed periods per scenario (default 3000)")
    parser.add_argument("--json", help="also write the figures to this JSON file")
    args = parser.parse_args(argv)
    print(f"rabbit_sim_bridge plant benchmark: period {PERIOD_S * 1e3:.1f} ms, load average "
          f"{os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    figures = [bench_single_support(args.periods, joint_friction=True),
               bench_single_support(args.periods, joint_friction=False),
               bench_compliant(max(1, args.periods // 5)),
               bench_simulator_cycle(args.periods)]
    for f in figures:
        print(f.line())
    print("goal: single support under 60 us of one core a period (>= 25x real time)")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump([dict(vars(f), real_time_factor=f.real_time_factor) for f in figures], fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
