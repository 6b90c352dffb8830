"""``rabbit replay``: look into a recording, play it back, or verify a lockstep run against it.

    rabbit replay FILE --info            topics, types, counts, QoS, damage (like ros2 bag info)
    rabbit replay FILE                   play the recording into the graph (this ROS_DOMAIN_ID), with
                                         its recorded timing (--rate) or --as-fast-as-possible, /clock
                                         from the bag (--clock), --topics, --remap OLD:=NEW, --loop
    rabbit replay FILE --verify          re-run fresh nodes on the recorded inputs in lockstep;
                                         exit 0 if every output message is identical, 1 at the
                                         first divergence (topic, cycle, field, both values)

Playback and verification are wired by ``rabbit_control.graph.replay`` (``run_replay``,
``run_verify``), imported only when asked for.
"""
from __future__ import annotations

import argparse
import importlib
from pathlib import Path
from typing import Any, Callable

from rabbit_control.errors import RecordingError
from rabbit_control.recording.reader import BagReader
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
    p.add_argument("--recover", action="store_true",
                   help="read the intact prefix of a truncated or damaged recording")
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
    if args.info:
        print(describe(BagReader(args.file, recover=args.recover)))
        return 0
    if args.verify:
        extra = {"container": args.container} if args.container else {}
        divergence = _graph_function("run_verify")(args.file, recover=args.recover,
                                                   topics=tuple(args.topics or OUTPUT_TOPICS), **extra)
        if divergence is None:
            print(f"verify: {args.file}: every output message re-produced identically")
            return 0
        print(f"verify: {args.file}: first divergence: {divergence}")
        return 1
    if not args.rate > 0:
        raise RecordingError(f"--rate must be positive, got {args.rate}")
    if args.delay < 0:
        raise RecordingError(f"--delay must not be negative, got {args.delay}")
    return int(_graph_function("run_replay")(args.file, rate=args.rate, recover=args.recover, topics=args.topics,
                                             remap=args.remap, loop=args.loop, fast=args.as_fast_as_possible,
                                             clock=args.clock, delay_s=args.delay) or 0)


def describe(reader: BagReader) -> str:
    """A ``ros2 bag info``-like description of a recording."""
    meta = reader.rosbag2_metadata or {}
    lines = [f"Files:          {reader.path}",
             f"Profile:        {reader.profile or '(none)'}    library: {reader.library or '(none)'}",
             f"Messages:       {reader.message_count} in {reader.chunk_count} chunks "
             f"(message indexes: {'yes' if reader.has_message_indexes else 'no'})"]
    if meta:
        start = meta["starting_time"]["nanoseconds_since_epoch"]
        dur = meta["duration"]["nanoseconds"]
        lines.append(f"Duration:       {dur / 1e9:.3f} s from {start / 1e9:.3f} s    ROS distro: {meta.get('ros_distro', '')}")
    for d in reader.damage:
        lines.append(f"DAMAGED:        {d} (read up to there)")
    lines.append("Topics:")
    for t in sorted(reader.topics.values(), key=lambda t: t.name):
        rel = "/".join(sorted({q.reliability for q in t.qos_profiles})) or "?"
        lines.append(f"  {t.name:32s} {t.type_name:32s} {t.message_count:8d} msgs  {t.message_encoding}  {rel}")
    return "\n".join(lines)


__all__ = ["register", "describe"]
