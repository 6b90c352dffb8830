"""A study file: what to vary, how, and how each run's values are drawn (rclpy-free, dask-free).

    name: masses_pm20            # default: the file's stem
    seed: 1301                   # study seed; run r draws from SeedSequence([seed, r])
    runs: 24                     # default N (--runs overrides); default = the grid's size
    gait: walk_0p75
    law: pd                      # pd | iol
    feedforward: false           # pd + u*
    steps: 16                    # steps to walk (a run survives when it walks them all)
    settle_steps: 4
    start: rest                  # rest (push start) | orbit
    controller: {friction_scale: 0.0}       # hzd_controller settings, the same for every run
    fixed: {joint_friction: true}           # sim_bridge settings, the same for every run
    parameters:                             # sim_bridge settings drawn per run
      plant_mass_scale_torso: {uniform: [0.8, 1.2]}
      fault_bias_rad[0]: {normal: [0.0, 0.01]}           # one element of a vector setting
      fault_switch: {choice: [none, left_open]}
      plant_torso_extra_mass_kg: {grid: [0, 5, 10]}      # grids: their cartesian product, run r -> point r % G
    pushes:                                 # pushes at a step and phase (sim_bridge `pushes`)
      - {step: 8, s: {grid: [0.1, 0.5, 0.9]}, force_n: {grid: [-150, -100, 100, 150]}, duration_s: 0.1}
    size: plant_torso_extra_mass_kg         # the perturbation size of the survival plot: a column,
                                            # or max_rel_dev (largest |scale - 1| of the *_scale* columns)

Every drawn value is a bridge parameter (``rabbit walk --set sim_bridge.NAME=VALUE``), so
a run can be re-run on the ROS graph with the same settings (``rabbit study rerun``).
"""
from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Mapping, Tuple

import numpy as np
import yaml

from rabbit_description.errors import ParameterError

DISTRIBUTIONS = ("uniform", "normal", "choice", "grid")
PUSH_KEYS = ("step", "s", "force_n", "duration_s")
_ELEMENT = re.compile(r"^([a-z_0-9]+)\[(\d+)\]$")
RUN_KEYS = ("name", "seed", "runs", "gait", "law", "feedforward", "steps", "settle_steps", "start", "controller",
            "fixed", "parameters", "pushes", "size", "max_time_s", "start_push_n", "start_push_s", "description")


@dataclass(frozen=True)
class Study:
    name: str
    seed: int = 0
    runs: int | None = None
    gait: str = "walk_0p75"
    law: str = "pd"
    feedforward: bool = False
    steps: int = 16
    settle_steps: int = 4
    start: str = "rest"
    start_push_n: float = 115.0
    start_push_s: float = 0.25
    max_time_s: float = 60.0
    controller: Mapping[str, Any] = field(default_factory=dict)
    fixed: Mapping[str, Any] = field(default_factory=dict)
    parameters: Mapping[str, Any] = field(default_factory=dict)
    pushes: Tuple[Mapping[str, Any], ...] = ()
    size: str | None = None
    description: str = ""

    # ---- the grid ------------------------------------------------------------------------
    def grid_axes(self) -> List[Tuple[str, list]]:
        """(column, values) of every grid, in file order: parameters, then pushes."""
        axes = [(name, list(d["grid"])) for name, d in self.parameters.items() if isinstance(d, Mapping)
                and "grid" in d]
        for i, p in enumerate(self.pushes):
            for k in PUSH_KEYS:
                d = p.get(k)
                if isinstance(d, Mapping) and "grid" in d:
                    axes.append((f"push{i}_{k}", list(d["grid"])))
        return axes

    @property
    def grid_size(self) -> int:
        return int(np.prod([len(v) for _, v in self.grid_axes()])) if self.grid_axes() else 1

    @property
    def default_runs(self) -> int:
        return int(self.runs) if self.runs is not None else self.grid_size

    def grid_point(self, run: int) -> Dict[str, Any]:
        axes = self.grid_axes()
        if not axes:
            return {}
        points = itertools.product(*[v for _, v in axes])
        idx = run % self.grid_size
        point = next(itertools.islice(points, idx, None))
        return {name: value for (name, _), value in zip(axes, point)}

    # ---- one run ------------------------------------------------------------------------
    def run_seed(self, run: int) -> int:
        """The run's seed, from the study seed and the run index."""
        return int(np.random.SeedSequence([int(self.seed), int(run)]).generate_state(1)[0] & 0x7FFFFFFF)

    def draw(self, run: int) -> Dict[str, Any]:
        """Every drawn column of run ``run``: parameter values (``name`` or ``name[i]``), pushes
        (``push{i}_{step,s,force_n,duration_s}``), and the seeds given to the bridge (``seed``: the
        switch bounce, ``fault_seed``: the sensor noise) unless fixed."""
        seed = self.run_seed(run)
        grid = self.grid_point(run)
        out: Dict[str, Any] = {}
        for name in self.parameters:
            out[name] = _draw(self.parameters[name], name, grid, seed)
        for i, p in enumerate(self.pushes):
            for k in PUSH_KEYS:
                col = f"push{i}_{k}"
                out[col] = _draw(p.get(k, 0.1 if k == "duration_s" else 0), col, grid, seed)
            out[f"push{i}_step"] = int(out[f"push{i}_step"])
        for k in ("seed", "fault_seed"):
            if k not in self.fixed and k not in self.parameters:
                out[k] = int(np.random.SeedSequence([seed, 7 if k == "seed" else 11]).generate_state(1)[0] & 0x7FFFFFFF)
        return out

    def bridge_values(self, drawn: Mapping[str, Any]) -> Dict[str, Any]:
        """The sim_bridge parameters of a run: fixed, then drawn (vector elements merged), pushes."""
        from rabbit_sim_bridge.config import SIM_BRIDGE
        values: Dict[str, Any] = dict(self.fixed)
        defaults = {fs.name: fs.default for fs in SIM_BRIDGE.fields()}
        for col, v in drawn.items():
            if col.startswith("push") and "_" in col and col.split("_")[0][4:].isdigit():
                continue
            m = _ELEMENT.match(col)
            if m:
                name, i = m.group(1), int(m.group(2))
                vec = list(values.get(name, defaults.get(name) or ()))
                vec[i] = float(v)
                values[name] = vec
            else:
                values[col] = v
        pushes = list(values.get("pushes", ()))
        for i in range(len(self.pushes)):
            pushes.append(f"{int(drawn[f'push{i}_step'])}:{float(drawn[f'push{i}_s']):g}:"
                          f"{float(drawn[f'push{i}_force_n']):g}:{float(drawn[f'push{i}_duration_s']):g}")
        if pushes:
            values["pushes"] = pushes
        return values

    def size_of(self, drawn: Mapping[str, Any]) -> float:
        """The run's perturbation size (the survival plot's x)."""
        if self.size is None or self.size == "max_rel_dev":
            devs = [abs(float(v) - 1.0) for k, v in drawn.items() if "_scale" in k and isinstance(v, (int, float))]
            return max(devs) if devs else 0.0
        if self.size == "max_abs":
            vals = [abs(float(v)) for k, v in drawn.items() if k not in ("seed", "fault_seed")
                    and isinstance(v, (int, float)) and not isinstance(v, bool)]
            return max(vals) if vals else 0.0
        v = drawn.get(self.size, self.fixed.get(self.size, 0.0))
        return abs(float(v)) if isinstance(v, (int, float)) else float("nan")

    def to_dict(self) -> dict:
        return {k: getattr(self, k) if not isinstance(getattr(self, k), tuple) else list(getattr(self, k))
                for k in RUN_KEYS}


