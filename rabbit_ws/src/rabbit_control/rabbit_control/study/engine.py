"""Running a study: N walks of the offline loop, each with its own seeded perturbations.

Each run is a pure function of (study, run index) -- :func:`run_one` -- so the serial
reference and any Dask cluster produce the same rows. Finished runs are kept one JSON per
run in DIR/runs/ (written atomically), so an interrupted study resumes where it stopped;
DIR/results.csv is rewritten from them, sorted by run, after every batch.

Why Dask distributed (and not Ray): pure-Python wheels (dask, distributed, tornado, msgpack,
cloudpickle...) that pip installs from the lock like every other dependency, no daemon and
no separate object store -- a LocalCluster of K worker processes (threads_per_worker=1: the
loop is single-threaded NumPy/Pinocchio) starts in a second or two on this 2-core machine
and is gone with the command; ``--address`` joins a scheduler started elsewhere
(``dask scheduler`` / ``dask worker``) with no code change.
"""
from __future__ import annotations

import csv
import json
import math
import os
from functools import lru_cache
from pathlib import Path
from typing import Any, Callable, Dict, Iterable, List, Optional

from rabbit_description.errors import ParameterError
from rabbit_control.progress import ProgressLine
from rabbit_control.study.spec import Study, study_from_dict

# summary figures copied into every row (those the offline loop exposes)
FIGURES = ("fell", "steps", "mean_speed_mps", "mean_step_length_m", "speed_std_mps", "max_effort_nm",
           "efforts_saturated", "commands_at_limit", "backward_steps", "rejected_touchdowns", "invalid_estimates",
           "tracking_rms_rad",
           "sim_time_s", "fall_reason")


@lru_cache(maxsize=4)
def _gait(name: str):
    from rabbit_control.hzd.gait import library_gait_path, load_gait
    return load_gait(library_gait_path(name))


@lru_cache(maxsize=1)
def _params():
    from rabbit_description.parameters import load_parameters
    return load_parameters()


def build_run(study: Study, run: int):
    """The OfflineRun of run ``run`` and the values drawn for it."""
    from rabbit_control.control.hzd_controller import ControllerConfig
    from rabbit_control.graph.offline import OfflineRun
    from rabbit_control.graph.scenario import Scenario
    from rabbit_sim_bridge.config import SIM_BRIDGE, BridgeConfig, PlantModelConfig
    from rabbit_sim_bridge.io.sensors import SensorConfig
    from rabbit_sim_bridge.plant.config import PlantConfig
    from rabbit_sim_bridge.simulator import SimConfig

    drawn = study.draw(run)
    values = study.bridge_values(drawn)
    cfg = SIM_BRIDGE.build(values, where=f"study {study.name!r}, run {run}")
    params = _params()
    plant_params = cfg[PlantModelConfig].apply(params)
    sim_config = SimConfig(period_s=params.sample_period_s, seed=cfg[BridgeConfig].seed, plant=cfg[PlantConfig],
                           sensors=cfg[SensorConfig])
    controller = ControllerConfig(law=study.law, pd_feedforward=bool(study.feedforward), **dict(study.controller))
    scenario = Scenario(start=study.start, push_force_n=float(study.start_push_n),
                        push_duration_s=float(study.start_push_s))
    off = OfflineRun(_gait(study.gait), params, plant_params=plant_params if plant_params is not params else None,
                     sim_config=sim_config, controller_config=controller, scenario=scenario,
                     settle_steps=int(study.settle_steps))
    return off, drawn, values


def run_one(study_doc: dict, run: int) -> dict:
    """One run: its row (run, seed, size, the drawn values, the summary's figures). Pure: the same
    (study, run) gives the same row in any process."""
    study = study_from_dict(study_doc, f"study {study_doc.get('name')!r}")
    row: Dict[str, Any] = {"run": int(run), "seed": study.run_seed(run)}
    try:
        off, drawn, values = build_run(study, run)
        summary = off.run(steps=int(study.steps), max_time_s=float(study.max_time_s))
        row["error"] = ""
    except Exception as exc:  # a run that cannot start or integrate is a result, not a crash of the study
        drawn = study.draw(run)
        summary = {"fell": True, "steps": 0, "fall_reason": f"{type(exc).__name__}: {exc}"}
        row["error"] = f"{type(exc).__name__}: {exc}"[:300]
    row["size"] = study.size_of(drawn)
    for k, v in drawn.items():
        row[f"p.{k}"] = v
    for k in FIGURES:
        row[k] = summary.get(k)
    row["survived"] = (not row["fell"]) and int(row["steps"] or 0) >= int(study.steps)
    row["perturbations"] = json.dumps(summary.get("perturbations", {}), sort_keys=True)
    return row


