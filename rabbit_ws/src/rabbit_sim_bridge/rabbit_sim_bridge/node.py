"""Node `sim_bridge`: RABBIT and its dSPACE board, simulated, on the graph's hardware topics.

    ros2 run rabbit_sim_bridge sim_bridge                        # lockstep (default)
    ros2 run rabbit_sim_bridge sim_bridge --ros-args -p mode:=realtime
    ros2 run rabbit_sim_bridge sim_bridge --help             # every parameter: type, unit, default, range

Publishes /rabbit/hw/sensors (RawSensors of cycle k), /clock (k * 1.5 ms), the ground
truth /rabbit/sim/joint_states and /rabbit/sim/plant, and /rabbit/sim/status; takes
/rabbit/hw/command (MotorCommand answering cycle k) and /rabbit/sim/push.

Lockstep: sample k is published, the bridge waits for the command answering k,
integrates 1.5 ms with it, publishes k + 1. Sim time advances exactly 1.5 ms a cycle,
whatever the machine. While it waits, sample k is re-published every
``republish_period_s`` of wall time, so a node that joins late cannot deadlock the loop.

Real time: a tick every 1.5 ms of the monotonic clock; sample k + 1 is published at tick
k + 1. The command answering sample k is applied to the period [t_k, t_k+1) if it arrives
before tick k + 1 -- the period is integrated as soon as it arrives, so the sample is ready
at its tick and the graph has the whole period; otherwise the period counts as missing (a deadline miss) and the newest command received
is held (zero-order hold, as the board's DACs hold the last value written: with
``late_commands`` = hold; with = drop, only on-time commands are ever applied); a command
arriving after its tick counts as late. Latency = command reception - publication of the
sample it answers, both on the bridge's monotonic clock, for every first answer to a
sample, on time or late. The loop is single-threaded: between ticks the node serves its
own executor (``spin_once`` with a timeout up to ``spin_margin_s`` before the tick, then
non-blocking polls until the tick) -- no tick thread competing with the executor for the
GIL (README, Performance). The node drives the executor it is given (``drive``).

A rejected command (NaN/Inf, wrong length, a future cycle) is counted and reported on
/diagnostics and /rabbit/sim/status; the previous command stays held for that period,
as the board's DACs would hold it. The plant itself is rabbit_sim_bridge.Simulator.
"""
from __future__ import annotations

import time
from typing import Optional

import numpy as np
from rabbit_msgs.msg import BridgeStatus, MotorCommand, PlantState, Push, RawSensors
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from rabbit_description.errors import ParameterError
from rabbit_description.urdf import JOINT_NAMES
from rabbit_runtime import topics
from rabbit_runtime.executor import run_node
from rabbit_runtime.node import RabbitNode
from rabbit_runtime.qos import command_qos, latched_qos
from rabbit_sim_bridge.config import CONTACT_SETS, SIM_BRIDGE, BridgeConfig, PlantModelConfig
from rabbit_sim_bridge.io.sensors import SensorConfig
from rabbit_sim_bridge.plant.config import PlantConfig
from rabbit_sim_bridge.simulator import InitialState, SimConfig, Simulator


