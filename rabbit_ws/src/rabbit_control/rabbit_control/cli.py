"""The ``rabbit`` command: one entry point for the project's tools.

    rabbit gait design|analyze|plot ...   gait design and HZD analysis (rabbit_control.hzd.cli)
    rabbit walk ...                       bring up the graph and walk (rabbit_control.graph.cli)
    rabbit replay ...                     replay / verify a recording (rabbit_control.recording.cli)
    rabbit report ...                     figures from a recording (rabbit_control.report.cli)
    rabbit bench ...                      benchmarks (rabbit_control.graph.bench)
    rabbit study ...                      robustness studies on Dask (rabbit_control.study.cli)
    rabbit topic|node|param|cmd ...       ros2cli's verbs on the running graph (rabbit_control.tools.cli)

Each subsystem module offers ``register(subparsers)``, adding its sub-command with a
``func(args) -> int`` default. Errors derived from RabbitError are printed as one line
``rabbit: error: ...`` with exit status 2; anything else is a bug and shows its traceback.
"""
from __future__ import annotations

import argparse
import importlib
import sys

from rabbit_description.errors import RabbitError

SUBSYSTEMS = (
    "rabbit_control.hzd.cli",
    "rabbit_control.graph.cli",
    "rabbit_control.recording.cli",
    "rabbit_control.report.cli",
    "rabbit_control.graph.bench",
    "rabbit_control.tools.cli",
    "rabbit_control.study.cli",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rabbit", description="RABBIT walking-control tools")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBSYSTEMS:
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:  # subsystem not present in this checkout
                continue
            raise
        mod.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 1
    try:
        return int(args.func(args) or 0)
    except RabbitError as exc:
        print(f"rabbit: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("rabbit: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
