"""Time series of a run, pulled out of a recording (decoded from its embedded schemas).

Each topic the report uses becomes a small set of numpy arrays, indexed by message, with
``t_s`` the sample time [s] from the header stamp (sim time in lockstep). A topic that is
absent from the recording is None; the figures that need it are then skipped.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping, Optional

import numpy as np

from rabbit_control.recording.reader import BagReader

T_HZD = "/rabbit/hzd/status"
T_COMMAND = "/rabbit/hw/command"
T_STATE = "/rabbit/state"
T_PHASE = "/rabbit/phase"
T_PLANT = "/rabbit/sim/plant"
T_SIM_JOINTS = "/rabbit/sim/joint_states"
T_SIM_STATUS = "/rabbit/sim/status"
REPORT_TOPICS = (T_HZD, T_COMMAND, T_STATE, T_PHASE, T_PLANT, T_SIM_JOINTS, T_SIM_STATUS)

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
            "h_actual": lambda m: _vec(m.h_actual), "saturated": lambda m: bool(m.saturated)},
    T_COMMAND: {"t_s": _stamp_s, "cycle": lambda m: m.cycle, "effort": lambda m: _vec(m.effort),
                "mode": lambda m: m.mode},
    T_STATE: {"t_s": _stamp_s, "cycle": lambda m: m.cycle, "theta": lambda m: m.theta,
              "theta_dot": lambda m: m.theta_dot, "sigma": lambda m: m.sigma,
              "stance_leg": lambda m: m.stance_leg, "q": lambda m: _vec(m.q), "v": lambda m: _vec(m.v),
              "valid": lambda m: bool(m.valid)},
    T_PHASE: {"t_s": _stamp_s, "cycle": lambda m: m.cycle, "phase": lambda m: m.phase,
              "transition": lambda m: bool(m.transition), "step": lambda m: m.step,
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


def load_run(reader: BagReader, topics: Iterable[str] = REPORT_TOPICS) -> RunData:
    """Decode the report's topics of a recording into arrays (one pass over the file)."""
    wanted = [t for t in topics if t in reader.topics]
    rows: dict[str, dict[str, list[Any]]] = {t: {k: [] for k in _FIELDS.get(t, {})} for t in wanted}
    run = RunData(source=str(reader.path), damage=tuple(str(d) for d in reader.damage))
    for m, msg in reader.decoded(wanted):
        if m.topic == T_SIM_STATUS:
            run.status = _fields_of(msg)
            continue
        if m.topic == T_SIM_JOINTS and not run.joint_names:
            run.joint_names = tuple(msg.name)
        if m.topic == T_HZD and not run.gait:
            run.gait = msg.gait
        for key, fn in _FIELDS[m.topic].items():
            rows[m.topic][key].append(fn(msg))
    for t in REPORT_TOPICS:
        cols = rows.get(t)
        run.series[t] = ({k: np.asarray(v) for k, v in cols.items()} if cols and cols.get("t_s") else None)
    run.skipped = dict(reader.skipped_topics)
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


__all__ = ["RunData", "Series", "load_run", "impact_indices", "impact_cycles", "impact_times_s",
           "REPORT_TOPICS", "T_HZD", "T_COMMAND", "T_STATE", "T_PHASE", "T_PLANT", "T_SIM_JOINTS",
           "T_SIM_STATUS"]
