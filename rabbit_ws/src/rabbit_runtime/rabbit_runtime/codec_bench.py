"""Micro-benchmark of rabbit_runtime.codec against rclpy, per control-path type.

    python -m rabbit_runtime.codec_bench [--n 5000] [--json FILE]

For each type, with the values the graph sends (JointState: 7 names, positions, velocities;
GaitPhase: a transition reason; HzdStatus: the gait's name), each operation is timed call
by call (perf_counter_ns, the timer's own cost subtracted), p50 and p99 in microseconds:

  encode side                                    decode side
  codec.encode(plain fields) -> bytes            codec.decode(bytes) -> plain fields
  serialize_message(msg)                         deserialize_message(bytes, type)
  set the fields of a reused message + serialize deserialize + read the fields to plain values

The last ones are what a typed node pays per message (rclpy serialises inside publish()
and deserialises before the callback); the ratios compare them with the codec. The garbage
collector is frozen and disabled while timing, as the nodes run after start-up.
"""
from __future__ import annotations

import argparse
import gc
import importlib
import json
import time
from pathlib import Path
from typing import Callable, Dict, List

from rabbit_runtime.codec import CONTROL_PATH_TYPES, Codec, codec_for, joint_state_codec


def _msg_class(type_name: str):
    pkg, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def graph_values(c: Codec) -> tuple:
    """Representative values of one cycle (finite, non-zero, as the graph sends them)."""
    vals = []
    for i, lf in enumerate(c.leaves):
        x = 0.1 + 0.37 * i
        if lf.kind == "prim":
            v = (lf.code == "?") if lf.code == "?" else x if lf.code in "fd" else (i * 7919) % 200
        elif lf.kind == "array":
            v = tuple((j % 2 == 0) if lf.code == "?" else x + j if lf.code in "fd" else 1000 * j + 77
                      for j in range(lf.count))
        elif lf.kind == "string":
            v = {"reason": "touchdown right, theta 0.19 rad", "gait": "walk_0p75"}.get(lf.name, "")
        elif lf.kind == "seq":
            v = () if lf.name == "effort" else tuple(x + j for j in range(7))
        else:
            v = lf.default  # JointState: the graph's names (the codec's template); PlantState: no events
        vals.append(v)
    rec = c.Record(*vals)
    if c.short_name == "RawSensors":
        rec = rec._replace(cycle=123456)
    return rec


