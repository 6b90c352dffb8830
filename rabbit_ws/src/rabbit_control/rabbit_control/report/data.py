"""Time series of a run, pulled out of a recording (decoded from its embedded schemas).

Each topic the report uses becomes a small set of numpy arrays, indexed by message, with
``t_s`` the sample time [s] from the header stamp (sim time in lockstep). A topic that is
absent from the recording is None; the figures that need it are then skipped. A topic
recorded with a type the report cannot use (undecodable, or not the type it expects) is
skipped with an ``UnknownTypeWarning`` naming the topic and the type, and listed in
``RunData.skipped``.

Order: each topic's messages are sorted by (log time, header stamp, cycle, publish time,
a digest of the bytes) -- a key that depends only on the messages, so the figures are
the same whatever order a file holds messages of equal log time in (a recorder on sim
time gives a whole cycle one log time; file order among them is the recorder's thread
scheduling). The old file order made the impact detection (a rise of the step count
between consecutive phase messages) count a swapped pair as two extra impacts.
"""
from __future__ import annotations

import hashlib
import warnings
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping, Optional

import numpy as np

from rabbit_control.recording.reader import BagMessage, BagReader, UnknownTypeWarning
from rabbit_runtime.topics import absolute as topics   # the names recordings store

T_HZD = topics.HZD_STATUS
T_COMMAND = topics.HW_COMMAND
T_STATE = topics.STATE
T_PHASE = topics.PHASE
T_PLANT = topics.SIM_PLANT
T_SIM_JOINTS = topics.SIM_JOINT_STATES
T_SIM_STATUS = topics.SIM_STATUS
REPORT_TOPICS = (T_HZD, T_COMMAND, T_STATE, T_PHASE, T_PLANT, T_SIM_JOINTS, T_SIM_STATUS)
# The type each report topic must have: the topic contract's (rabbit_runtime.topics.RECORDED).
TOPIC_TYPES = {t: topics.RECORDED[t] for t in REPORT_TOPICS}

Series = dict[str, np.ndarray]


def _stamp_s(msg: Any) -> float:
    st = msg.header.stamp
    return st.sec + st.nanosec * 1e-9


def _vec(v: Any) -> list[float]:
    return [float(x) for x in v]


# What each topic contributes: name -> function of the decoded message.
_FIELDS: dict[str, dict[str, Callable[[Any], Any]]] = {
    T_HZD: {"t_s": _stamp_s, "cycle": lambda m: m.cycle, "theta": lambda m: m.theta, "s": lambda m: m.s,
            "y": lambda m: _vec(m.y), "h_desired": lambda m: _vec(m.h_desired),
            "h_actual": lambda m: _vec(m.h_actual), "saturated": lambda m: bool(m.saturated),
            "gait": lambda m: m.gait},
    T_COMMAND: {"t_s": _stamp_s, "cycle": lambda m: m.cycle, "effort": lambda m: _vec(m.effort),
                "mode": lambda m: m.mode},
    T_STATE: {"t_s": _stamp_s, "cycle": lambda m: m.cycle, "theta": lambda m: m.theta,
              "theta_dot": lambda m: m.theta_dot, "sigma": lambda m: m.sigma,
              "stance_leg": lambda m: m.stance_leg, "q": lambda m: _vec(m.q), "v": lambda m: _vec(m.v),
              "valid": lambda m: bool(m.valid)},
    T_PHASE: {"t_s": _stamp_s, "cycle": lambda m: m.cycle, "phase": lambda m: m.phase,
              "previous": lambda m: m.previous_phase, "transition": lambda m: bool(m.transition), "step": lambda m: m.step,
              "theta_at_transition": lambda m: m.theta_at_transition},
    T_PLANT: {"t_s": _stamp_s, "cycle": lambda m: m.cycle, "normal_force": lambda m: _vec(m.normal_force),
              "tangential_force": lambda m: _vec(m.tangential_force),
              "in_contact": lambda m: [bool(x) for x in m.in_contact],
              "kinetic_energy": lambda m: m.kinetic_energy, "potential_energy": lambda m: m.potential_energy,
              "applied_effort": lambda m: _vec(m.applied_effort)},
    T_SIM_JOINTS: {"t_s": _stamp_s, "position": lambda m: _vec(m.position),
                   "velocity": lambda m: _vec(m.velocity)},
}


@dataclass
class RunData:
    """The report's view of one recording: a Series per topic (None if not recorded)."""

    source: str
    series: dict[str, Optional[Series]] = field(default_factory=dict)
    joint_names: tuple[str, ...] = ()
    status: Optional[dict[str, Any]] = None   # last BridgeStatus, as a field -> value map
    gait: str = ""
    damage: tuple[str, ...] = ()
    skipped: Mapping[str, str] = field(default_factory=dict)

    def get(self, topic: str) -> Optional[Series]:
        return self.series.get(topic)


