"""``rabbit report FILE -o DIR``: figures (PNG, GIF) and a summary of a recorded walk.

Reads any recording in this project's layout (or rosbag2's) without the workspace: the
messages are decoded from the schemas inside the file. Figures whose topics were not
recorded are skipped and listed; a topic of a type that cannot be decoded (or is not the
one the report expects) is skipped with a warning on stderr naming the topic and type.
With --recover a damaged recording is reported from every intact chunk, and what was
lost (log times, cycles, per topic) is printed. Progress goes to stderr (-q: none).
"""
from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import Any


def register(subparsers: Any) -> None:
    """Add the ``report`` sub-command."""
    p = subparsers.add_parser("report", help="figures and a summary from a recording",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file", type=Path, help="recording: a .mcap file or a rosbag2 directory")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="DIR", help="directory for the report")
    p.add_argument("--recover", action="store_true",
                   help="report every intact chunk of a truncated or damaged recording (what was lost is listed)")
    p.add_argument("--no-gif", action="store_true", help="skip the animated GIF (the slowest figure)")
    p.add_argument("--parameters", type=Path, default=None,
                   help="RABBIT parameter file for link lengths, mass, torque limit (default: installed)")
    p.add_argument("--settle-steps", type=int, default=10, metavar="N",
                   help="speed and step length are averaged after the first N impacts, as rabbit walk's (default 10)")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress (on stderr: reading the messages, then drawing the figures; a bar with "
                        "total and ETA on a terminal, a line every few seconds off one)")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from rabbit_control.recording.reader import RecordingWarning
    from rabbit_control.report.build import build_report  # matplotlib only when reporting

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RecordingWarning)
        rep = build_report(args.file, args.output, recover=args.recover, gif=not args.no_gif,
                           params_file=args.parameters, settle_steps=args.settle_steps,
                           quiet=args.quiet)
    for w in caught:
        if issubclass(w.category, RecordingWarning):
            print(f"rabbit: warning: {w.message}", file=sys.stderr)
        else:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    for name, path in rep.written.items():
        print(f"wrote {path}")
    for name, why in rep.skipped.items():
        print(f"skipped {name}: {why}")
    for d in rep.summary.get("damage", []):
        print(f"warning: damaged recording, reported without what it lost: {d}")
    return 0


__all__ = ["register"]
