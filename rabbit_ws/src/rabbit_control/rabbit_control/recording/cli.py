"""``rabbit replay``: look into a recording, play it back, or verify a lockstep run against it.

    rabbit replay FILE --info            topics, types, counts, QoS, damage (like ros2 bag info)
    rabbit replay FILE                   play the recording into the graph (this ROS_DOMAIN_ID), with
                                         its recorded timing (--rate) or --as-fast-as-possible, /clock
                                         from the bag (--clock), --topics, --remap OLD:=NEW, --loop
    rabbit replay FILE --verify          re-run fresh nodes on the recorded inputs in lockstep;
                                         exit 0 if every output message is identical, 1 at the
                                         first divergence (topic, cycle, field, both values);
                                         progress on stderr (total = the recording's cycles), -q: none
    rabbit replay FILE --repair OUT      rewrite a damaged or old-format recording as a complete
                                         bag OUT (every intact chunk, new summary, rosbag2 Jazzy
                                         metadata); prints what was kept and lost; exit 0 if
                                         nothing was lost, 1 if something was (listed)

Playback and verification are wired by ``rabbit_control.graph.replay`` (``run_replay``,
``run_verify``), imported only when asked for.
"""
from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from pathlib import Path
from typing import Any, Callable

from rabbit_control.errors import RecordingError
from rabbit_control.recording.reader import BagReader, RecordingWarning
from rabbit_control.recording.verify import OUTPUT_TOPICS


def register(subparsers: Any) -> None:
    """Add the ``replay`` sub-command."""
    p = subparsers.add_parser("replay", help="inspect, play back or verify a recording",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file", type=Path, help="recording: a .mcap file or a rosbag2 directory")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--info", action="store_true", help="print what the recording holds and exit")
    mode.add_argument("--verify", action="store_true",
                      help="re-produce the outputs in lockstep and compare them bit for bit")
    mode.add_argument("--repair", type=Path, default=None, metavar="OUT",
                      help="rewrite the recording as a complete, valid bag OUT and list what was lost")
    p.add_argument("--recover", action="store_true",
                   help="read every intact chunk of a truncated or damaged recording (and list what was lost)")
    p.add_argument("--topics", nargs="+", default=None, metavar="TOPIC",
                   help="playing: the topics played (default: all); --verify: the output topics compared "
                        "(default: the graph's outputs)")
    p.add_argument("--container", choices=("composed", "processes"), default=None,
                   help="--verify: run the fresh control nodes composed or one process each (default: as recorded)")
    p.add_argument("--rate", type=float, default=1.0, help="playback rate (1 = recorded speed)")
    p.add_argument("--as-fast-as-possible", action="store_true", help="playing: ignore the recorded timing")
    p.add_argument("--remap", nargs="+", default=[], metavar="OLD:=NEW", help="playing: publish OLD on NEW")
    p.add_argument("--loop", action="store_true", help="playing: start over at the end (Ctrl-C stops)")
    p.add_argument("--clock", choices=("bag", "log_time", "none"), default="bag",
                   help="playing: /clock as recorded (default), generated from the log times, or none")
    p.add_argument("--delay", type=float, default=0.0, metavar="S", help="playing: wait S seconds first")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="--verify: no progress (a bar with total and ETA on a terminal, a line every few seconds "
                        "off one, on stderr) and no notes; the verdict is still printed")
    p.add_argument("--view", nargs="?", type=int, const=8765, default=None, metavar="PORT",
                   help="playing: also serve it to Foxglove (the live view, ws://127.0.0.1:PORT, default 8765)")
    p.set_defaults(func=_run)


def _graph_function(name: str) -> Callable[..., Any]:
    try:
        mod = importlib.import_module("rabbit_control.graph.replay")
    except ModuleNotFoundError as exc:
        if exc.name != "rabbit_control.graph.replay":
            raise
        raise RecordingError("the replay graph (rabbit_control.graph.replay) is not in this "
                             "checkout; `rabbit replay FILE --info` works without it") from None
    return getattr(mod, name)