def _draw(spec: Any, name: str, grid: Mapping[str, Any], seed: int) -> Any:
    if not isinstance(spec, Mapping):
        return spec
    (kind, arg), = spec.items()
    if kind == "grid":
        return grid[name]
    rng = np.random.default_rng(np.random.SeedSequence([seed, _name_key(name)]))
    if kind == "uniform":
        return float(rng.uniform(float(arg[0]), float(arg[1])))
    if kind == "normal":
        return float(rng.normal(float(arg[0]), float(arg[1])))
    if kind == "choice":
        return list(arg)[int(rng.integers(len(arg)))]
    raise ParameterError(f"study parameter {name!r}: unknown distribution {kind!r}")


def _name_key(name: str) -> int:
    import zlib
    return zlib.crc32(name.encode())


def load_study(path: str | Path) -> Study:
    """Read and check a study file (errors name the file and the key)."""
    p = Path(path)
    if not p.is_file():
        dirs = [Path(__file__).resolve().parent.parent / "studies"]
        try:
            from ament_index_python.packages import get_package_share_directory
            dirs.append(Path(get_package_share_directory("rabbit_control")) / "studies")
        except Exception:  # not installed
            pass
        for cand in [d / p.name for d in dirs] + [(d / p.name).with_suffix(".yaml") for d in dirs]:
            if cand.is_file():
                p = cand
                break
        else:
            raise ParameterError(f"{path}: study file not found (nor a shipped study of that name)")
    try:
        doc = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        raise ParameterError(f"{p}: not valid YAML: {exc}") from None
    return study_from_dict(doc, str(p), default_name=p.stem)


def study_from_dict(doc: Any, where: str = "<study>", default_name: str = "study") -> Study:
    if not isinstance(doc, Mapping):
        raise ParameterError(f"{where}: a study file is a YAML mapping")
    unknown = [k for k in doc if k not in RUN_KEYS]
    if unknown:
        raise ParameterError(f"{where}: unknown keys {unknown}; known: {', '.join(RUN_KEYS)}")
    d = dict(doc)
    d.setdefault("name", default_name)
    d["pushes"] = tuple(d.get("pushes") or ())
    for key in ("controller", "fixed", "parameters"):
        d[key] = dict(d.get(key) or {})
    st = Study(**d)
    if st.law not in ("pd", "iol"):
        raise ParameterError(f"{where}: law must be pd or iol, got {st.law!r}")
    if st.start not in ("rest", "orbit"):
        raise ParameterError(f"{where}: start must be rest or orbit, got {st.start!r}")
    for name, spec in st.parameters.items():
        if isinstance(spec, Mapping):
            if len(spec) != 1 or next(iter(spec)) not in DISTRIBUTIONS:
                raise ParameterError(f"{where}: parameters.{name}: expected one of {DISTRIBUTIONS}, e.g. "
                                     f"{{uniform: [0.8, 1.2]}}, got {dict(spec)}")
    for i, p in enumerate(st.pushes):
        if not isinstance(p, Mapping) or any(k not in PUSH_KEYS for k in p):
            raise ParameterError(f"{where}: pushes[{i}]: keys are {PUSH_KEYS}, got {p!r}")
    # every run's bridge values must be valid bridge parameters: check run 0 now
    from rabbit_sim_bridge.config import SIM_BRIDGE
    try:
        SIM_BRIDGE.build(st.bridge_values(st.draw(0)), where=f"{where} (run 0)")
    except Exception as exc:
        raise ParameterError(f"{where}: {exc}") from None
    if not math.isfinite(st.max_time_s) or st.steps < 1:
        raise ParameterError(f"{where}: steps must be >= 1")
    return st
