"""Node `sim_bridge`: RABBIT and its dSPACE board, simulated, on the graph's hardware topics.

    ros2 run rabbit_sim_bridge sim_bridge                        # lockstep (default)
    ros2 run rabbit_sim_bridge sim_bridge --ros-args -p mode:=realtime
    ros2 run rabbit_sim_bridge sim_bridge --help             # every parameter: type, unit, default, range

Publishes /rabbit/hw/sensors (RawSensors of cycle k), /clock (k * 1.5 ms), the ground
truth /rabbit/sim/joint_states and /rabbit/sim/plant, and /rabbit/sim/status; takes
/rabbit/hw/command (MotorCommand answering cycle k) and /rabbit/sim/push.

This module is the shell: subscriptions, publishers and the executor loop. When to step
the plant, publish, apply, hold or replace a command is decided by the clock-free pacers
of rabbit_sim_bridge.pacing (LockstepPacer, RealtimePacer: what is counted is defined
there); the plant is rabbit_sim_bridge.Simulator.

Lockstep: sample k is published, the bridge waits for the command answering k,
integrates 1.5 ms with it, publishes k + 1. Sim time advances exactly 1.5 ms a cycle,
whatever the machine. While it waits, sample k is re-published every
``republish_period_s`` of wall time, so a node that joins late cannot deadlock the loop.
Waiting longer than ``stall_timeout_s`` for one input is a stall: reported once, with the
input (the command answering k on /rabbit/hw/command, or the progress of the observer sample k
is held for) and the nodes publishing it, on /rabbit/sim/status (``stalled``, ``stall_reason``),
/diagnostics (an error), the log and the final counters; it ends when the input comes.

Lockstep flow control: the observers of config.FLOW_CONTROLLED -- the recorder
(``recorder_window_cycles``, /rabbit/recorder/progress) and `rabbit walk`'s monitor
(``monitor_window_cycles``, /rabbit/monitor/progress) -- say how many samples they have handled;
sample k is held (integrated, not published) while any of them with a window is more than its
window behind (pacing.LockstepPacer). Holding only delays: the command streams are those of a
run without it. Real time never holds. A message on /rabbit/sim/stop (topics.SIM_STOP: `rabbit
walk` has decided the walk is over) stops a lockstep bridge where it is: no further sample, a held
one included; it stays up, so what it published still reaches its readers, until it is stopped.

Real time: a tick every 1.5 ms of the monotonic clock; sample k + 1 is published at tick
k + 1. The command answering sample k is applied to the period [t_k, t_k+1) if it arrives
before tick k + 1 -- the period is integrated as soon as it arrives, so the sample is ready
at its tick and the graph has the whole period; otherwise the period counts as missing (a
deadline miss) and the newest command received is held (zero-order hold, as the board's
DACs hold the last value written: with ``late_commands`` = hold; with = drop, only on-time
commands are ever applied); a command arriving after its tick counts as late. Latency =
command reception - publication of the sample it answers, both on the bridge's monotonic
clock, for every first answer to a sample, on time or late. The loop is single-threaded:
between ticks the node serves its own executor (``spin_once`` with a timeout up to
``spin_margin_s`` before the tick, then non-blocking polls until the tick; with
``command_poll_s`` > 0 it also polls from ``command_poll_from_s`` to ``command_poll_s`` after each
sample until the command answering it is in, as `rabbit walk` has it do in composed real time:
docs/PERFORMANCE.md, "The bridge polls for its command (composed)") -- no tick thread competing
with the executor for the GIL (docs/PERFORMANCE.md, "What was changed for the hot path, and what
each change measured", item 4). The node drives the executor it is given (``drive``).

Real-time watchdog: after ``watchdog_cycles`` consecutive ticks without a usable command
(none on time, no late one to hold), every period gets the safe torque until a command is
applied again: ``watchdog_torque`` = damping, u = -K qdot on the four joints with K =
``watchdog_damping_nms_rad`` and qdot the plant's joint rates at the period's start,
saturated at the torque limit (counted in efforts_saturated, not in commands_applied); or
zero. A trip is logged, reported on /diagnostics (an error naming the nodes publishing
/rabbit/hw/command) and counted (``watchdog_trips``, ``cycles_under_watchdog``).

A rejected command (NaN/Inf, wrong length, a future cycle) is counted and reported on
/diagnostics and /rabbit/sim/status; the previous command stays held for that period,
as the board's DACs would hold it.
"""
from __future__ import annotations

