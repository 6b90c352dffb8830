"""What a recording gives a re-run, and the collector of the re-run's answers (no rclpy).

``VerifyPlan`` takes from a recording the sensor samples (cycle by cycle), the recorded
outputs of the control nodes, the inputs a user sent while the run went on
(/rabbit/cmd/walk, /rabbit/cmd/gait) and the nodes' parameters (the run's params file,
metadata record ``rabbit_params``; older recordings: the ``rabbit_graph`` record's JSON).
``CycleCollector`` gathers the fresh nodes' outputs cycle by cycle and compares them with
the recorded ones in the chain's order (``Verifier``). ``rabbit_control.graph.replay``
launches the nodes and paces them.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

from rabbit_control.errors import RecordingError
from rabbit_description.errors import ParameterError
from rabbit_control.nodes.specs import CONTROL_NODES
from rabbit_control.recording.metadata import GRAPH_METADATA, PARAMS_METADATA
from rabbit_control.recording.reader import BagReader
from rabbit_control.recording.verify import MISSING, OUTPUT_TOPICS, Divergence, Verifier
from rabbit_runtime.topics import absolute as T   # the names recordings store
from rabbit_runtime.cycles import default_clock

CYCLE_NS = default_clock().period_ns  # one control cycle, from the parameter file (CONVENTIONS "Time")
# Inputs a user (or rabbit walk) sends to the control nodes while a run goes on.
INPUT_TOPICS = (T.WALK_COMMAND, T.GAIT_COMMAND)
CycleOf = Callable[[str, bytes], int]


@dataclass
class VerifyPlan:
    """What a recording gives a re-run: sensor samples, recorded outputs, user inputs, parameters."""

    path: Path
    sensors: Dict[int, bytes]                        # cycle -> CDR, contiguous first..last
    outputs: Dict[str, Dict[int, bytes]]             # every output topic recorded, cycles <= last
    inputs: List[Tuple[int, str, bytes]]             # (before sample, topic, CDR), in recorded order
    node_parameters: Dict[str, Dict[str, Any]]
    graph: Dict[str, str]                            # the rabbit_graph record (mode, container, ...)
    first_cycle: int
    last_cycle: int
    types: Dict[str, str] = field(default_factory=dict)   # topic -> pkg/msg/Type, as recorded
    damage: List[str] = field(default_factory=list)

    @classmethod
    def from_reader(cls, reader: BagReader, cycle_of: CycleOf) -> "VerifyPlan":
        """Raises RecordingError: no sensors, a hole in them, conflicting duplicates, no parameters."""
        path = reader.path
        record = dict(reader.metadata.get(GRAPH_METADATA) or {})
        params = recorded_node_parameters(reader)
        if T.HW_SENSORS not in reader.topics:
            raise RecordingError(f"{path}: no {T.HW_SENSORS} in the recording: nothing to feed the nodes")
        present = [t for t in OUTPUT_TOPICS if t in reader.topics]
        wanted = {T.HW_SENSORS, *present, *(t for t in INPUT_TOPICS if t in reader.topics)}
        sensors: Dict[int, bytes] = {}
        outputs: Dict[str, Dict[int, bytes]] = {t: {} for t in present}
        inputs: List[Tuple[int, str, bytes]] = []
        for m in reader.messages(wanted):
            if m.topic in INPUT_TOPICS:
                inputs.append((m.log_time_ns // CYCLE_NS + 1, m.topic, m.data))
                continue
            k = cycle_of(m.topic, m.data)
            into = sensors if m.topic == T.HW_SENSORS else outputs[m.topic]
            prev = into.get(k)
            if prev is not None and prev != m.data:
                raise RecordingError(f"{path}: topic {m.topic}: two different messages recorded for cycle {k}")
            into[k] = m.data   # an identical repeat is a re-published sample (lockstep bridge, nodes' answers)
        if not sensors:
            raise RecordingError(f"{path}: {T.HW_SENSORS} holds no message: nothing to feed the nodes")
        first = min(sensors)
        if first != 0:
            raise RecordingError(f"{path}: the recorded samples start at cycle {first}, not 0: the nodes' state "
                                 "before it is not in the recording, so the run cannot be re-produced")
        # The range every stream covers: a recorder stopped (or a file cut) mid-cycle holds some
        # topics of the last cycles and not others.
        last = min([max(sensors)] + [max(c) for c in outputs.values() if c])
        holes = [k for k in range(first, last + 1) if k not in sensors]
        if reader.damage:
            # the file is damaged (read with recover): the run is re-produced up to the first cycle any
            # stream lost (after it the nodes' state, or the recorded answer, is unknown), the rest not claimed
            lost = [k for k in holes[:1]]
            for cycles in outputs.values():
                lost += [k for k in range(first, last + 1) if k not in cycles][:1]
            if lost:
                last = min(lost) - 1
            if last < first:
                raise RecordingError(f"{path}: the damage takes cycle {first} on: nothing before it to re-produce")
        elif holes:
            raise RecordingError(f"{path}: {T.HW_SENSORS} misses cycle {holes[0]} ({len(holes)} cycles missing "
                                 f"between {first} and {last}): the recorder lost samples the nodes received")
        for t in outputs:
            outputs[t] = {k: v for k, v in outputs[t].items() if k <= last}
        return cls(path=path, sensors={k: sensors[k] for k in range(first, last + 1)}, outputs=outputs,
                   inputs=inputs, node_parameters=params, graph={k: v for k, v in record.items() if k != "node_parameters"},
                   first_cycle=first, last_cycle=last, damage=[str(d) for d in reader.damage],
                   types={t: reader.topics[t].type_name for t in wanted})


def recorded_node_parameters(reader: BagReader) -> Dict[str, Dict[str, Any]]:
    """The control nodes' parameters a recording carries: the run's params file (the recorder's
    ``rabbit_params`` record), or, in recordings made before it existed, the JSON of the
    ``rabbit_graph`` record (its legacy ``reliable`` flag is the clock mode, a negative
    ``start_walking_at_s`` is unset).

    Raises:
        RecordingError: no parameters, or not for every control node.
    """
    path = reader.path
    params_record = reader.metadata.get(PARAMS_METADATA) or {}
    graph_record = reader.metadata.get(GRAPH_METADATA) or {}
    if "params_yaml" in params_record:
        from rabbit_control.graph.bringup import parse_params_text   # the parser of `rabbit walk --params-file`
        try:
            params = parse_params_text(params_record["params_yaml"], f"{path}: metadata {PARAMS_METADATA}/params_yaml")
        except ParameterError as exc:
            raise RecordingError(str(exc)) from None
    elif "node_parameters" in graph_record:
        try:
            params = json.loads(graph_record["node_parameters"])
            params = {n: _legacy_parameters(dict(v)) for n, v in params.items()}
        except (ValueError, AttributeError, TypeError) as exc:
            raise RecordingError(f"{path}: metadata {GRAPH_METADATA}/node_parameters is not a JSON object "
                                 f"({exc})") from None
    else:
        raise RecordingError(f"{path}: no parameter record of the control nodes ('{PARAMS_METADATA}', written by "
                             "`rabbit walk --record` or a recorder given params_file); without it the run "
                             "cannot be re-produced")
    missing = [n for n in CONTROL_NODES if not isinstance(params.get(n), dict)]
    if missing:
        raise RecordingError(f"{path}: the recorded parameters lack the node(s) {', '.join(missing)}")
    return {n: params[n] for n in CONTROL_NODES}


def _legacy_parameters(values: Dict[str, Any]) -> Dict[str, Any]:
    gait = values.get("gait")
    if isinstance(gait, str) and "/" in gait and not Path(gait).exists():
        # recordings made before gaits went by name carry the recording checkout's absolute path to a
        # shipped gait: the same gait of this checkout's library (load_gait checks its model fingerprint)
        from rabbit_control.hzd.gait import gait_library_dir
        if (gait_library_dir() / Path(gait).name).is_file() and Path(gait).parent.name == "gaits":
            values["gait"] = Path(gait).stem
    if "reliable" in values:
        values["mode"] = "lockstep" if values.pop("reliable") else "realtime"
    if isinstance(values.get("start_walking_at_s"), (int, float)) and values["start_walking_at_s"] < 0:
        del values["start_walking_at_s"]
    return values


class CycleCollector:
    """The re-produced outputs, cycle by cycle, into a Verifier -- in the chain's topic order.

    ``on_output`` (any order, any time) buffers; ``flush(k)`` feeds cycle k's buffered
    messages in OUTPUT_TOPICS order (driver, estimator, commutation, controller), so the
    first divergence reported does not depend on DDS delivery order. An exact repeat of
    a message already received for a (topic, cycle) is a node's answer to a re-published
    sample and is dropped.
    """

    def __init__(self, plan: VerifyPlan, compared: Sequence[str], decode: Callable[[str, bytes], Any]) -> None:
        self.plan = plan
        self.compared = tuple(compared)
        self.verifier = Verifier({t: plan.outputs[t] for t in self.compared}, decode=decode)
        self._buffer: Dict[int, List[Tuple[str, bytes]]] = {}
        self._got: Dict[Tuple[str, int], bytes] = {}
        self.flushed = plan.first_cycle - 1
        self.received = 0

    def expected(self, cycle: int) -> List[str]:
        """The output topics the recording holds a message of ``cycle`` on (chain order)."""
        return [t for t in OUTPUT_TOPICS if t in self.plan.outputs and cycle in self.plan.outputs[t]]

    def on_output(self, topic: str, cycle: int, data: bytes) -> None:
        if cycle > self.plan.last_cycle or cycle < self.plan.first_cycle:
            return
        key = (topic, cycle)
        prev = self._got.get(key)
        if prev is not None and prev == data:
            return
        self.received += 1
        if prev is None:
            self._got[key] = data
        if cycle <= self.flushed:   # late: after its cycle was compared (an extra or a second message)
            self._feed(topic, cycle, data)
        else:
            self._buffer.setdefault(cycle, []).append((topic, data))

    def missing(self, cycle: int) -> List[str]:
        return [t for t in self.expected(cycle) if (t, cycle) not in self._got]

    def complete(self, cycle: int) -> bool:
        return not self.missing(cycle)

    def _feed(self, topic: str, cycle: int, data: bytes) -> None:
        if topic in self.compared:
            self.verifier.feed(topic, cycle, data)

    def flush(self, cycle: int) -> Optional[Divergence]:
        """Compare cycle ``cycle``; a recorded output not re-produced is a divergence here."""
        slot = sorted(self._buffer.pop(cycle, []), key=lambda td: OUTPUT_TOPICS.index(td[0]))  # stable
        for topic, data in slot:
            self._feed(topic, cycle, data)
            if self.verifier.divergence is not None:
                break
        self.flushed = max(self.flushed, cycle)
        if self.verifier.divergence is None:
            gone = self.missing(cycle)
            if gone:
                self.verifier.divergence = Divergence(gone[0], cycle, "", "a message", MISSING,
                                                      "not re-produced (the fresh graph stopped answering)")
        return self.verifier.divergence

    def finish(self) -> Optional[Divergence]:
        return self.verifier.finish(through_cycle=self.plan.last_cycle)