def _timer_overhead_ns(n: int = 20000) -> float:
    pc = time.perf_counter_ns
    d = []
    for _ in range(n):
        t0 = pc()
        d.append(pc() - t0)
    d.sort()
    return float(d[len(d) // 2])


def _time(fn: Callable[[], object], n: int, overhead_ns: float) -> Dict[str, float]:
    pc = time.perf_counter_ns
    for _ in range(min(500, n)):  # warm-up: caches, compiled shapes
        fn()
    d: List[int] = []
    for _ in range(n):
        t0 = pc()
        fn()
        d.append(pc() - t0)
    d.sort()
    q = lambda p: max(0.0, (d[min(len(d) - 1, int(p * len(d)))] - overhead_ns) / 1e3)  # noqa: E731
    return {"p50": q(0.50), "p99": q(0.99)}


def _setter(c: Codec, cls):
    """Sets every field of a reused message from plain values (what a typed node does per cycle)."""
    paths = [lf.path for lf in c.leaves]
    kinds = [lf.kind for lf in c.leaves]
    msg = cls()

    def fill(values):
        for path, kind, v in zip(paths, kinds, values):
            obj = msg
            for p in path[:-1]:
                obj = getattr(obj, p)
            setattr(obj, path[-1], list(v) if kind in ("seq", "strseq") else v)
        return msg
    return fill


def _reader(c: Codec):
    """Reads every field of a message into plain values (tuples for arrays), like decode returns."""
    paths = [lf.path for lf in c.leaves]
    kinds = [lf.kind for lf in c.leaves]

    def read(msg):
        out = []
        for path, kind in zip(paths, kinds):
            v = msg
            for p in path:
                v = getattr(v, p)
            if kind in ("array", "seq", "strseq"):
                v = tuple(v.tolist()) if hasattr(v, "tolist") else tuple(v)  # numpy / array.array / list
            out.append(v)
        return out
    return read


def run(n: int = 5000) -> Dict[str, dict]:
    from rclpy.serialization import deserialize_message, serialize_message
    overhead = _timer_overhead_ns()
    out: Dict[str, dict] = {}
    gc.collect()
    gc.freeze()
    gc.disable()
    try:
        for t in CONTROL_PATH_TYPES:
            c = joint_state_codec() if t.endswith("JointState") else codec_for(t)
            cls = _msg_class(t)
            rec = graph_values(c)
            fill, read = _setter(c, cls), _reader(c)
            msg = fill(rec)
            data = serialize_message(msg)
            wire = c.encode(*rec)
            assert c.decode(data) == c.decode(wire)  # the same message both ways
            assert tuple(read(deserialize_message(wire, cls))) == tuple(c.decode(wire)) == tuple(rec)
            r = {"bytes": len(wire),
                 "codec_encode": _time(lambda: c.encode(*rec), n, overhead),
                 "rclpy_serialize": _time(lambda: serialize_message(msg), n, overhead),
                 "typed_build_and_serialize": _time(lambda: serialize_message(fill(rec)), n, overhead),
                 "codec_decode": _time(lambda: c.decode(wire), n, overhead),
                 "rclpy_deserialize": _time(lambda: deserialize_message(wire, cls), n, overhead),
                 "typed_deserialize_and_read": _time(lambda: read(deserialize_message(wire, cls)), n, overhead)}
            for side, ref in (("encode", ("rclpy_serialize", "typed_build_and_serialize")),
                              ("decode", ("rclpy_deserialize", "typed_deserialize_and_read"))):
                mine = r[f"codec_{side}"]["p50"]
                r[f"{side}_speedup_p50"] = {k: (r[k]["p50"] / mine if mine > 0 else float("inf")) for k in ref}
            out[t] = r
    finally:
        gc.enable()
        gc.unfreeze()
    out["_timer_overhead_ns"] = overhead
    return out


def format_table(res: Dict[str, dict]) -> str:
    rows = [("type", "bytes", "codec enc p50/p99", "serialize p50/p99", "build+ser p50/p99", "x ser", "x build+ser",
             "codec dec p50/p99", "deser p50/p99", "deser+read p50/p99", "x deser", "x deser+read")]
    f = lambda d: f"{d['p50']:.2f} / {d['p99']:.2f}"  # noqa: E731
    for t, r in res.items():
        if t.startswith("_"):
            continue
        e, d = r["encode_speedup_p50"], r["decode_speedup_p50"]
        rows.append((t.split("/")[-1], str(r["bytes"]), f(r["codec_encode"]), f(r["rclpy_serialize"]),
                     f(r["typed_build_and_serialize"]), f"{e['rclpy_serialize']:.1f}",
                     f"{e['typed_build_and_serialize']:.1f}", f(r["codec_decode"]), f(r["rclpy_deserialize"]),
                     f(r["typed_deserialize_and_read"]), f"{d['rclpy_deserialize']:.1f}",
                     f"{d['typed_deserialize_and_read']:.1f}"))
    w = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = ["| " + " | ".join(c.ljust(w[i]) for i, c in enumerate(row)) + " |" for row in rows]
    lines.insert(1, "|" + "|".join("-" * (x + 2) for x in w) + "|")
    return ("times in us per message (timer overhead %.0f ns subtracted); x = how many times faster the codec "
            "is (p50)\n" % res["_timer_overhead_ns"]) + "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--n", type=int, default=5000, help="timed calls per operation and type (default 5000)")
    p.add_argument("--json", metavar="FILE", help="write the figures to this JSON file")
    a = p.parse_args(argv)
    res = run(a.n)
    print(format_table(res))
    if a.json:
        Path(a.json).parent.mkdir(parents=True, exist_ok=True)
        Path(a.json).write_text(json.dumps(res, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
