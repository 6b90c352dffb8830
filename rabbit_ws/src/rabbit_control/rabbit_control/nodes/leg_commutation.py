"""Node `leg_commutation`: which leg is the stance leg, steps, falls (the seed's commutation logic).

    ros2 run rabbit_control leg_commutation --ros-args -p use_sim_time:=true -p gait:=walk_0p75

Subscribes /rabbit/state (HybridState) and /rabbit/contacts (ContactState) -- joined
by cycle -- /rabbit/cmd/walk (std_msgs/String "start" | "stop") and /rabbit/cmd/gait
(std_msgs/String, a gait name or file, published by hzd_controller's switch_gait
service); publishes /rabbit/phase (GaitPhase) every sample. ``start_walking_at_s``
(sim time, >= 0) starts walking at that sample without a message, so a lockstep run
is reproducible. The core is rabbit_control.commutation.LegCommutation.
"""
from __future__ import annotations

from rabbit_msgs.msg import ContactState, GaitPhase, HybridState
from std_msgs.msg import String

from rabbit_control.commutation.leg_commutation import CommutationConfig, LegCommutation
from rabbit_control.errors import InputError
from rabbit_runtime import topics
from rabbit_control.hzd.gait import load_gait, library_gait_path
from rabbit_description.errors import RabbitError
from rabbit_control.nodes.specs import LEG_COMMUTATION, CommutationNodeConfig, GaitChoice
from rabbit_runtime.executor import run_node
from rabbit_runtime.join import CycleJoin
from rabbit_runtime.lean import as_record, codec_of
from rabbit_runtime.node import RabbitNode
from rabbit_runtime.window import ACCEPT, CycleWindowConfig, Supervisor, with_window
from rabbit_runtime.qos import command_qos, latched_qos


def _shown(text: str, limit: int = 120) -> str:
    """A received string as a log shows it: quoted, cut to ``limit`` characters."""
    return repr(text) if len(text) <= limit else repr(text[:limit]) + f"... ({len(text)} characters)"


class LegCommutationNode(RabbitNode):
    SPEC = with_window(LEG_COMMUTATION)
    lean_clock = True   # sim time from the samples' stamps (rabbit_runtime.lean.SampleClock)

    def __init__(self, **kwargs):
        super().__init__(self.SPEC, **kwargs)
        start_at = self.config(CommutationNodeConfig).start_walking_at_s
        self.fingerprint = self.robot_parameters.fingerprint()
        gait = load_gait(library_gait_path(self.config(GaitChoice).gait), expected_fingerprint=self.fingerprint)
        self.core = LegCommutation(self.robot_parameters, gait, self.config(CommutationConfig))
        self.walk_cycle = self.cycles.cycle_at_s(start_at) if start_at is not None else -1
        # the lean hot path: raw CDR in, codec records out (rabbit_runtime.lean)
        self.pub = self.advertise_records(GaitPhase, topics.PHASE)
        self._GP = codec_of(GaitPhase).Record
        self._in = {"state": codec_of(HybridState), "contacts": codec_of(ContactState)}
        self.join = CycleJoin(("state", "contacts"), self._decide)
        self.subscribe_records(HybridState, topics.STATE, lambda m: self._add("state", m))
        self.subscribe_records(ContactState, topics.CONTACTS, lambda m: self._add("contacts", m))
        self.create_subscription(String, topics.WALK_COMMAND, self.on_walk_command, command_qos())
        self.create_subscription(String, topics.GAIT_COMMAND, self.on_gait_command, latched_qos())
        self._msg = codec_of(GaitPhase).defaults()
        self._last_cycle = -1
        self._topic_of = {"state": self.name_of(topics.STATE), "contacts": self.name_of(topics.CONTACTS)}   # as reported
        self.supervisor = Supervisor(self, self.config(CycleWindowConfig).cycle_window,
                                     owned=(topics.STATE, topics.CONTACTS))
        self.supervisor.starved_checks.append(lambda: self.join.waiting(self._topic_of))
        self.follow_window(self.supervisor)

    def _add(self, name: str, msg) -> None:
        """``msg``: a codec record (the raw subscription, the bus) or a message object (tools, tests)."""
        codec = self._in[name]
        if type(msg) is not codec.Record:
            msg = as_record(codec, msg)
        if msg.cycle == self._last_cycle:  # re-published sample
            self.pub.publish(self._msg)
            return
        now = self.supervisor.window.now
        if (now is None or msg.cycle != now + 1) and \
                self.supervisor.admit(self._topic_of[name], "cycle", msg.cycle) != ACCEPT:
            return   # outside the window: rejected and reported; the join and "now" are untouched
        self.join.add(name, int(msg.cycle), msg)

    def on_walk_command(self, msg: String) -> None:
        cmd = msg.data.strip().lower()
        if cmd == "start":
            ok, why = self.core.request_walk()
        elif cmd == "stop":
            ok, why = self.core.request_stop()
        else:
            ok, why = False, f"unknown command {_shown(msg.data)} (expected 'start' or 'stop')"
        self._log_outcome(ok, f"{self.name_of(topics.WALK_COMMAND)} data={_shown(msg.data)}: {why}")

    def _log_outcome(self, ok: bool, text: str) -> None:
        # one call site per severity: rclpy refuses a call site whose severity changes
        if ok:
            self.get_logger().info(text)
        else:
            self.diag.error("rejected_commands", text)

    def on_gait_command(self, msg: String) -> None:
        try:
            gait = load_gait(library_gait_path(msg.data), expected_fingerprint=self.fingerprint)
            ok, why = self.core.request_gait(gait)
        except RabbitError as exc:
            ok, why = False, str(exc)
        self._log_outcome(ok, f"{self.name_of(topics.GAIT_COMMAND)} data={_shown(msg.data)}: {why}")

    def _decide(self, cycle: int, msgs) -> None:
        self.supervisor.acted(cycle)   # the join fired: this cycle is "now", whatever the core says of it
        if 0 <= self.walk_cycle <= cycle:  # scheduled start (>=: a node that joined late still starts)
            self.walk_cycle = -1
            self.core.request_walk()
        state, contacts = msgs["state"], msgs["contacts"]
        sec, nsec = state.header_stamp_sec, state.header_stamp_nanosec
        t = sec + nsec * 1e-9
        try:
            out = self.core.step(t, cycle, state, contacts.contact)
        except InputError as exc:
            self.sample_time(sec, nsec)
            self.diag.error("rejected_inputs", f"{self.name_of(topics.STATE)}/{self.name_of(topics.CONTACTS)}: {exc}")
            return
        self._msg = m = self._GP(sec, nsec, "", cycle, int(out.phase), int(out.previous_phase), out.transition,
                                 out.step, out.time_in_phase, out.theta_at_transition, out.reason)
        self._last_cycle = cycle
        self.pub.publish(m)
        self.sample_time(sec, nsec)   # after the answer: the clock is off the critical path (nothing above reads it)
        if out.transition and (out.step <= 2 or out.phase >= GaitPhase.PHASE_FALLEN):  # not every step: 667 Hz path
            self.get_logger().info(f"cycle {cycle}: {out.previous_phase.name} -> {out.phase.name}: {out.reason}")
        if self.diag.due(cycle):
            self.diag.publish((sec, nsec), {"step": out.step, "rejected_touchdowns": out.rejected_touchdowns,
                                            "invalid_states": out.invalid_states,
                                            "backward_steps": out.backward_steps})


def main(args=None) -> int:
    return run_node(LegCommutationNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
