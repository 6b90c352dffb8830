"""The shipped gait library (rabbit_control/gaits/): what each gait is designed to, and how.

Each gait is designed from the previous one (continuation in speed), starting with the
seed's gait (0.75 m/s, step length 0.39 m) from the hand-built guess, so the library is
reproducible: ``rabbit gait library -o DIR`` rebuilds it.

The library's limits are stricter than the CLI defaults where a tracking controller on
the full rigid-impact plant needs margin (normal force, friction, clearance, delta^2).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Optional

from rabbit_description.model import RabbitModel
from rabbit_control.errors import DesignError
from rabbit_control.hzd.design import DesignResult, DesignSpec, design_gait
from rabbit_control.hzd.gait import gait_library_dir, load_gait


@dataclass(frozen=True)
class LibraryEntry:
    name: str
    speed_mps: float
    step_length_m: Optional[float]
    start: Optional[str]          # library gait the design starts from (None: hand-built guess)


# Step lengths: the seed's 0.39 m at 0.75 m/s, growing 0.2 m per m/s (cadence rises with
# speed, as in human walking); left free, the optimiser stretches every step to the bound.
LIBRARY = (
    LibraryEntry("walk_0p75", 0.75, 0.39, None),   # the seed's designed gait
    LibraryEntry("walk_0p60", 0.60, 0.36, "walk_0p75"),
    LibraryEntry("walk_0p50", 0.50, 0.34, "walk_0p60"),
    LibraryEntry("walk_0p90", 0.90, 0.42, "walk_0p75"),
    LibraryEntry("walk_1p00", 1.00, 0.44, "walk_0p90"),
)

LIBRARY_LIMITS = dict(mu=0.6, friction_margin=0.1, max_torque_nm=100.0, min_normal_force_n=60.0,
                      clearance_m=0.04, knee_margin_rad=0.05, delta_sq_range=(0.05, 0.85), sigma_reserve=0.3)


def library_spec(entry: LibraryEntry) -> DesignSpec:
    return DesignSpec(speed_mps=entry.speed_mps, step_length_m=entry.step_length_m, name=entry.name, **LIBRARY_LIMITS)


def build_library(out_dir: Path | None = None, rabbit: Optional[RabbitModel] = None,
                  progress: Optional[Callable[[str], None]] = None, meter: Any = None) -> list[DesignResult]:
    """Design every library gait in order and write ``<name>.yaml`` into ``out_dir``.

    ``progress``: a line per gait written. ``meter``: a ``rabbit_control.progress.ProgressLine`` of
    ``len(LIBRARY)`` gaits, told the gait being designed and its iteration.

    Raises:
        DesignError: a gait's optimisation ends infeasible (nothing further is written).
    """
    out = Path(out_dir) if out_dir is not None else gait_library_dir()
    out.mkdir(parents=True, exist_ok=True)
    rabbit = rabbit if rabbit is not None else RabbitModel()
    results = {}
    for i, entry in enumerate(LIBRARY):
        start = results[entry.start].gait if entry.start else None
        on_iteration = None
        if meter is not None:
            meter.update(i, f"{entry.name}", force=True)

            def on_iteration(k, J, worst, evaluations, i=i, name=entry.name):
                meter.update(i, f"{name}: iteration {k}, J {J:.1f}, worst violation {worst:.1e}")
        res = design_gait(library_spec(entry), rabbit, start=start, on_iteration=on_iteration)
        if not res.feasible:
            raise DesignError(f"library gait {entry.name}: optimisation ended infeasible ({res.message}; "
                              f"worst violation {res.worst_violation:.3g})")
        path = out / f"{entry.name}.yaml"
        res.gait.save(path)
        load_gait(path, model=rabbit)  # what is written must pass the loader's re-analysis
        results[entry.name] = res
        if progress is not None:
            if meter is not None:
                meter.clear()
            f = res.gait.figures
            progress(f"{entry.name}: {f['speed_mps']:.3f} m/s, step {f['step_length_m']:.3f} m, "
                     f"delta^2 {f['delta_zero_sq']:.3f}, J {f['cost_J']:.1f}, {res.iterations} iterations, "
                     f"{res.elapsed_s:.1f} s -> {path}")
    if meter is not None:
        meter.update(len(LIBRARY), force=True)
        meter.close()
    return list(results.values())