# ---- storage ------------------------------------------------------------------------------
def _run_path(out: Path, run: int) -> Path:
    return out / "runs" / f"{run:06d}.json"


def finished_runs(out: Path) -> Dict[int, dict]:
    rows = {}
    for p in sorted((out / "runs").glob("*.json")):
        try:
            row = json.loads(p.read_text())
            rows[int(row["run"])] = row
        except (ValueError, KeyError, OSError):
            continue   # a torn file (should not happen: written atomically): recomputed
    return rows


def _save_row(out: Path, row: dict) -> None:
    p = _run_path(out, int(row["run"]))
    tmp = p.with_suffix(".tmp")
    tmp.write_text(json.dumps(row, sort_keys=True))
    os.replace(tmp, p)


def _fmt(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else str(v)
    if isinstance(v, (list, tuple)):
        return json.dumps(v)
    return str(v)


def write_results(out: Path, rows: Iterable[dict]) -> Path:
    """DIR/results.csv: one row per run, sorted by run; columns run, seed, survived, the figures, then
    the drawn values (p.*) and what was applied."""
    rows = sorted(rows, key=lambda r: r["run"])
    first = ["run", "seed", "survived", "size"] + list(FIGURES)
    drawn = sorted({k for r in rows for k in r if k.startswith("p.")})
    cols = first + drawn + ["perturbations", "error"]
    path = out / "results.csv"
    tmp = path.with_suffix(".tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in rows:
            w.writerow([_fmt(r.get(c)) for c in cols])
    os.replace(tmp, path)
    return path


def read_results(out: Path) -> List[dict]:
    with open(Path(out) / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


# ---- running ------------------------------------------------------------------------------------
def prepare(study: Study, out: Path) -> None:
    """DIR with the study's definition; resuming a different study into it is an error."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "runs").mkdir(exist_ok=True)
    definition = out / "study.json"
    doc = study.to_dict()
    text = json.dumps(doc, sort_keys=True, indent=1, default=list)
    if definition.exists() and json.loads(definition.read_text()) != json.loads(text):
        raise ParameterError(f"{out}: holds results of a different study definition ({definition}); "
                             f"use another -o DIR, or delete it")
    definition.write_text(text + "\n")


def run_study(study: Study, out: Path, *, runs: Optional[int] = None, workers: int = 2, address: Optional[str] = None,
              serial: bool = False, quiet: bool = False, stream=None,
              on_row: Optional[Callable[[dict], None]] = None) -> List[dict]:
    """Run the study's missing runs (serially, on a LocalCluster of ``workers`` processes, or on the
    scheduler at ``address``); returns every row, sorted by run, and writes DIR/results.csv."""
    out = Path(out)
    prepare(study, out)
    n = int(runs) if runs is not None else study.default_runs
    done = finished_runs(out)
    todo = [r for r in range(n) if r not in done]
    prog = ProgressLine("study", n, "runs", quiet=quiet, stream=stream, start=n - len(todo))
    progress = {"done": n - len(todo), "fell": 0}
    doc = json.loads(json.dumps(study.to_dict(), default=list))
    rows = {r: done[r] for r in range(n) if r in done}

    def finish(row: dict) -> None:
        _save_row(out, row)
        rows[row["run"]] = row
        progress["done"] += 1
        progress["fell"] += int(not row["survived"])
        prog.update(progress["done"], f"{progress['fell']} fell")
        if on_row is not None:
            on_row(row)

    if todo:
        if serial:
            for r in todo:
                finish(run_one(doc, r))
        else:
            _run_dask(doc, todo, finish, workers=workers, address=address)
    prog.update(progress["done"], f"{progress['fell']} fell", force=True)
    prog.close()
    write_results(out, rows.values())
    return [rows[r] for r in sorted(rows)]


def _run_dask(doc: dict, todo: List[int], finish: Callable[[dict], None], *, workers: int,
              address: Optional[str]) -> None:
    import logging
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if address:
        client = Client(address)
    else:
        cluster = LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster)
    try:
        futures = [client.submit(run_one, doc, r, pure=False, key=f"run-{doc.get('name')}-{r}") for r in todo]
        for fut in as_completed(futures):
            finish(fut.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