import time
from typing import Optional

from rabbit_msgs.msg import BridgeStatus, MotorCommand, PlantState, Push, RawSensors
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from rabbit_description.errors import ParameterError
from rabbit_runtime import topics, trace
from rabbit_runtime.executor import run_node, serve_until
from rabbit_runtime.lean import as_record, codec_of
from rabbit_runtime.node import RabbitNode
from rabbit_runtime.qos import command_qos, latched_qos
from rabbit_sim_bridge import pacing
from rabbit_sim_bridge.config import CONTACT_SETS, FLOW_CONTROLLED, SIM_BRIDGE, BridgeConfig, PlantModelConfig
from rabbit_sim_bridge.io.sensors import SensorConfig
from rabbit_sim_bridge.pacing import LockstepPacer, RealtimePacer, Samples, StartGate, Stall
from rabbit_sim_bridge.plant.config import PlantConfig
from rabbit_sim_bridge.simulator import InitialState, SimConfig, Simulator

_ERROR = 2  # diagnostic_msgs/DiagnosticStatus.ERROR


class SimBridgeNode(RabbitNode):
    SPEC = SIM_BRIDGE

    def __init__(self, **kwargs):
        super().__init__(self.SPEC, **kwargs)
        cfg: BridgeConfig = self.config(BridgeConfig)
        self.cfg = cfg
        self.mode = self.common.mode
        self.final_status_file = cfg.final_status_file
        self.status_every = cfg.status_period_cycles
        plant_params = self.config(PlantModelConfig).apply(self.robot_parameters)
        sim_config = SimConfig(period_s=self.cycles.period_s, seed=cfg.seed, plant=self.config(PlantConfig),
                               sensors=self.config(SensorConfig))
        self.sim = Simulator(sim_config, plant_params)
        if trace.ON:   # RABBIT_TRACE_DIR: the plant steps as events (the publications: lean.RecordPublisher)
            self.sim.step = trace.spanned(self.sim.step, "plant", trace.PLANT_START, trace.PLANT_END)
        self.sim.reset(self._initial_state(cfg))
        self.push_at_cycle = self.cycles.cycle_at_s(cfg.push_at_s) if cfg.push_at_s is not None else -1
        self.push_force = (cfg.push_force_x_n, cfg.push_force_z_n)
        self.push_duration = cfg.push_duration_s

        gate = StartGate(cfg.wait_for_start, cfg.start_delay_s)
        self.gate = gate
        self.lock: Optional[LockstepPacer] = None
        self.rt: Optional[RealtimePacer] = None
        if self.mode == "realtime":
            self.rt = RealtimePacer(self.sim.config.period_s, late_commands=cfg.late_commands,
                                    max_cycles=cfg.max_cycles, watchdog_cycles=cfg.watchdog_cycles, gate=gate,
                                    command_poll=(cfg.command_poll_from_s, cfg.command_poll_s))
        else:
            self.lock = LockstepPacer(republish_period_s=cfg.republish_period_s, max_cycles=cfg.max_cycles,
                                      windows={o.name: getattr(cfg, o.window_parameter) for o in FLOW_CONTROLLED},
                                      stall_timeout_s=cfg.stall_timeout_s, gate=gate)
            from std_msgs.msg import Empty, UInt64
            for o in FLOW_CONTROLLED:
                if o.name in self.lock.observers:
                    self.create_subscription(UInt64, o.topic, lambda m, name=o.name: self._on_progress(name, m), 10)
            self.create_subscription(Empty, topics.SIM_STOP, self._on_stop, command_qos())
        self.stall_reason = ""          # lockstep: the current (or last) stall, in words
        self._stall_publishers: list = []
        self._last_published = -1       # the newest sample published
        if cfg.wait_for_start:
            from std_msgs.msg import Empty
            self.create_subscription(Empty, topics.SIM_START, self._on_start_signal, latched_qos())

        # the lean hot path (rabbit_runtime.lean): sample, clock, truth and plant go out as codec-encoded
        # CDR bytes, the command comes in raw and is decoded by the codec (same types on the wire)
        self.pub_sensors = self.advertise_records(RawSensors, topics.HW_SENSORS)
        self.pub_clock = self.advertise_records(Clock, topics.CLOCK)
        self.pub_truth = self.advertise_records(JointState, topics.SIM_JOINT_STATES)
        self.pub_plant = self.advertise_records(PlantState, topics.SIM_PLANT)
        self.pub_status = self.create_publisher(BridgeStatus, topics.SIM_STATUS, latched_qos())
        self._cmd_codec = codec_of(MotorCommand)
        self.subscribe_records(MotorCommand, topics.HW_COMMAND, self.on_command)
        self._enc_sensors = codec_of(RawSensors).encode
        self._enc_clock = codec_of(Clock).encode
        self._JS, self._PS = codec_of(JointState).Record, codec_of(PlantState).Record
        self._names = codec_of(JointState).defaults().name
        self.create_subscription(Push, topics.SIM_PUSH, self.on_push, command_qos())

        self._sensors = self._clock_msg = b""   # the current sample's bytes (re-published as they are)
        self._status = BridgeStatus(mode=self.mode)
        self.step_us = Samples(resolution=1.0)   # [us]: 1 us bins
        self.spin_margin_s = cfg.spin_margin_s
        self.drives_executor = self.mode == "realtime"  # spin_nodes hands this node its executor (drive)
        if self.lock is not None:
            self.create_timer(cfg.republish_period_s, self._on_lockstep_timer)
            self._start_timer = self.create_timer(0.02, self._start_when_ready)

    # ---- set-up ---------------------------------------------------------------------------
    def _initial_state(self, cfg: BridgeConfig) -> Optional[InitialState]:
        if cfg.initial_q is None:
            if cfg.initial_v is not None:
                raise ParameterError("node 'sim_bridge': parameter 'initial_v' needs 'initial_q' too")
            return None  # the simulator's standing default
        v = cfg.initial_v if cfg.initial_v is not None else (0.0,) * 7
        return InitialState(tuple(cfg.initial_q), tuple(v), CONTACT_SETS[cfg.initial_contact])

    def _on_start_signal(self, _msg) -> None:
        if self.gate.signal(time.monotonic()):
            self.get_logger().info("start signal received")

    def _start_when_ready(self) -> None:
        if not self.lock.start(time.monotonic()):
            return
        self._start_timer.cancel()
        self._publish_sample()

    # ---- counters -------------------------------------------------------------------------
    @property
    def _pacer(self):
        return self.rt if self.rt is not None else self.lock

    @property
    def duplicates(self) -> int:
        return self._pacer.duplicates

    @property
    def republishes(self) -> int:
        return self._pacer.republishes   # lockstep's waiting samples, real time's sample 0 at start-up

    @property
    def late(self) -> int:
        return self.rt.late if self.rt is not None else 0

    @property
    def missing(self) -> int:
        return self.rt.missing if self.rt is not None else 0

    @property
    def ticks(self) -> int:
        return self.rt.ticks if self.rt is not None else 0

    def _watchdog(self) -> tuple:
        """(trips, periods under the watchdog, active now)."""
        rt = self.rt
        return (rt.watchdog_trips, rt.cycles_under_watchdog, rt.watchdog_active) if rt is not None else (0, 0, False)

    def _watchdog_longest(self) -> Optional[dict]:
        """The longest watchdog episode: its first safe period's cycle, its periods, whether commands
        resumed after it (pacing.RealtimePacer.watchdog_longest); None if it never tripped."""
        best = self.rt.watchdog_longest if self.rt is not None else None
        return None if best is None else {"cycle": best[0], "periods": best[1], "cleared": best[2]}

    def _stall(self) -> tuple:
        """(stalls, stalled now)."""
        lock = self.lock
        return (lock.stalls, lock.stall is not None) if lock is not None else (0, False)

    # ---- publishing -----------------------------------------------------------------------
    def _publish_sample(self) -> None:
        sim = self.sim
        k = sim.cycle
        if k == self.push_at_cycle:
            sim.push(self.push_force, self.push_duration)
        r = sim.read_sensors()
        sec, nsec = self.cycles.time(k)
        self._sensors = s = self._enc_sensors(sec, nsec, "", k, r.joint_counts, r.motor_counts, r.torso_counts,
                                              r.boom_surge_counts, r.boom_pitch_counts, r.contact)
        self._clock_msg = c = self._enc_clock(sec, nsec)
        # /clock only to a matched reader: the control nodes' clocks follow the samples' stamps
        # (rabbit_runtime.lean.SampleClock) and read /clock only when a cycle window asks for it
        clock_read = self.pub_clock.get_subscription_count()
        # sample k is out once its sensor message is handed to the middleware: counted there, before the
        # clock and the truth, so a shutdown under a later call (SIGTERM: rcl's "context is invalid")
        # leaves the count what a recording can hold (final_status)
        if self.rt is not None:  # the sample first: the graph's deadline runs from it, nothing there reads the clock
            self.rt.on_published(k, time.monotonic())
            self.pub_sensors.publish_bytes(s)
            self._last_published = k
            if clock_read:
                self.pub_clock.publish_bytes(c)
        else:  # lockstep: /clock k before sample k, so a clock that reads /clock reads t_k when sample k arrives
            if clock_read:
                self.pub_clock.publish_bytes(c)
            self.lock.on_published(time.monotonic())
            self.pub_sensors.publish_bytes(s)
            self._last_published = k
        self._publish_truth(k, sec, nsec)
        if k % self.status_every == 0:
            self.publish_status()

    def _publish_truth(self, k: int, sec: int, nsec: int) -> None:
        # The ground truth is for observers (monitor, recorder, tests): with none matched, neither the
        # truth nor the two messages are computed -- nobody could tell; the joint states alone (the walk
        # monitor's) need no energies (a mass matrix): Simulator.joint_truth, the same numbers.
        to_truth, to_plant = self.pub_truth.get_subscription_count(), self.pub_plant.get_subscription_count()
        t = self.sim.truth() if to_plant else None   # computed once; joint_truth then reads it
        if to_truth:
            q, v, applied = self.sim.joint_truth()
            self.pub_truth.publish(self._JS(sec, nsec, "", self._names, q, v, (0.0, 0.0, 0.0, *applied)))
        if t is not None:
            self.pub_plant.publish(self._PS(sec, nsec, "", k, t.in_contact, t.normal_force, t.tangential_force,
                                            t.kinetic_energy, t.potential_energy, t.applied_effort, t.events))

    def publish_status(self) -> None:
        st, c = self._status, self.sim.counters
        self.cycles.set_stamp(st.header, self.sim.cycle)
        st.cycle = self.sim.cycle
        st.commands_applied, st.commands_rejected, st.efforts_saturated = c.applied, c.rejected, c.saturated
        st.commands_duplicate, st.commands_late, st.commands_missing = self.duplicates, self.late, self.missing
        st.sensor_republishes = self.republishes
        lat = self._pacer.latency
        # in the loop: the running histograms (pacing.Samples), not np.percentile over the ring (0.5 ms a
        # status, 10 ms the first); the final counters take the exact percentiles, after the loop
        if lat.count:
            st.latency_p50_ms, st.latency_p99_ms = lat.running_percentile(50) * 1e3, lat.running_percentile(99) * 1e3
            st.latency_max_ms = lat.running_max() * 1e3
        if self.step_us.count:
            st.step_time_p99_us = self.step_us.running_percentile(99)
        st.last_error = c.last_error
        st.watchdog_trips, st.cycles_under_watchdog, st.watchdog_active = self._watchdog()
        st.stalls, st.stalled = self._stall()
        st.stall_reason = self.stall_reason if st.stalled else ""
        self.pub_status.publish(st)
        extra = {"cycle": st.cycle, "applied": c.applied, "rejected": c.rejected, "late": self.late,
                 "missing": self.missing}
        if self.rt is not None:
            extra.update(watchdog_trips=st.watchdog_trips, cycles_under_watchdog=st.cycles_under_watchdog,
                         watchdog_active=st.watchdog_active)
        else:
            extra.update(stalls=st.stalls, stalled=st.stalled)
            if st.stalled:
                extra["stall_reason"] = self.stall_reason
        self.diag.publish(st.header.stamp, extra)

    def _step_plant(self) -> None:
        t0 = time.perf_counter()
        self.sim.step()
        self.step_us.add((time.perf_counter() - t0) * 1e6)

    # ---- commands -------------------------------------------------------------------------
    def on_command(self, msg) -> None:
        """A MotorCommand: a codec record (the raw subscription) or a message object (tools, tests)."""
        received_at = time.monotonic()
        if type(msg) is not self._cmd_codec.Record:
            msg = as_record(self._cmd_codec, msg)
        if self.rt is not None:
            self._on_realtime_command(msg, received_at)
            return
        d = self.lock.on_command(int(msg.cycle), received_at)
        action = d.action
        if action == pacing.STEP:
            self._apply(msg.cycle, msg.effort)
            self._step_plant()
            if d.stopped:
                self.publish_status()
            if d.stall_ended is not None:
                self._stall_over(d.stall_ended, received_at)
            if d.publish:
                self._publish_sample()
        elif action == pacing.FUTURE:
            self._reject(f"{self.name_of(topics.HW_COMMAND)}: cycle {msg.cycle} is ahead of the current sample {self.sim.cycle}; "
                         f"ignored")

    def _on_realtime_command(self, msg: MotorCommand, received_at: float) -> None:
        c = int(msg.cycle)
        action = self.rt.on_command(c, received_at, msg, pacing.effort_is_valid(msg.effort))
        if action == pacing.STEP:  # on time: integrate [t_k, t_k+1) now; sample k + 1 goes out at its tick
            self._apply(msg.cycle, msg.effort)
            self._step_plant()
        elif action == pacing.FUTURE:
            self._reject(f"{self.name_of(topics.HW_COMMAND)}: cycle {c} is ahead of the newest sample {self.rt.current}; ignored")
        elif action == pacing.INVALID:
            self._reject(f"{self.name_of(topics.HW_COMMAND)}: command for cycle {c}: effort {list(msg.effort)} is not 4 finite "
                         f"numbers; previous command held")

    def _reject(self, reason: str) -> None:
        c = self.sim.counters
        c.rejected += 1
        c.last_error = reason
        self.diag.error("commands_rejected", reason)

    def _apply(self, cycle: int, effort) -> None:
        """Hold ``effort`` for the period of sample ``cycle`` (Simulator.apply_command); a rejection reported."""
        check = self.sim.apply_command(int(cycle), effort)
        if not check.accepted:
            self.diag.error("commands_rejected", f"{self.name_of(topics.HW_COMMAND)}: {check.reason}; previous command held")

    def _on_progress(self, observer: str, msg) -> None:
        """Flow-controlled ``observer`` has handled ``msg.data`` samples: end a stall on it, release a held sample."""
        now = time.monotonic()
        release, ended = self.lock.on_progress(observer, int(msg.data), now)
        if ended is not None:
            self._stall_over(ended, now)
        if release:
            self._publish_sample()

    def _on_stop(self, _msg) -> None:
        """Lockstep: the run is over (`rabbit walk` decided it): step no further, publish nothing more."""
        if self.lock.stopped:
            return
        ended = self.lock.halt()
        if ended is not None:
            self._stall_over(ended, time.monotonic())
        self.get_logger().info(f"stopped by {self.name_of(topics.SIM_STOP)} at cycle {self.sim.cycle}: "
                               f"{self._last_published + 1} samples published")
        self.publish_status()

    def _on_lockstep_timer(self) -> None:
        d = self.lock.on_timer(time.monotonic())
        if d.stall is not None:
            self._report_stall(d.stall)
        elif self.lock.stall is not None:
            self._refresh_stall(self.lock.stall)
        if d.republish:
            self.pub_clock.publish_bytes(self._clock_msg)
            self.pub_sensors.publish_bytes(self._sensors)

    def on_push(self, msg: Push) -> None:
        try:
            self.sim.push((msg.force.x, msg.force.z), msg.duration)
        except Exception as exc:  # InputError: non-finite or beyond PUSH_LIMITS (Simulator.push checks)
            self.diag.error("pushes_rejected", f"{self.name_of(topics.SIM_PUSH)}: {exc}")
            return
        self.get_logger().info(f"push ({msg.force.x:.1f}, {msg.force.z:.1f}) N for {msg.duration:.3f} s "
                               f"at cycle {self.sim.cycle}")

    # ---- stalls and the watchdog ----------------------------------------------------------
    def publishers_of(self, topic: str) -> list:
        """Fully qualified names of the nodes with a publisher on ``topic`` (graph query)."""
        try:
            infos = self.get_publishers_info_by_topic(topic)
        except Exception:  # noqa: BLE001 - a graph query during shutdown
            return []
        return sorted({(i.node_namespace.rstrip("/") + "/" + i.node_name) for i in infos})

    def _error(self, key: str, message: str) -> None:
        """An error of the bridge itself (not a rejected input): counted, /diagnostics at level ERROR now."""
        d = self.diag
        d.count(key)
        d.last_error = message
        d.level = max(d.level, _ERROR)
        self.get_logger().error(message)

    def _report_stall(self, stall: Stall) -> None:
        self.stall_reason, self._stall_publishers = self._describe_stall(stall)
        self._error("stalls", self.stall_reason)
        self.publish_status()

    def _refresh_stall(self, stall: Stall) -> None:
        """Still stalled: if the nodes publishing the awaited input changed (a late joiner, one gone),
        say so again (the status, the log and the final counters name the current ones)."""
        reason, publishers = self._describe_stall(stall)
        if publishers != self._stall_publishers:
            self.stall_reason, self._stall_publishers = reason, publishers
            self.diag.last_error = reason
            self.get_logger().error(reason)
            self.publish_status()

    def _describe_stall(self, stall: Stall) -> tuple:
        """(the stall in words, the nodes publishing the awaited input)."""
        flow = next((o for o in FLOW_CONTROLLED if o.name == stall.waiting_for), None)
        if flow is not None:
            topic = self.name_of(flow.topic)
            o = self.lock.observers[flow.name]
            what = (f"{flow.who}'s progress on {topic} (sample {stall.cycle} held while {flow.who} is more than "
                    f"{o.window} samples behind ({flow.window_parameter}); it has {flow.handled} {o.progress})")
        else:
            topic = self.name_of(topics.HW_COMMAND)
            what = f"the command answering sample {stall.cycle} on {topic}"
        publishers = self.publishers_of(topic)
        who = ", ".join(publishers) if publishers else "none (no node publishes it)"
        waited = time.monotonic() - stall.since
        return (f"stalled at cycle {stall.cycle}: waiting {waited:.1f} s (stall_timeout_s "
                f"{self.cfg.stall_timeout_s:g}) for {what}; publishers matched on {topic}: {who}", publishers)

    def _stall_over(self, stall: Stall, now: float) -> None:
        self.get_logger().info(f"stall at cycle {stall.cycle} over after {now - stall.since:.1f} s")
        self.publish_status()

    def _apply_safe_torque(self) -> None:
        """The watchdog's safe torque for the current period (pacing.safe_torque), through the
        Simulator's command path (validated, saturated at the torque limit); not a command: it is
        not counted in commands_applied."""
        sim = self.sim
        u = pacing.safe_torque(self.cfg.watchdog_torque, sim.plant.v[3:].tolist(), self.cfg.watchdog_damping_nms_rad)
        sim.apply_command(sim.cycle, u, counted=False)

    def _report_watchdog(self, transition: str) -> None:
        k, n, period_ms = self.sim.cycle, self.cfg.watchdog_cycles, self.sim.config.period_s * 1e3
        if transition == pacing.TRIPPED:
            who = ", ".join(self.publishers_of(topics.HW_COMMAND)) or "none"
            law = ("u = -%g N m s/rad * qdot, saturated" % self.cfg.watchdog_damping_nms_rad
                   if self.cfg.watchdog_torque == pacing.DAMPING else "u = 0")
            command = self.name_of(topics.HW_COMMAND)
            self._error("watchdog_trips", f"watchdog tripped at cycle {k}: no usable command on {command} "
                                          f"for {n} ticks ({n * period_ms:.1f} ms); safe torque "
                                          f"{self.cfg.watchdog_torque} ({law}) until commands resume; publishers "
                                          f"matched on {command}: {who}")
            self.publish_status()
        else:
            self.get_logger().info(f"watchdog cleared at cycle {k}: commands resume after "
                                   f"{self.rt.cycles_under_watchdog} periods under the watchdog in all")

    # ---- real time ------------------------------------------------------------------------
    def _serve_until(self, executor, deadline: float) -> None:
        """Run the executor's callbacks (commands, pushes, the start signal) until ``deadline``
        (monotonic [s]): blocking waits up to spin_margin_s before it, then non-blocking polls; and polls
        from command_poll_from_s to command_poll_s after the sample went out while its command is not in."""
        rt = self.rt
        poll_from, poll_until = rt.poll_window()   # the pacer's: (0, 0) when the bridge does not poll
        serve_until(executor, deadline, self.spin_margin_s, poll_from=poll_from, poll_until=poll_until,
                    answered=rt.command_in)

    def drive(self, executor, context) -> None:
        """The real-time loop, on the executor of this node's process (spin_nodes calls it): serve the
        executor until the pacer's next tick, then do what the tick decides."""
        rt = self.rt
        while context.ok() and not rt.stopped:
            self._serve_until(executor, rt.next_tick_at(time.monotonic()))
            d = rt.on_tick(time.monotonic())
            if d.publish_first:
                self._publish_sample()
            elif d.republish:   # sample 0, until it is answered (sim time starts with its answer)
                self.pub_sensors.publish_bytes(self._sensors)
            if d.step:
                if d.command is not None:  # the answer to sample 0, or the newest (late) command, held from now on
                    self._apply(self.sim.cycle, d.command.effort)
                if d.safe:
                    self._apply_safe_torque()
                self._step_plant()
            if d.watchdog:
                self._report_watchdog(d.watchdog)
            if d.stopped:
                self.publish_status()
            if d.publish:
                self._publish_sample()  # sample k + 1, at its tick
        while context.ok():  # stopped (max_cycles): still serve status, pushes, ... until shutdown, as in lockstep
            executor.spin_once(timeout_sec=0.1)

    def final_status(self) -> dict:
        """Counters at the end of the run. ``samples_published``: samples 0..samples_published - 1 went
        out, each sensor sample handed to the middleware (``cycle`` when the last period integrated was
        the newest sample's; one less when the run ended with sample ``cycle`` integrated but not yet
        out: held for an observer in lockstep, before its tick in real time). ``published``: the
        messages handed to the middleware on each topic it publishes a sample on (the sensors, /clock,
        the truth and the plant state), by resolved name (RabbitNode.publication_counts, what the control
        nodes write at exit): what a recording can hold -- re-publications of a waiting sample
        included, /clock, the truth and the plant state only while someone subscribed, and exact when
        a shutdown (SIGTERM) cut the last sample short between its topics. ``sensor_republishes``: those
        re-publications of a sample waiting for its command (pacing: ``republishes``; lockstep's timer, and
        in real time sample 0 at every start-up tick until it is answered).

        ``realtime_ticks_late`` / ``misses_after_late_tick`` (real time): ticks this node served late
        (busy: a long plant step) and the misses of the samples they published; with
        ``realtime_ticks_skipped`` the part of ``commands_missing`` the bridge itself caused;
        ``realtime_skips``: [cycle, ticks skipped] of the first 50 stalls of its loop (where they were);
        ``realtime_missed_cycles``: the first 2000 samples whose command missed its tick (skipped ticks apart).
        ``watchdog_longest`` (real time): the longest run of periods under the safe torque -- ``cycle``,
        ``periods``, ``cleared`` (commands resumed after it) -- or None: after a stall of the graph it says
        whether the nodes took up the loop again.

        ``flow_control_holds`` (lockstep): times each flow-controlled observer began holding the
        loop; ``held_for``: the observer the last sample was held for at the end ('' = none).
        ``stalled`` (lockstep): the bridge was waiting longer than stall_timeout_s for one input
        when it ended; ``stall_reason`` says for what and from whom (the current or last stall);
        ``stall_publishers``: the nodes publishing that input when the stall was reported.
        """
        c = self.sim.counters
        trips, under, active = self._watchdog()
        stalls, stalled = self._stall()
        out = {"cycle": self.sim.cycle, "samples_published": self._last_published + 1,
               "published": self.publication_counts(),
               "sensor_republishes": self.republishes, "commands_applied": c.applied, "commands_rejected": c.rejected,
               "commands_duplicate": self.duplicates, "commands_late": self.late, "commands_missing": self.missing,
               "realtime_ticks": self.ticks, "realtime_ticks_skipped": self.rt.ticks_skipped if self.rt else 0,
               "realtime_skips": [list(x) for x in self.rt.skips] if self.rt else [],
               "realtime_missed_cycles": list(self.rt.missed) if self.rt else [],
               "realtime_ticks_late": self.rt.ticks_late if self.rt else 0,
               "misses_after_late_tick": self.rt.misses_after_late_tick if self.rt else 0,
               "efforts_saturated": c.saturated, "last_error": c.last_error,
               "watchdog_trips": trips, "cycles_under_watchdog": under, "watchdog_active": active,
               "watchdog_longest": self._watchdog_longest(),
               "stalls": stalls, "stalled": stalled, "stall_reason": self.stall_reason,
               "stall_publishers": list(self._stall_publishers), **self._latency_figures()}
        if self.lock is not None:
            out["flow_control_holds"] = {o.name: o.holds for o in self.lock.observers.values()}
            out["held_for"] = self.lock.held_for or ""
        if self.lock is not None and self.lock.last_stall is not None:
            s = self.lock.last_stall
            flow = next((o for o in FLOW_CONTROLLED if o.name == s.waiting_for), None)
            out["stall_cycle"], out["stall_waiting_for"] = s.cycle, self.name_of(
                flow.topic if flow is not None else topics.HW_COMMAND)
            if stalled:
                out["stall_waited_s"] = time.monotonic() - s.since
        return out

    def _latency_figures(self) -> dict:
        """Sensor-to-command latency [ms] over the whole run (the newest 65536 samples) and plant step [us]."""
        lat, steps = self._pacer.latency, self.step_us
        return {"latency_samples": int(lat.values().size), "latency_p50_ms": lat.percentile(50) * 1e3,
                "latency_p99_ms": lat.percentile(99) * 1e3, "latency_max_ms": lat.max() * 1e3,
                "step_time_p50_us": steps.percentile(50), "step_time_p99_us": steps.percentile(99)}

    def destroy_node(self):
        if self.rt is not None:
            self.rt.phase = pacing.STOPPED
        elif self.lock is not None:
            self.lock.stopped = True
        if self.final_status_file:
            import json
            try:
                with open(self.final_status_file, "w") as f:
                    json.dump(self.final_status(), f, indent=1)
            except OSError as exc:
                print(f"[sim_bridge] cannot write {self.final_status_file}: {exc.strerror}")
        return super().destroy_node()


def main(args=None) -> int:
    return run_node(SimBridgeNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