class SimBridgeNode(RabbitNode):
    SPEC = SIM_BRIDGE

    def __init__(self, **kwargs):
        super().__init__(self.SPEC, **kwargs)
        cfg: BridgeConfig = self.config(BridgeConfig)
        self.cfg = cfg
        self.recorder_window = cfg.recorder_window_cycles
        self._recorder_progress = 0
        self._held_for_recorder = False
        if self.recorder_window:
            from std_msgs.msg import UInt64
            self.create_subscription(UInt64, topics.RECORDER_PROGRESS, self._on_recorder_progress, 10)
        self.final_status_file = cfg.final_status_file
        self.start_delay_s = cfg.start_delay_s
        self._start_signal = not cfg.wait_for_start
        if cfg.wait_for_start:
            from std_msgs.msg import Empty
            self.create_subscription(Empty, topics.SIM_START, self._on_start_signal, latched_qos())
        self._ready_since: Optional[float] = None
        self._started = False
        self.mode = self.common.mode
        self.status_every = cfg.status_period_cycles
        self.max_cycles = cfg.max_cycles
        plant_params = self.config(PlantModelConfig).apply(self.robot_parameters)
        sim_config = SimConfig(period_s=self.cycles.period_s, seed=cfg.seed, plant=self.config(PlantConfig),
                               sensors=self.config(SensorConfig))
        self.sim = Simulator(sim_config, plant_params)
        self.sim.reset(self._initial_state(cfg))
        self.push_at_cycle = self.cycles.cycle_at_s(cfg.push_at_s) if cfg.push_at_s is not None else -1
        self.push_force = (cfg.push_force_x_n, cfg.push_force_z_n)
        self.push_duration = cfg.push_duration_s

        self.pub_sensors = self.create_publisher(RawSensors, topics.HW_SENSORS, self.qos)
        self.pub_clock = self.create_publisher(Clock, topics.CLOCK, self.qos)
        self.pub_truth = self.create_publisher(JointState, topics.SIM_JOINT_STATES, self.qos)
        self.pub_plant = self.create_publisher(PlantState, topics.SIM_PLANT, self.qos)
        self.pub_status = self.create_publisher(BridgeStatus, topics.SIM_STATUS, latched_qos())
        self.create_subscription(MotorCommand, topics.HW_COMMAND, self.on_command, self.qos)
        self.create_subscription(Push, topics.SIM_PUSH, self.on_push, command_qos())

        self._sensors, self._clock_msg, self._truth, self._plant = RawSensors(), Clock(), JointState(), PlantState()
        self._truth.name = list(JOINT_NAMES)
        self._status = BridgeStatus(mode=self.mode)
        self.duplicates = self.republishes = self.late = self.missing = 0
        self.ticks = 0  # realtime: ticks of the loop since the first answer, skipped ones included
        self.latency_ms = np.zeros(1 << 16)
        self.n_latency = 0
        self.step_us = np.zeros(1 << 16)
        self.n_step = 0
        self._published_at = time.monotonic()
        self._published_by_cycle = np.zeros(64)  # realtime: publication time of the last 64 samples [s]
        self._answered = -1                      # realtime: the newest cycle answered
        self._pending: Optional[MotorCommand] = None  # realtime: the latest command received
        self._pending_at = 0.0
        self.late_commands = cfg.late_commands
        self.spin_margin_s = cfg.spin_margin_s
        self.drives_executor = self.mode == "realtime"  # spin_nodes hands this node its executor (drive)
        self._running = False   # realtime: the tick loop runs (an on-time command is integrated on arrival)
        self._stepped = False   # realtime: the current period is integrated; its sample awaits the tick
        self._deadline = 0.0    # realtime: scheduled time [s, monotonic] of the tick closing the current period
        self._stopped = False
        self.republish_period_s = cfg.republish_period_s
        if self.mode == "lockstep":
            self.create_timer(self.republish_period_s, self._maybe_republish)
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
        if not self._start_signal:
            self._start_signal = True
            self.get_logger().info("start signal received")

    def _ready(self) -> bool:
        """The start signal (if waited for) is in, and the start delay has passed since."""
        if not self._start_signal:
            return False
        if self._ready_since is None:
            self._ready_since = time.monotonic()
        return time.monotonic() - self._ready_since >= self.start_delay_s

    def _start_when_ready(self) -> None:
        if self._started or not self._ready():
            return
        self._started = True
        self._start_timer.cancel()
        self._publish_sample()

    # ---- publishing -----------------------------------------------------------------------
    def _publish_sample(self) -> None:
        sim = self.sim
        k = sim.cycle
        if k == self.push_at_cycle:
            sim.push(self.push_force, self.push_duration)
        r = sim.read_sensors()
        s = self._sensors
        self.cycles.set_stamp(s.header, k)
        s.cycle = k
        s.joint_counts = r.joint_counts
        s.motor_counts = r.motor_counts
        s.torso_counts = r.torso_counts
        s.boom_surge_counts = r.boom_surge_counts
        s.boom_pitch_counts = r.boom_pitch_counts
        s.contact = list(r.contact)
        self._clock_msg.clock = s.header.stamp
        if self.mode == "realtime":  # the sample first: the graph's deadline runs from it, nothing there reads the clock
            self._published_at = self._published_by_cycle[k % 64] = time.monotonic()
            self.pub_sensors.publish(s)
            self.pub_clock.publish(self._clock_msg)
        else:  # lockstep: /clock k before sample k, so every node's clock reads t_k when sample k arrives
            self.pub_clock.publish(self._clock_msg)
            self._published_at = self._published_by_cycle[k % 64] = time.monotonic()
            self.pub_sensors.publish(s)
        self._publish_truth(k, s.header.stamp)
        if k % self.status_every == 0:
            self.publish_status()

    def _publish_truth(self, k: int, stamp) -> None:
        # The ground truth is for observers (monitor, recorder, tests): with none matched, neither the
        # truth (energies: a mass matrix) nor the two messages are computed -- nobody could tell.
        to_truth, to_plant = self.pub_truth.get_subscription_count(), self.pub_plant.get_subscription_count()
        if not (to_truth or to_plant):
            return
        t = self.sim.truth()
        js, ps = self._truth, self._plant
        js.header.stamp = stamp
        js.position = list(t.q)
        js.velocity = list(t.v)
        js.effort = [0.0, 0.0, 0.0, *t.applied_effort]
        ps.header.stamp = stamp
        ps.cycle = k
        ps.in_contact = list(t.in_contact)
        ps.normal_force = list(t.normal_force)
        ps.tangential_force = list(t.tangential_force)
        ps.kinetic_energy = t.kinetic_energy
        ps.potential_energy = t.potential_energy
        ps.applied_effort = list(t.applied_effort)
        ps.events = list(t.events)
        if to_truth:
            self.pub_truth.publish(js)
        if to_plant:
            self.pub_plant.publish(ps)

    def publish_status(self) -> None:
        st, c = self._status, self.sim.counters
        self.cycles.set_stamp(st.header, self.sim.cycle)
        st.cycle = self.sim.cycle
        st.commands_applied, st.commands_rejected, st.efforts_saturated = c.applied, c.rejected, c.saturated
        st.commands_duplicate, st.commands_late, st.commands_missing = self.duplicates, self.late, self.missing
        st.sensor_republishes = self.republishes
        lat = self.latency_ms[:min(self.n_latency, len(self.latency_ms))]
        if lat.size:
            st.latency_p50_ms, st.latency_p99_ms, st.latency_max_ms = (float(np.percentile(lat, 50)),
                                                                       float(np.percentile(lat, 99)), float(lat.max()))
        steps = self.step_us[:min(self.n_step, len(self.step_us))]
        if steps.size:
            st.step_time_p99_us = float(np.percentile(steps, 99))
        st.last_error = c.last_error
        self.pub_status.publish(st)
        self.diag.publish(st.header.stamp, {"cycle": st.cycle, "applied": c.applied, "rejected": c.rejected,
                                            "late": self.late, "missing": self.missing})

    def _step_plant(self) -> None:
        t0 = time.perf_counter()
        self.sim.step()
        self.step_us[self.n_step % len(self.step_us)] = (time.perf_counter() - t0) * 1e6
        self.n_step += 1

    def _record_latency(self, received_at: float, published_at: Optional[float] = None) -> None:
        published_at = self._published_at if published_at is None else published_at
        self.latency_ms[self.n_latency % len(self.latency_ms)] = (received_at - published_at) * 1e3
        self.n_latency += 1

    # ---- commands -------------------------------------------------------------------------
    def on_command(self, msg: MotorCommand) -> None:
        received_at = time.monotonic()
        if self.mode == "realtime":
            k, c = self.sim.cycle, msg.cycle
            # after the tick that closes its period (scheduled time: the loop may be late serving it)
            late = c < k or (self._running and received_at > self._deadline)
            if c > self._answered and k - 64 < c <= k:  # the first answer to a recent sample
                self._answered = c
                self._record_latency(received_at, self._published_by_cycle[c % 64])
                if late:
                    self.late += 1
            if self._running and c == k and not late and not self._stepped and not self._stopped:
                # on time: integrate [t_k, t_k+1) now; sample k + 1 goes out at its tick
                self._pending = None
                self._apply(msg)
                self._step_plant()
                self._stepped = True
            elif self._pending is None or c >= self._pending.cycle:
                self._pending, self._pending_at = msg, received_at
            return
        k = self.sim.cycle
        if msg.cycle < k:
            self.duplicates += 1  # an answer to a re-published sample already applied
            return
        if msg.cycle > k:
            self.diag.error("commands_rejected", f"{topics.HW_COMMAND}: cycle {msg.cycle} is ahead of the current "
                                                 f"sample {k}; ignored")
            self.sim.counters.rejected += 1
            return
        if self._stopped:
            return
        self._record_latency(received_at)
        self._apply(msg)
        self._advance()

    def _apply(self, msg: MotorCommand) -> None:
        check = self.sim.apply_command(int(msg.cycle), msg.effort)
        if not check.accepted:
            self.diag.error("commands_rejected", f"{topics.HW_COMMAND}: {check.reason}; previous command held")

    def _advance(self) -> None:
        self._step_plant()
        if self.max_cycles and self.sim.cycle >= self.max_cycles:
            self._stopped = True
            self.publish_status()
        if self.mode == "lockstep" and self.recorder_window and \
                self.sim.cycle - self._recorder_progress > self.recorder_window:
            self._held_for_recorder = True   # flow control: the recorder must not fall further behind
            return
        self._publish_sample()

    def _on_recorder_progress(self, msg) -> None:
        """The recorder has written ``msg.data`` sensor samples: release a held sample."""
        self._recorder_progress = int(msg.data)
        if self._held_for_recorder and self.sim.cycle - self._recorder_progress <= self.recorder_window // 2:
            self._held_for_recorder = False
            self._publish_sample()

    def _maybe_republish(self) -> None:
        if not self._started or self._stopped or self._held_for_recorder \
                or time.monotonic() - self._published_at < 0.5 * self.republish_period_s:
            return
        self.republishes += 1
        self.pub_clock.publish(self._clock_msg)
        self.pub_sensors.publish(self._sensors)
        self._published_at = time.monotonic()

    def on_push(self, msg: Push) -> None:
        try:
            self.sim.push((msg.force.x, msg.force.z), msg.duration)
        except Exception as exc:  # InputError: NaN force, negative duration
            self.diag.error("pushes_rejected", f"{topics.SIM_PUSH}: {exc}")
            return
        self.get_logger().info(f"push ({msg.force.x:.1f}, {msg.force.z:.1f}) N for {msg.duration:.3f} s "
                               f"at cycle {self.sim.cycle}")

    # ---- real time ------------------------------------------------------------------------
    def _serve_until(self, executor, deadline: float) -> None:
        """Run the executor's callbacks (commands, pushes, the start signal) until ``deadline``
        (monotonic [s]): blocking waits up to spin_margin_s before it, then non-blocking polls."""
        margin = self.spin_margin_s
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                return
            executor.spin_once(timeout_sec=remaining - margin if remaining > margin else 0.0)

    def drive(self, executor, context) -> None:
        """The real-time loop, on the executor of this node's process (spin_nodes calls it)."""
        period = self.sim.config.period_s
        while not self._ready() and context.ok():
            executor.spin_once(timeout_sec=0.02)
        self._started = True
        self._publish_sample()
        # Sim time starts with the first command: until the graph answers sample 0, the plant is
        # held and sample 0 re-published every tick (nothing is counted as missed).
        next_tick = time.monotonic() + period
        while context.ok() and not self._stopped:
            self._serve_until(executor, next_tick)
            next_tick += period
            if self._pending is not None and self._pending.cycle == 0:
                break
            self.pub_sensors.publish(self._sensors)
        self.n_latency = self.late = 0  # the answers to the re-published sample 0 measured the start-up
        next_tick = time.monotonic()
        first = True
        while context.ok() and not self._stopped:
            self._deadline = next_tick
            self._serve_until(executor, next_tick)
            if not self._stepped:
                k = self.sim.cycle
                msg, self._pending = self._pending, None
                if first and msg is not None and msg.cycle == k:
                    self._apply(msg)  # the answer to sample 0, received while it was held
                else:  # no answer to sample k before the tick: a deadline miss
                    self.missing += 1
                    if msg is not None and self.late_commands == "hold":  # the newest (late) command, from now on
                        check = self.sim.apply_command(k, msg.effort)
                        if not check.accepted:
                            self.diag.error("commands_rejected", f"{topics.HW_COMMAND}: {check.reason}; previous held")
                self._step_plant()
            first, self._stepped, self._running = False, False, True
            if self.max_cycles and self.sim.cycle >= self.max_cycles:
                self._stopped = True
                self.publish_status()
            self._publish_sample()  # sample k + 1, at its tick
            self.ticks += 1
            next_tick += period
            lag = time.monotonic() - next_tick
            if lag > period:  # far behind (machine stalled): skip ticks rather than burst
                skipped = int(lag // period)
                self.missing += skipped
                self.ticks += skipped
                next_tick += skipped * period
        while context.ok():  # stopped (max_cycles): still serve status, pushes, ... until shutdown, as in lockstep
            executor.spin_once(timeout_sec=0.1)

    def final_status(self) -> dict:
        """Counters at the end of the run: every per-cycle topic was published once per sample 0..cycle."""
        c = self.sim.counters
        return {"cycle": self.sim.cycle, "samples_published": self.sim.cycle + 1 if self._started else 0,
                "sensor_republishes": self.republishes, "commands_applied": c.applied, "commands_rejected": c.rejected,
                "commands_duplicate": self.duplicates, "commands_late": self.late, "commands_missing": self.missing,
                "realtime_ticks": self.ticks, "efforts_saturated": c.saturated, "last_error": c.last_error, **self._latency_figures()}

    def _latency_figures(self) -> dict:
        """Sensor-to-command latency [ms] over the whole run (the newest 65536 samples) and plant step [us]."""
        lat = self.latency_ms[:min(self.n_latency, len(self.latency_ms))]
        steps = self.step_us[:min(self.n_step, len(self.step_us))]
        pct = lambda a, q: float(np.percentile(a, q)) if a.size else float("nan")  # noqa: E731
        return {"latency_samples": int(lat.size), "latency_p50_ms": pct(lat, 50), "latency_p99_ms": pct(lat, 99),
                "latency_max_ms": float(lat.max()) if lat.size else float("nan"),
                "step_time_p50_us": pct(steps, 50), "step_time_p99_us": pct(steps, 99)}

    def destroy_node(self):
        self._stopped = True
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