def _fields_of(msg: Any) -> dict[str, Any]:
    names = getattr(type(msg), "__slots__", None) or []
    return {n: getattr(msg, n) for n in names if isinstance(getattr(msg, n), (int, float, str, bool))}


def order_key(m: BagMessage, msg: Any) -> tuple:
    """The content-defined sort key of one message of a topic (see the module docstring)."""
    st = getattr(getattr(msg, "header", None), "stamp", None)
    stamp = st.sec * 1_000_000_000 + st.nanosec if st is not None else -1
    cycle = getattr(msg, "cycle", -1)
    return (m.log_time_ns, stamp, cycle if isinstance(cycle, int) else -1, m.publish_time_ns,
            hashlib.blake2b(m.data, digest_size=16).digest())


def load_run(reader: BagReader, topics: Iterable[str] = REPORT_TOPICS, *, progress: Any = None) -> RunData:
    """Decode the report's topics of a recording into arrays (one pass over the file).

    ``progress``: a ``rabbit_control.progress.ProgressLine`` (or None) told the messages read; its
    total is set here, from the bag's summary (the message counts of the topics read)."""
    skipped: dict[str, str] = {}
    wanted = []
    for t in topics:
        info = reader.topics.get(t)
        if info is None:
            continue
        expected = TOPIC_TYPES.get(t)
        if expected is not None and info.type_name != expected:
            skipped[t] = f"type {info.type_name or '(none)'}: the report reads it as {expected}"
            warnings.warn(f"{reader.path}: topic {t} of type {info.type_name or '(none)'} is skipped: "
                          f"the report reads it as {expected}", UnknownTypeWarning, stacklevel=2)
            continue
        wanted.append(t)
    rows: dict[str, list[tuple[tuple, tuple]]] = {t: [] for t in wanted}
    first: dict[str, tuple[tuple, Any]] = {}   # topic -> (key, what the run takes from its first message)
    last_status: Optional[tuple[tuple, dict[str, Any]]] = None
    if progress is not None:
        progress.total = float(sum(reader.topics[t].message_count for t in wanted))
    n_read = 0
    for m, msg in reader.decoded(wanted):
        n_read += 1
        if progress is not None:
            progress.update(n_read)
        key = order_key(m, msg)
        if m.topic == T_SIM_STATUS:
            if last_status is None or key > last_status[0]:
                last_status = (key, _fields_of(msg))
            continue
        if m.topic in (T_SIM_JOINTS, T_HZD) and (m.topic not in first or key < first[m.topic][0]):
            first[m.topic] = (key, tuple(msg.name) if m.topic == T_SIM_JOINTS else msg.gait)
        fields = _FIELDS.get(m.topic)
        if fields is not None:
            rows[m.topic].append((key, tuple(fn(msg) for fn in fields.values())))
    if progress is not None:
        progress.update(n_read, force=True)
        progress.close()
    run = RunData(source=str(reader.path), damage=tuple(str(d) for d in reader.damage))
    run.status = last_status[1] if last_status is not None else None
    run.joint_names = first.get(T_SIM_JOINTS, (None, ()))[1]
    run.gait = first.get(T_HZD, (None, ""))[1]
    for t in REPORT_TOPICS:
        got = rows.get(t)
        if not got:
            run.series[t] = None
            continue
        got.sort(key=lambda r: r[0])
        columns = list(zip(*(values for _, values in got)))
        run.series[t] = {k: np.asarray(col) for k, col in zip(_FIELDS[t], columns)}
    run.skipped = {**skipped, **reader.skipped_topics}
    return run


def impact_indices(phase: Series) -> np.ndarray:
    """Indices into the phase series where a step ended: the completed-step count went up."""
    step = phase["step"].astype(np.int64)
    return np.flatnonzero(np.diff(step) > 0) + 1


def impact_cycles(run: RunData) -> np.ndarray:
    """Cycles at which impacts were detected (from /rabbit/phase), ascending."""
    phase = run.get(T_PHASE)
    if phase is None:
        return np.array([], dtype=np.int64)
    return phase["cycle"][impact_indices(phase)].astype(np.int64)


def impact_times_s(run: RunData) -> np.ndarray:
    phase = run.get(T_PHASE)
    if phase is None:
        return np.array([])
    return phase["t_s"][impact_indices(phase)]


__all__ = ["RunData", "Series", "load_run", "order_key", "TOPIC_TYPES", "impact_indices", "impact_cycles", "impact_times_s",
           "REPORT_TOPICS", "T_HZD", "T_COMMAND", "T_STATE", "T_PHASE", "T_PLANT", "T_SIM_JOINTS",
           "T_SIM_STATUS"]