def _run(args: argparse.Namespace) -> int:
    if args.repair is not None:
        from rabbit_control.recording.repair import repair
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RecordingWarning)
            result = repair(args.file, args.repair)
        _print_warnings(caught)
        print(result.describe())
        return 1 if result.lost_anything else 0
    if args.info:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RecordingWarning)
            text = describe(BagReader(args.file, recover=args.recover))
        _print_warnings(caught)
        print(text)
        return 0
    if args.verify:
        extra = {"container": args.container} if args.container else {}
        divergence = _graph_function("run_verify")(args.file, recover=args.recover,
                                                   topics=tuple(args.topics or OUTPUT_TOPICS),
                                                   quiet=args.quiet, **extra)
        if divergence is None:
            print(f"verify: {args.file}: every output message re-produced identically")
            return 0
        print(f"verify: {args.file}: first divergence: {divergence}")
        return 1
    if not args.rate > 0:
        raise RecordingError(f"--rate must be positive, got {args.rate}")
    if args.delay < 0:
        raise RecordingError(f"--delay must not be negative, got {args.delay}")
    stop_view = None
    if args.view is not None:   # the live view's server, in this process, fed by the replay (issue 14)
        from rabbit_control.nodes.live_view import serve_in_thread
        stop_view = serve_in_thread(port=args.view)
    try:
        return int(_graph_function("run_replay")(args.file, rate=args.rate, recover=args.recover,
                                                 topics=args.topics, remap=args.remap, loop=args.loop,
                                                 fast=args.as_fast_as_possible, clock=args.clock,
                                                 delay_s=args.delay) or 0)
    finally:
        if stop_view is not None:
            stop_view()


def _print_warnings(caught: list[warnings.WarningMessage]) -> None:
    for w in caught:
        if issubclass(w.category, RecordingWarning):
            print(f"rabbit: warning: {w.message}", file=sys.stderr)
        else:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)


def _old_qos_format(meta: dict) -> bool:
    """A version-9 record whose topics carry offered_qos_profiles as a string (this project's
    writer before the fix): rosbag2_storage yaml.hpp decodes it as a sequence and throws."""
    topics = meta.get("topics_with_message_count") or []
    return meta.get("version") == 9 and any(
        isinstance(t, dict) and isinstance((t.get("topic_metadata") or {}).get("offered_qos_profiles"), str)
        for t in topics)


def describe(reader: BagReader) -> str:
    """A ``ros2 bag info``-like description of a recording, with every damaged span."""
    try:
        meta = reader.rosbag2_metadata or {}
    except RecordingError as exc:
        meta = {}
        bad_meta = str(exc)
    else:
        bad_meta = ""
    lines = [f"Files:          {reader.path}",
             f"Profile:        {reader.profile or '(none)'}    library: {reader.library or '(none)'}",
             f"Messages:       {reader.message_count} in {reader.chunk_count} chunks "
             f"(message indexes: {'yes' if reader.has_message_indexes else 'no'})"]
    try:
        start = int(meta["starting_time"]["nanoseconds_since_epoch"])
        dur = int(meta["duration"]["nanoseconds"])
        when = "no message" if not meta.get("message_count") else f"{dur / 1e9:.3f} s from {start / 1e9:.3f} s"
        lines.append(f"Duration:       {when}    ROS distro: {meta.get('ros_distro', '')}    "
                     f"metadata version {meta.get('version')}")
    except (KeyError, TypeError, ValueError):
        if meta:
            lines.append("Duration:       ? (the rosbag2 metadata record lacks starting_time/duration)")
    if bad_meta:
        lines.append(f"METADATA:       {bad_meta}")
    elif meta and _old_qos_format(meta):
        lines.append("METADATA:       the rosbag2 record's offered_qos_profiles are strings, which rosbag2 Jazzy "
                     "refuses in metadata version 9; `rabbit replay FILE --repair OUT` rewrites it")
    for d in reader.damage:
        lines.append(f"DAMAGED:        {d}")
        lines += [f"                {t}" for t in d.topics]
    lost = reader.lost_messages
    if lost:
        lines.append("LOST:           " + ", ".join(f"{t} {n} msgs" for t, n in sorted(lost.items()))
                     + " (against the summary's statistics)")
    for r in reader.skipped_records:
        lines.append(f"SKIPPED:        {r}")
    undecodable = reader.undecodable()
    lines.append("Topics:")
    for t in sorted(reader.topics.values(), key=lambda t: t.name):
        rel = "/".join(sorted({q.reliability for q in t.qos_profiles})) or "?"
        note = f"  (cannot be decoded: {undecodable[t.name]})" if t.name in undecodable else ""
        lines.append(f"  {t.name:32s} {t.type_name or '(no schema)':32s} {t.message_count:8d} msgs  "
                     f"{t.message_encoding}  {rel}{note}")
    return "\n".join(lines)


__all__ = ["register", "describe"]
