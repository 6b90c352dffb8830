"""Bounded cycle windows: what cycle a node accepts next (rclpy-free core, plus a node supervisor).

Every control node acts on sensor cycles in order. A message whose ``cycle`` is far from
what the node expects -- a foreign publisher, a replay on the wrong domain, a corrupted
field, a fuzzer -- must not move the node's notion of "now": accepted, it would make the
node drop every real sample after it (the driver's and estimator's cores refuse cycles not
after the last), freeze a join (CycleJoin ignores cycles already fired) or freeze the
estimator's stance leg. ``CycleWindow`` decides, per message, before the core sees it:

- ``now`` = the last cycle the node acted on (None before the first);
- the next cycle (``now + 1``) is always accepted; ``now`` itself is a re-publication;
- lockstep (every sample reaches every node, in order): a cycle further ahead is accepted
  only when the graph's clock (sim time, the bridge's /clock) confirms it is not ahead of
  the loop (``<= clock cycle + 1``); real time (samples may be lost): anything in
  ``now + 1 .. now + W`` without asking the clock (a node's clock is the stamp of the newest
  sample it acted on, behind any gap), or further when the clock confirms it or after a run of
  ``resync`` consecutive cycles (a long stall of the graph: 22 Dec, a processes walk whose nodes
  dropped every sample for 0.3 s after one and fell);
- anything behind ``now`` is rejected (late, in real time: counted without a warning);
- the first cycle: 0, or within W of the clock's cycle when the clock runs; in lockstep
  without a clock, < W; in real time without a clock, any (and a run of ``resync``
  consecutive cycles re-anchors the window, so a wild first message cannot lock the node).

Rejections are counted and reported by the node (topic, field, cycle, why); the window
itself never changes on a rejected message.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Dict, Optional, Sequence

from rabbit_runtime.settings import NodeSpec, setting, validate_config

DEFAULT_WINDOW = 64   # cycles (96 ms at 1.5 ms): a real-time node may lose that many samples and still follow
UINT64_MAX = 2 ** 64 - 1


@dataclass(frozen=True)
class CycleWindowConfig:
    """The accepted-cycle window of a control node (rabbit_runtime.window)."""

    cycle_window: int = setting(DEFAULT_WINDOW, "cycles", "accept an input cycle only within this many cycles after "
                                "the last one acted on (the first: 0 or within this of the clock's cycle); others "
                                "are rejected, counted and reported", lo=1, hi=1_000_000, integer=True)

    def __post_init__(self) -> None:
        validate_config(self)


def with_window(spec: NodeSpec) -> NodeSpec:
    """``spec`` plus the window parameter (a node shell's SPEC)."""
    if any(cls is CycleWindowConfig for cls, _ in spec.configs):
        return spec
    return NodeSpec(spec.node, (*spec.configs, (CycleWindowConfig, "")))


ACCEPT, DUPLICATE, LATE, REJECT = "accept", "duplicate", "late", "reject"


class CycleWindow:
    """The window of cycles a node accepts (see the module's text)."""

    def __init__(self, width: int = DEFAULT_WINDOW, *, lockstep: bool = True,
                 clock_cycle: Optional[Callable[[], Optional[int]]] = None, resync: int = 3):
        self.width = int(width)
        self.lockstep = lockstep
        self.clock_cycle = clock_cycle or (lambda: None)
        self.resync = resync
        self.now: Optional[int] = None
        self._run_last: Optional[int] = None
        self._run_len = 0

    def classify(self, cycle: int) -> tuple:
        """(verdict, why): ACCEPT, DUPLICATE (== now), LATE (behind, real time, within W) or REJECT."""
        c = int(cycle)
        now, w = self.now, self.width
        if now is not None:
            if c == now + 1:
                return ACCEPT, ""
            if c == now:
                return DUPLICATE, ""
            if c < now:
                if not self.lockstep and now - c <= w:
                    return LATE, f"behind the last cycle acted on ({now})"
                return REJECT, f"behind the last cycle acted on ({now})"
        if now is not None and not self.lockstep and now + 1 < c <= now + w:
            # real time, samples lost: within the window without asking the clock. The node's clock is
            # the stamp of the newest sample it acted on (lean.SampleClock), i.e. behind any gap, so
            # asking it would reject every real sample after a gap as "ahead of the loop" (and each
            # request subscribes /clock for a while); the window bounds what a foreign cycle can do
            return ACCEPT, ""
        ref = self.clock_cycle()
        if now is None:
            if c == 0:
                return ACCEPT, ""
            if ref is not None:
                if abs(c - ref) <= w:
                    return ACCEPT, ""
                return REJECT, f"first cycle not within {w} of the clock's cycle {ref}"
            if self.lockstep:
                if c < w:
                    return ACCEPT, ""
                return REJECT, f"first cycle must be 0 (or < {w}, or within {w} of the clock's cycle; no clock yet)"
            return self._resync_or(c, ACCEPT, "")
        # ahead of now + 1 (real time: beyond the window, a long stall)
        if ref is not None:
            if c <= ref + (0 if self.lockstep else 1):
                return ACCEPT, ""
            why = f"ahead of the loop (last acted on {now}, clock at cycle {ref})"
            # real time: the node's clock is its own newest sample (lean.SampleClock), which cannot confirm a
            # gap longer than the window (a stall of the graph); a run of ``resync`` consecutive cycles
            # re-anchors it, as without a clock, while a lone stray cycle is still refused
            return (REJECT, why) if self.lockstep else self._resync_or(c, REJECT, why)
        if self.lockstep:
            return REJECT, f"ahead of the loop (expected {now + 1}; no clock to confirm a gap)"
        return self._resync_or(c, REJECT, f"outside the window {now + 1}..{now + w}")

    def _resync_or(self, c: int, verdict: str, why: str) -> tuple:
        """Real time without a clock: ``resync`` consecutive cycles re-anchor the window."""
        if self.now is None and verdict == ACCEPT:
            return ACCEPT, ""
        if self._run_last is not None and c == self._run_last + 1:
            self._run_len += 1
        else:
            self._run_len = 1
        self._run_last = c
        if self._run_len >= self.resync:
            return ACCEPT, ""
        return verdict, why

    def advance(self, cycle: int) -> None:
        """The node acted on ``cycle``: it is "now"."""
        self.now = int(cycle)
        self._run_last, self._run_len = None, 0


def field_path(topic: str, field: str) -> str:
    return f"{topic} {field}"


class Supervisor:
    """A node's supervision: cycle windows with reporting, starved joins, foreign publishers.

    ``node``: a RabbitNode (its ``diag``, ``lockstep``, clock). ``owned``: the control topics
    this node subscribes to that exactly one process of the graph publishes; in lockstep a
    second publisher is reported (checked once a second of wall time, like ``starved``).
    ``starved``: callables returning None or why the node is waiting (checked on the same timer;
    reported when nothing was acted on since the previous check).
    """

    def __init__(self, node, width: int, *, owned: Sequence[str] = (), check_period_s: float = 1.0):
        self.node = node
        self.window = CycleWindow(width, lockstep=node.lockstep, clock_cycle=self._clock_cycle)
        self.owned = tuple(owned)
        self.starved_checks: list = []
        self.rejected = 0
        self.last_rejection = ""
        self._sim_time = bool(node.get_parameter("use_sim_time").value)
        self._acted_at_check: Optional[int] = None
        self._rejected_at_check = 0
        self._foreign: Dict[str, int] = {}
        self.starved_reason = ""
        self._names: Dict[str, str] = {}
        from rclpy.clock import Clock, ClockType
        self._timer = node.create_timer(check_period_s, self.check, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def name(self, topic: str) -> str:
        """``topic`` as the node resolves it (its namespace and remapping applied): the name reports give."""
        got = self._names.get(topic)
        if got is None:
            resolve = getattr(self.node, "resolve_topic_name", None)
            got = self._names[topic] = resolve(topic) if resolve is not None else topic
        return got

    def _clock_cycle(self) -> Optional[int]:
        if not self._sim_time:
            return None
        ns = self.node.get_clock().now().nanoseconds
        if ns <= 0:
            return None
        return self.node.cycles.cycle_of_ns(ns)

    def admit(self, topic: str, field: str, cycle, *, offset: int = 0) -> str:
        """The window's verdict on ``cycle`` (of ``topic``'s ``field``); a rejection is counted and reported.

        ``offset``: the input of cycle c serves the node's cycle c + offset (the estimator's phase: 1).
        """
        try:
            c = int(cycle)
        except (TypeError, ValueError, OverflowError):
            c = None
        if c is None or c < 0 or c > UINT64_MAX:
            self.reject(topic, field, cycle, "not a cycle number (0 .. 2**64-1)")
            return REJECT
        verdict, why = self.window.classify(c + offset)
        if verdict == REJECT:
            self.reject(topic, field, c, why)
        elif verdict == LATE:
            self.node.diag.count(f"late:{self.name(topic)}")
        return verdict

    def take(self, topic: str, field: str, cycle) -> bool:
        """A single-input node: admit ``cycle`` and, if accepted, make it "now" (before the core runs: a
        sample the core refuses still consumes its cycle, so the next one is in the window)."""
        w = self.window
        if w.now is not None and cycle == w.now + 1:
            w.now = cycle
            return True
        if self.admit(topic, field, cycle) == ACCEPT:
            w.advance(cycle)
            return True
        return False

    def reject(self, topic: str, field: str, cycle, why: str) -> None:
        self.rejected += 1
        name = self.name(topic)
        self.last_rejection = f"{name} {field}={cycle}: {why}; dropped"
        self.node.diag.count("rejected_cycles")
        self.node.diag.error(f"rejected:{name}", self.last_rejection)

    def acted(self, cycle: int) -> None:
        self.window.advance(cycle)

    def check(self) -> None:
        """Once a second (wall clock): starved inputs, foreign publishers; publish diagnostics if either."""
        report = False
        now = self.window.now
        stalled = now == self._acted_at_check
        if stalled:
            for check in self.starved_checks:
                why = check()
                if why:
                    self.starved_reason = why
                    self.node.diag.error("starved", f"{self.node.get_name()} is starved: {why}")
                    report = True
                    break
        self._acted_at_check = now
        if self.node.lockstep:
            for topic in self.owned:
                n = self.node.count_publishers(topic)
                if n > 1 and self._foreign.get(topic) != n:
                    self.node.diag.error("foreign_publishers", f"{self.name(topic)}: {n} publishers, the graph owns it with one "
                                         "(a foreign publisher on a control topic; lockstep results are no longer "
                                         "those of the graph)")
                    report = True
                self._foreign[topic] = n
        new_rejections = self.rejected != self._rejected_at_check
        self._rejected_at_check = self.rejected
        if report or (new_rejections and stalled):   # no cycle callback is publishing them
            self.node.diag.publish(extra={"cycle": now if now is not None else "none",
                                          "starved": self.starved_reason or "no"})
