"""The sim bridge's pacing: when to step the plant, publish a sample, apply, hold or replace a command.

Plain objects, rclpy-free and clock-free: every method takes the time ``now`` [s] (the
bridge's monotonic clock) as an argument, so they are unit-tested with synthetic times
(``test/test_pacing.py``). The node (``rabbit_sim_bridge.node``) reads the clock, calls
them from its callbacks and its loop, and does what they decide with the Simulator (the
plant) and its publishers.

- :class:`StartGate` -- the start signal (``wait_for_start``) and ``start_delay_s``.
- :class:`LockstepPacer` -- sample k is published; the command answering k steps the
  plant and releases sample k + 1; duplicates and future cycles; re-publication of the
  waiting sample; flow control for the observers that hold the loop (:class:`Observer`:
  the recorder, ``recorder_window_cycles``; the walk monitor, ``monitor_window_cycles``);
  ``max_cycles`` and the stop of a run (``halt``); the stall report (waiting longer than
  ``stall_timeout_s`` for one input).
- :class:`RealtimePacer` -- a tick every period: on-time, late and missing commands, the
  hold/drop policy, ticks skipped after a stall of the loop itself, ticks it served late and
  the misses that followed them, latency, the watchdog.
- :func:`safe_torque` -- the watchdog's safe torque law.

What is counted (the same names in rabbit_msgs/BridgeStatus and the final counters):

- ``duplicates``: a command for a cycle already answered; ignored. Real time: the answers
  to sample 0 (re-published every tick at start-up until answered) are not counted.
- ``republishes``: a sample published again while it waits for its command -- lockstep: the
  waiting sample every ``republish_period_s`` (not while it is held for an observer); real time:
  sample 0 at every tick of the start-up, until it is answered.
- ``late`` (real time): a first answer to a sample received after the *scheduled* time of
  the tick that closes its period (or for a sample older than the current one).
- ``missing`` (real time): a tick at which the period it closes had no on-time command,
  ticks skipped after a stall of the loop included.
- ``latency`` [s]: reception of a command minus the latest publication of the sample it
  answers (lockstep: a re-publication counts; real time: the first publication at its tick),
  for the first answer to every sample, on time or late (real time: samples of the last
  ``history`` cycles only).
- watchdog (real time): ``watchdog_trips`` -- times it tripped; ``cycles_under_watchdog`` --
  periods integrated with the safe torque; ``watchdog_longest`` -- the longest episode, (cycle of
  its first safe period, periods under it, whether commands resumed after it), or None.
- stall (lockstep): ``stalls`` -- times the wait for one input exceeded ``stall_timeout_s``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple

import numpy as np

HOLD, DROP = "hold", "drop"
DAMPING, ZERO = "damping", "zero"

# What a command did (the node acts on it).
STEP = "step"              # apply it and integrate the period now
KEEP = "keep"              # real time: kept as the newest command (held at the next tick if due)
DUPLICATE = "duplicate"    # a cycle already answered: ignored (counted)
FUTURE = "future"          # a cycle not yet published: rejected (the node counts it)
INVALID = "invalid"        # real time: not 4 finite numbers: rejected (the node counts it)
IGNORED = "ignored"        # stopped (max_cycles), or before sample 0: nothing happens

# Watchdog transitions of a tick.
TRIPPED, CLEARED = "tripped", "cleared"

# What a lockstep stall waits for: the command answering the current sample, or the progress of one
# flow-controlled observer (the observers are named by these).
WAIT_COMMAND, WAIT_RECORDER, WAIT_MONITOR = "command", "recorder", "monitor"


def effort_is_valid(effort: Sequence[float]) -> bool:
    """4 finite numbers (what Simulator.apply_command accepts besides the cycle)."""
    try:
        return len(effort) == 4 and all(math.isfinite(float(e)) for e in effort)
    except (TypeError, ValueError):
        return False


def safe_torque(kind: str, joint_rates_radps: Sequence[float], damping_nms_rad: float) -> Tuple[float, ...]:
    """The watchdog's safe torque [N m] for the four actuated joints, before saturation.

    ``damping``: u = -K qdot, K = ``damping_nms_rad`` [N m s/rad], qdot the joint rates
    [rad/s] (order left_hip, left_knee, right_hip, right_knee; a non-finite rate gives 0),
    as the controller's safe command; ``zero``: u = 0. The bridge saturates it at the torque
    limit through the Simulator's command path, as any command.
    """
    if kind == ZERO:
        return (0.0, 0.0, 0.0, 0.0)
    if kind != DAMPING:
        raise ValueError(f"safe_torque: kind must be {DAMPING!r} or {ZERO!r}, got {kind!r}")
    rates = [float(w) for w in joint_rates_radps]
    if len(rates) != 4:
        raise ValueError(f"safe_torque: 4 joint rates expected, got {len(rates)}")
    return tuple(-damping_nms_rad * w if math.isfinite(w) else 0.0 for w in rates)


class Samples:
    """The newest ``size`` values of a figure (a ring); percentiles over them. And, for the bridge's
    status in its loop, :meth:`running_percentile` and :meth:`running_max` over every value since the
    last clear, from a histogram of ``resolution``-wide bins (``bins`` of them; larger values fall in
    the last), kept as they are added.

    Why both: ``np.percentile`` over the ring partitions up to 65 536 values. Once a second in the
    real-time bridge's loop (``status_period_cycles`` 667) that cost 410-500 us with 40 000 values,
    and its first call after start-up 10.5 ms, six ticks skipped in every 60 s bench walk, all at
    cycle 667 (22 Dec, ``realtime_skips``). The histogram answers p50, p99 and max in ~30 us, to one bin
    (a scratch timing with 40 000 values, docs/PERFORMANCE.md "A status that stalled the bridge")."""

    _SHIFT = 8
    _FINE = 1 << _SHIFT   # bins per block of the two-level histogram

    def __init__(self, size: int = 1 << 16, *, resolution: float = 1e-6, bins: int = 1 << 16):
        if bins % self._FINE:
            raise ValueError(f"bins must be a multiple of {self._FINE}, got {bins}")
        self._a = np.zeros(size)
        self.resolution = float(resolution)
        self._last_bin = int(bins) - 1
        self.count = 0   # values added since the last clear (may exceed size)
        self.clear()

    def add(self, x: float) -> None:
        self._a[self.count % len(self._a)] = x
        self.count += 1
        if x > self._max:
            self._max = x
        i = int(x / self.resolution) if x > 0.0 else 0   # (a NaN compares false: bin 0)
        if i > self._last_bin:
            i = self._last_bin
        self._bins[i] += 1
        self._blocks[i >> self._SHIFT] += 1

    def clear(self) -> None:
        self.count = 0
        self._max = -math.inf
        self._bins = [0] * (self._last_bin + 1)
        self._blocks = [0] * ((self._last_bin + 1) // self._FINE)

    def running_percentile(self, q: float) -> float:
        """The q-th percentile of every value since the last clear, to one bin: the upper edge of the bin
        holding the value of rank ceil(q/100 * count) (at least 1); NaN when there are none."""
        n = self.count
        if not n:
            return float("nan")
        rank = max(1, math.ceil(q / 100.0 * n))
        seen = 0
        for b, c in enumerate(self._blocks):
            if seen + c >= rank:
                base = b * self._FINE
                for i in range(base, base + self._FINE):
                    seen += self._bins[i]
                    if seen >= rank:
                        return (i + 1) * self.resolution
            seen += c
        return (self._last_bin + 1) * self.resolution   # not reached: the blocks sum to count

    def running_max(self) -> float:
        """The largest value since the last clear (exact); NaN when there are none."""
        return self._max if self.count else float("nan")

    def values(self) -> np.ndarray:
        return self._a[:min(self.count, len(self._a))]

    def percentile(self, q: float) -> float:
        """The q-th percentile of the kept values; NaN when there are none."""
        v = self.values()
        return float(np.percentile(v, q)) if v.size else float("nan")

    def max(self) -> float:
        v = self.values()
        return float(v.max()) if v.size else float("nan")


class StartGate:
    """Sample 0 goes out once the start signal is in (if waited for) and ``start_delay_s`` [s] has
    passed since (since the first look when no signal is waited for)."""

    def __init__(self, wait_for_start: bool, start_delay_s: float):
        self.signalled = not wait_for_start
        self.start_delay_s = float(start_delay_s)
        self._since: Optional[float] = None

    def signal(self, now: float) -> bool:
        """The start signal arrived at ``now``; True the first time."""
        if self.signalled:
            return False
        self.signalled, self._since = True, now
        return True

    def ready(self, now: float) -> bool:
        if not self.signalled:
            return False
        if self._since is None:
            self._since = now
        return now - self._since >= self.start_delay_s

    def ready_at(self, now: float) -> Optional[float]:
        """When it will be ready (``now`` or later); None while the signal is awaited."""
        if not self.signalled:
            return None
        if self._since is None:
            self._since = now
        return max(now, self._since + self.start_delay_s)


# ---- lockstep ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Stall:
    """The lockstep loop has waited longer than ``stall_timeout_s`` for one input."""

    cycle: int           # the current sample k
    waiting_for: str     # WAIT_COMMAND: the command answering k; else the observer holding k (WAIT_RECORDER, ...)
    since: float         # when the wait began [s, the node's monotonic clock]


@dataclass(frozen=True)
class LockstepCommand:
    """What a lockstep command does."""

    action: str                # STEP, DUPLICATE, FUTURE or IGNORED
    publish: bool = False      # STEP: publish sample k + 1 now (False: held for an observer)
    stopped: bool = False      # STEP: max_cycles reached with this step (publish the final status)
    stall_ended: Optional[Stall] = None   # STEP: the stall this command ended


@dataclass(frozen=True)
class LockstepTimer:
    """What the lockstep timer (every republish_period_s) does."""

    republish: bool = False          # re-publish /clock and the waiting sample
    stall: Optional[Stall] = None    # a stall that began being reported now


_NOTHING_LOCKSTEP = LockstepTimer()


@dataclass
class Observer:
    """A reader the lockstep loop waits for (flow control): it reports how many samples it has
    handled (``progress``); sample k is held while it is more than ``window`` samples behind
    (k - progress > window), until it is back within ``window // 2`` (hysteresis: one hold, not
    one per progress message). A reader that never falls that far behind never holds the loop."""

    name: str               # WAIT_RECORDER, WAIT_MONITOR: what a stall on it waits for
    window: int             # [samples], > 0
    progress: int = 0       # samples it has handled, as it last said
    holding: bool = False   # it holds the current sample now
    holds: int = 0          # times it began holding the loop

    def behind(self, cycle: int) -> int:
        return cycle - self.progress


class LockstepPacer:
    """Lockstep: one cycle per command (module docstring). ``cycle`` is the Simulator's cycle.

    ``windows``: the flow-controlled observers, {name: window [samples]} (a window of 0: that observer
    is off). After the step that makes sample k current, k is held while any of them is more than its
    window behind; each one's progress (:meth:`on_progress`) may release it. A stall while held waits
    for the first observer (in ``windows``' order) still holding, and names it.
    """

    def __init__(self, *, republish_period_s: float, max_cycles: int = 0, windows: Optional[Mapping[str, int]] = None,
                 stall_timeout_s: float = 0.0, gate: Optional[StartGate] = None):
        self.republish_period_s = republish_period_s
        self.max_cycles = max_cycles
        self.observers: Dict[str, Observer] = {name: Observer(name, int(w)) for name, w in (windows or {}).items()
                                               if int(w) > 0}
        self.stall_timeout_s = stall_timeout_s
        self.gate = gate if gate is not None else StartGate(False, 0.0)
        self.cycle = 0
        self.started = self.stopped = False
        self.published_at = 0.0                 # latest (re-)publication of the current sample [s]
        self.waiting_since: Optional[float] = None   # the current wait began [s]
        self.duplicates = self.republishes = self.stalls = 0
        self.stall: Optional[Stall] = None      # the stall now (None: not stalled)
        self.last_stall: Optional[Stall] = None
        self.latency = Samples()                # [s]

    @property
    def held_for(self) -> Optional[str]:
        """The observer the current sample is held for (the first one holding), or None: not held."""
        return next((o.name for o in self.observers.values() if o.holding), None)

    @property
    def held(self) -> bool:
        return any(o.holding for o in self.observers.values())

    def start(self, now: float) -> bool:
        """True once: publish sample 0 now."""
        if self.started or not self.gate.ready(now):
            return False
        self.started = True
        return True

    def on_published(self, now: float) -> None:
        """Sample ``cycle`` went out (first publication) at ``now``: the wait for its command begins."""
        self.published_at = self.waiting_since = now

    def on_command(self, cycle: int, now: float) -> LockstepCommand:
        k = self.cycle
        if cycle < k:
            self.duplicates += 1   # an answer to a re-published sample already applied
            return LockstepCommand(DUPLICATE)
        if cycle > k:
            return LockstepCommand(FUTURE)
        if self.stopped:
            return LockstepCommand(IGNORED)
        self.latency.add(now - self.published_at)
        ended = self._end_stall()
        self.cycle = k + 1
        stopped = bool(self.max_cycles and self.cycle >= self.max_cycles)
        self.stopped = stopped
        for o in self.observers.values():
            if o.behind(self.cycle) > o.window:
                o.holding = True   # flow control: this observer must not fall further behind
                o.holds += 1
        if self.held:
            self.waiting_since = now
            return LockstepCommand(STEP, publish=False, stopped=stopped, stall_ended=ended)
        return LockstepCommand(STEP, publish=True, stopped=stopped, stall_ended=ended)

    def on_progress(self, name: str, done: int, now: float) -> Tuple[bool, Optional[Stall]]:
        """Observer ``name`` has handled ``done`` samples: (publish the held sample now, the stall this
        ended). A stall on this observer ends when it stops holding, even if another one still holds
        the sample: the wait for that one begins now."""
        o = self.observers.get(name)
        if o is None:
            return False, None
        o.progress = int(done)
        if not (o.holding and o.behind(self.cycle) <= o.window // 2):
            return False, None
        o.holding = False
        if not self.held:
            return True, self._end_stall()
        self.waiting_since = now   # still held, for another observer
        if self.stall is not None and self.stall.waiting_for == name:
            return False, self._end_stall()
        return False, None

    def halt(self) -> Optional[Stall]:
        """Stop now (the run is over: topics.SIM_STOP): no sample after the one out goes out -- a held
        one never does, whatever progress comes --, later commands are ignored, no stall is reported
        any more. The stall it ends, if any."""
        self.stopped = True
        for o in self.observers.values():
            o.holding = False
        return self._end_stall()

    def on_timer(self, now: float) -> LockstepTimer:
        """Every republish_period_s: the stall check, then the re-publication of a waiting sample
        (not while it is held for an observer; at most one per half period since the last one)."""
        if not self.started or self.stopped:
            return _NOTHING_LOCKSTEP
        new_stall = None
        held_for = self.held_for
        if self.stall is None and self.stall_timeout_s and self.waiting_since is not None \
                and now - self.waiting_since >= self.stall_timeout_s:
            self.stall = self.last_stall = new_stall = Stall(self.cycle, held_for or WAIT_COMMAND, self.waiting_since)
            self.stalls += 1
        if held_for is not None or now - self.published_at < 0.5 * self.republish_period_s:
            return LockstepTimer(False, new_stall) if new_stall else _NOTHING_LOCKSTEP
        self.republishes += 1
        self.published_at = now
        return LockstepTimer(True, new_stall)

    def _end_stall(self) -> Optional[Stall]:
        ended, self.stall = self.stall, None
        return ended


# ---- real time -----------------------------------------------------------------------------------
WAITING, PREROLL, RUNNING, STOPPED = "waiting", "preroll", "running", "stopped"


@dataclass(frozen=True)
class Tick:
    """What one real-time tick does, in this order."""

    publish_first: bool = False   # publish sample 0 (the start)
    republish: bool = False       # start-up: re-publish sample 0 (sensors only), not yet answered
    step: bool = False            # integrate the period [t_k, t_k+1) now (False: done on the command's arrival)
    command: Any = None           # with step: the command (payload) to apply for cycle k first
    safe: bool = False            # with step: the watchdog's safe torque for this period instead
    watchdog: str = ""            # TRIPPED / CLEARED at this tick, or ""
    stopped: bool = False         # max_cycles reached: publish the final status
    publish: bool = False         # publish sample k + 1 (after the step)


_IDLE = Tick()


SKIPS_KEPT = 50   # RealtimePacer.skips: where the loop's first stalls were (the final counters' realtime_skips)
MISSES_KEPT = 2000   # RealtimePacer.missed: which samples missed (the final counters' realtime_missed_cycles)


class RealtimePacer:
    """Real time: a tick every ``period_s`` of the node's monotonic clock (module docstring).

    Phases: waiting for the start; start-up (sample 0 re-published every tick until its first
    answer; sim time starts there, nothing is counted as missed); running; stopped (max_cycles).
    ``cycle`` is the Simulator's cycle (it advances on an on-time command's arrival or at a tick).

    Watchdog: a tick whose period gets no usable command -- none on time, and no late one to
    hold (``late_commands`` = hold; with drop a late command is never applied, so it does not
    end the silence) -- is silent. After ``watchdog_cycles`` consecutive silent ticks (0 = off)
    the period closed by that tick and every following silent one is integrated with the safe
    torque; the first usable command ends it. Ticks skipped after a stall of the loop itself
    count as missing, not as silent (the plant was not integrated over them).

    The loop's own lateness: a tick served more than ``late_tick_s`` after its scheduled time
    (the node was busy -- in the simulator bridge, a plant step at an impact that outlasted the
    slack after an on-time command) is counted in ``ticks_late``; a deadline missed by the sample
    that tick published (its answer had less than a period) is also counted in
    ``misses_after_late_tick``. With ``ticks_skipped`` that is the part of ``missing`` the loop
    itself caused, not the graph answering it.
    """

    def __init__(self, period_s: float, *, late_commands: str = HOLD, max_cycles: int = 0,
                 watchdog_cycles: int = 0, gate: Optional[StartGate] = None, history: int = 64,
                 late_tick_s: float = 1e-4, command_poll: Tuple[float, float] = (0.0, 0.0)):
        if late_commands not in (HOLD, DROP):
            raise ValueError(f"late_commands must be {HOLD!r} or {DROP!r}, got {late_commands!r}")
        if not 0.0 < late_tick_s < period_s:
            raise ValueError(f"late_tick_s must be in (0, period_s = {period_s}), got {late_tick_s!r}")
        self.period_s = period_s
        self.late_commands = late_commands
        self.max_cycles = max_cycles
        self.watchdog_cycles = watchdog_cycles
        self.gate = gate if gate is not None else StartGate(False, 0.0)
        self.history = history
        self.phase = WAITING
        self.started = False          # sample 0 has gone out (a pacer stopped before it is STOPPED, not started)
        self.cycle = 0
        self.stepped = False          # the current period is integrated; its sample awaits the tick
        self.next_tick = 0.0          # scheduled time of the next tick [s]
        self.deadline = math.inf      # scheduled time of the tick closing the current period [s]
        self.answered = -1            # the newest cycle answered (validly)
        self.pending: Any = None      # the newest command kept (payload), not yet applied
        self.pending_cycle = -1
        self._published = [0.0] * history   # first publication of the last `history` samples [s]
        self._newest_out = 0.0        # when the newest sample went out [s]
        self.command_poll = command_poll   # (from, until) after a sample [s]: poll for its command (poll_window)
        self._first = False           # the next tick is the first of the run (applies the answer to sample 0)
        self.missing = self.late = self.duplicates = 0
        self.republishes = 0          # start-up ticks that re-published sample 0
        self.ticks = 0                # ticks since the first answer, skipped ones included
        self.ticks_skipped = 0        # ticks skipped after a stall of the loop
        self.skips: list = []         # (cycle, ticks skipped) of the first SKIPS_KEPT stalls of the loop
        self.missed: list = []        # the first MISSES_KEPT samples whose answer missed its tick (skips apart)
        self.late_tick_s = late_tick_s
        self.ticks_late = 0           # ticks served more than late_tick_s after their scheduled time
        self.misses_after_late_tick = 0   # misses of a sample whose tick was served late (or after skipped ones)
        self._sample_late = False     # the current sample went out at such a tick
        self.silent_ticks = 0         # consecutive silent ticks (watchdog)
        self.watchdog_active = False
        self.watchdog_trips = 0
        self.cycles_under_watchdog = 0
        self._episode = (0, 0)        # (first safe period's cycle, periods) of the current (or last) episode
        self._longest_cleared: Optional[Tuple[int, int]] = None   # the longest episode that commands ended
        self.latency = Samples()      # [s]

    @property
    def stopped(self) -> bool:
        return self.phase == STOPPED

    @property
    def watchdog_longest(self) -> Optional[Tuple[int, int, bool]]:
        """The longest watchdog episode: (cycle of its first safe period, periods under it, whether commands
        resumed after it); the one still running if it is as long as any before; None if it never tripped."""
        best = self._longest_cleared
        if self.watchdog_active and (best is None or self._episode[1] >= best[1]):
            return (*self._episode, False)
        return None if best is None else (*best, True)

    @property
    def current(self) -> int:
        """The newest sample published (the one a command can answer)."""
        return self.cycle - 1 if self.stepped else self.cycle

    def next_tick_at(self, now: float) -> float:
        """Until when the node serves its executor before calling :meth:`on_tick`."""
        if self.phase == WAITING:
            at = self.gate.ready_at(now)
            return min(now + 0.02, at) if at is not None else now + 0.02
        if self.phase == STOPPED:
            return now + 0.1
        return self.next_tick

    def on_published(self, cycle: int, now: float) -> None:
        """Sample ``cycle`` went out at its tick at ``now`` (latency reference)."""
        self._published[cycle % self.history] = self._newest_out = now

    def poll_window(self) -> Tuple[float, float]:
        """(from, until) [s]: while :meth:`command_in` is false in it, the node polls its executor for the
        command instead of blocking (``command_poll`` after the newest sample went out; (0, 0) = never)."""
        lo, hi = self.command_poll
        if hi <= 0.0:
            return 0.0, 0.0
        return self._newest_out + lo, self._newest_out + hi

    def command_in(self) -> bool:
        """The current period has its on-time command, or none will come (the watchdog has tripped):
        nothing to poll for."""
        return self.stepped or self.watchdog_active

    def on_command(self, cycle: int, now: float, payload: Any = None, valid: bool = True) -> str:
        """A command answering sample ``cycle`` received at ``now``; ``valid``: 4 finite numbers."""
        if self.phase in (WAITING, STOPPED):
            return IGNORED
        cur = self.current
        if cycle > cur:
            return FUTURE
        if not valid:
            return INVALID
        if cycle <= self.answered:
            if cycle != 0:   # sample 0 alone is re-published (at start-up): its repeated answers are expected
                self.duplicates += 1
            return DUPLICATE
        self.answered = cycle
        running = self.phase == RUNNING
        late = cycle < cur or (running and now > self.deadline)
        if cur - self.history < cycle:
            self.latency.add(now - self._published[cycle % self.history])
        if late:
            self.late += 1
        if running and cycle == self.cycle and not late and not self.stepped:
            # on time: [t_k, t_k+1) is integrated now; sample k + 1 goes out at its tick
            self.pending, self.pending_cycle = None, -1
            self.stepped = True
            self.cycle += 1
            return STEP
        self.pending, self.pending_cycle = payload, cycle
        return KEEP

    def on_tick(self, now: float) -> Tick:
        """The tick due at :meth:`next_tick_at`, served at ``now``."""
        if self.phase == WAITING:
            if not self.gate.ready(now):
                return _IDLE
            self.phase, self.started = PREROLL, True
            self.next_tick = now + self.period_s
            return Tick(publish_first=True)
        if self.phase == STOPPED:
            return _IDLE
        if self.phase == PREROLL:
            if self.pending_cycle != 0:
                self.next_tick += self.period_s
                self.republishes += 1
                return Tick(republish=True)
            # sample 0 answered: sim time starts; the start-up's answers measured the start-up, not the loop
            self.latency.clear()
            self.late = 0
            self.phase, self._first, self.next_tick = RUNNING, True, now
            self._sample_late = False
        period = self.period_s
        scheduled = self.next_tick
        lag = now - scheduled
        late_tick = lag > self.late_tick_s   # (skipped ticks below: lag > period > late_tick_s, late too)
        if lag > period:   # the loop was held up (machine stalled): skip the ticks it could not serve
            skipped = int(lag // period)
            self.missing += skipped
            self.ticks += skipped
            self.ticks_skipped += skipped
            if len(self.skips) < SKIPS_KEPT:
                self.skips.append((self.cycle, skipped))
            scheduled += skipped * period
        command, usable, step = None, True, not self.stepped
        if step:
            command, self.pending, self.pending_cycle = self.pending, None, -1
            if not self._first:   # the first tick applies the answer to sample 0, received while it was held
                self.missing += 1   # no answer to sample k before the tick: a deadline miss
                if len(self.missed) < MISSES_KEPT:
                    self.missed.append(self.cycle)
                if self._sample_late:
                    self.misses_after_late_tick += 1
                if command is not None and self.late_commands == DROP:
                    command = None
                usable = command is not None
            self.cycle += 1
        watchdog, safe = "", False
        if usable:
            self.silent_ticks = 0
            if self.watchdog_active:
                self.watchdog_active, watchdog = False, CLEARED
                if self._longest_cleared is None or self._episode[1] >= self._longest_cleared[1]:
                    self._longest_cleared = self._episode
        else:
            self.silent_ticks += 1
            if self.watchdog_cycles and self.silent_ticks >= self.watchdog_cycles:
                if not self.watchdog_active:
                    self.watchdog_active, watchdog = True, TRIPPED
                    self.watchdog_trips += 1
                    self._episode = (self.cycle - 1, 0)   # the period just closed gets the safe torque
                safe = True
                self.cycles_under_watchdog += 1
                self._episode = (self._episode[0], self._episode[1] + 1)
        self._first = self.stepped = False
        if late_tick:
            self.ticks_late += 1
        self._sample_late = late_tick
        stopped = bool(self.max_cycles and self.cycle >= self.max_cycles)
        if stopped:
            self.phase = STOPPED
        self.ticks += 1
        self.next_tick = self.deadline = scheduled + period
        return Tick(step=step, command=command, safe=safe, watchdog=watchdog, stopped=stopped, publish=True)
