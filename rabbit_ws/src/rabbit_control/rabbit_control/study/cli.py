"""``rabbit study``: robustness studies on the offline loop, on Dask distributed.

    rabbit study STUDY.yaml -o DIR [--runs N] [--workers K] [--address ADDR] [--serial] [-q]
    rabbit study report DIR -o FIGDIR          survival, speed/step-length, pushes, saturation (PNG)
    rabbit study rerun DIR RUN [--execute]     the `rabbit walk --set ...` command of one run

STUDY.yaml: a file, or a shipped study's name (rabbit_control/studies, installed to
share/rabbit_control/studies): ``rabbit study masses_pm20 -o out/study_masses``.
"""
from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
from pathlib import Path

from rabbit_description.errors import ParameterError


def register(subparsers) -> None:
    p = subparsers.add_parser("study", help="robustness studies: N perturbed walks of the offline loop on Dask",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("words", nargs=argparse.REMAINDER, help="STUDY.yaml -o DIR ... | report DIR -o FIGDIR | "
                                                          "rerun DIR RUN")
    p.set_defaults(func=_main)


def _run_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rabbit study", description="run a study (resumable)")
    p.add_argument("study", help="study file or shipped study name")
    p.add_argument("-o", "--output", type=Path, required=True, help="result directory (resumed if it exists)")
    p.add_argument("--runs", type=int, default=None, help="number of runs (default: the file's, or its grid size)")
    p.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    p.add_argument("--address", default=None, help="join an existing Dask scheduler (tcp://host:8786)")
    p.add_argument("--serial", action="store_true", help="run in this process, without Dask (the reference)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    return p


def _main(args) -> int:
    words = list(args.words)
    if words and words[0] == "report":
        p = argparse.ArgumentParser(prog="rabbit study report")
        p.add_argument("dir", type=Path)
        p.add_argument("-o", "--output", type=Path, required=True)
        a = p.parse_args(words[1:])
        from rabbit_control.study.report import make_report
        for path in make_report(a.dir, a.output):
            print(path)
        return 0
    if words and words[0] == "rerun":
        p = argparse.ArgumentParser(prog="rabbit study rerun")
        p.add_argument("dir", type=Path)
        p.add_argument("run", type=int)
        p.add_argument("--execute", action="store_true", help="run the command (default: print it)")
        a = p.parse_args(words[1:])
        cmd = rerun_command(a.dir, a.run)
        print(shlex.join(cmd))
        return subprocess.call(cmd) if a.execute else 0
    a = _run_parser().parse_args(words)
    from rabbit_control.study.engine import run_study
    from rabbit_control.study.spec import load_study
    study = load_study(a.study)
    if a.runs is not None and a.runs < 1:
        raise ParameterError("--runs must be >= 1")
    rows = run_study(study, a.output, runs=a.runs, workers=a.workers, address=a.address, serial=a.serial,
                     quiet=a.quiet)
    survived = sum(1 for r in rows if r["survived"])
    print(f"{study.name}: {len(rows)} runs, {survived} survived ({100.0 * survived / max(len(rows), 1):.0f} %); "
          f"{a.output / 'results.csv'}")
    return 0


def rerun_command(out: Path, run: int) -> list:
    """The `rabbit walk` command walking run ``run`` of the study in ``out`` on the ROS graph."""
    from rabbit_control.study.spec import study_from_dict
    from rabbit_runtime.settings import format_value
    definition = Path(out) / "study.json"
    if not definition.is_file():
        raise ParameterError(f"{out}: no study.json here (not a study directory)")
    study = study_from_dict(json.loads(definition.read_text()), str(definition))
    drawn = study.draw(run)
    values = study.bridge_values(drawn)
    cmd = ["rabbit", "walk", "--gait", study.gait, "--law", study.law, "--steps", str(study.steps),
           "--settle-steps", str(study.settle_steps), "--start", study.start,
           "--push", repr(float(study.start_push_n)), "--push-duration", repr(float(study.start_push_s))]
    if study.feedforward:
        cmd.append("--feedforward")
    for name, value in study.controller.items():
        cmd += ["--set", f"hzd_controller.{name}={_yaml(value, format_value)}"]
    for name, value in values.items():
        cmd += ["--set", f"sim_bridge.{name}={_yaml(value, format_value)}"]
    return cmd


def _yaml(value, fmt) -> str:
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(json.dumps(v) if isinstance(v, str) else _yaml(v, fmt) for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(0)
