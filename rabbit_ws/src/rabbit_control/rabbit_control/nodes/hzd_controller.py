"""Node `hzd_controller`: enforces the active gait's virtual constraints; four torques every 1.5 ms.

    ros2 run rabbit_control hzd_controller --ros-args -p use_sim_time:=true -p gait:=walk_0p75 -p law:=pd

Subscribes /rabbit/state (HybridState) and /rabbit/phase (GaitPhase), joined by cycle;
publishes /rabbit/hw/command (MotorCommand answering that cycle) and /rabbit/hzd/status
(HzdStatus). Service /rabbit/hzd/switch_gait (rabbit_msgs/srv/SwitchGait) validates a
gait and switches at the next impact (and tells leg_commutation on /rabbit/cmd/gait).
Parameter ``torso_offset_rad`` may be set while running (speed by torso lean, seed).
The estimate of cycle k comes before the phase of cycle k (the commutation decides it from
that estimate); with ``speculate`` (default) the command is computed when the estimate comes,
with the phase of cycle k - 1, and published when phase k agrees -- computed again when it does
not (a transition) -- so the commands are the same and the controller's compute runs beside
the commutation's instead of after it (HzdController.speculate).
The laws, standing posture and safe command are rabbit_control.control.HzdController.
"""
from __future__ import annotations

from rcl_interfaces.msg import SetParametersResult
from rabbit_msgs.msg import GaitPhase, HybridState, HzdStatus, MotorCommand
from rabbit_msgs.srv import SwitchGait
from std_msgs.msg import String

from rabbit_control.control.hzd_controller import ControllerConfig, HzdController
from rabbit_runtime import topics
from rabbit_control.hzd.gait import load_gait, library_gait_path
from rabbit_description.errors import RabbitError
from rabbit_description.model import RabbitModel
from rabbit_control.nodes.specs import HZD_CONTROLLER, ControllerNodeConfig, GaitChoice
from rabbit_runtime.executor import run_node
from rabbit_runtime.join import CycleJoin
from rabbit_runtime.lean import as_record, codec_of
from rabbit_runtime.node import RabbitNode
from rabbit_runtime.window import ACCEPT, CycleWindowConfig, Supervisor, with_window
from rabbit_runtime.qos import latched_qos


class HzdControllerNode(RabbitNode):
    SPEC = with_window(HZD_CONTROLLER)
    lean_clock = True   # sim time from the samples' stamps (rabbit_runtime.lean.SampleClock)

    def __init__(self, **kwargs):
        super().__init__(self.SPEC, **kwargs)
        self.fingerprint = self.robot_parameters.fingerprint()
        gait = load_gait(library_gait_path(self.config(GaitChoice).gait), expected_fingerprint=self.fingerprint)
        self.core = HzdController(RabbitModel(self.robot_parameters), gait, self.config(ControllerConfig))
        node_cfg = self.config(ControllerNodeConfig)
        self.core.set_torso_offset(node_cfg.torso_offset_rad)
        self.speculate = node_cfg.speculate   # the core's speculate(): computed before the phase is in
        self._phase_used = None               # the phase record of the newest cycle acted on (the guess)
        # the lean hot path: raw CDR in, CDR bytes out (rabbit_runtime.lean); the command is encoded
        # and published first, the status (an observer topic) only when someone subscribes to it
        self.pub_cmd = self.advertise_records(MotorCommand, topics.HW_COMMAND)
        self.pub_status = self.advertise_records(HzdStatus, topics.HZD_STATUS)
        self._MC, self._HS = codec_of(MotorCommand).Record, codec_of(HzdStatus).Record
        self._in = {"state": codec_of(HybridState), "phase": codec_of(GaitPhase)}
        self.pub_gait = self.create_publisher(String, topics.GAIT_COMMAND, latched_qos())
        self.join = CycleJoin(("state", "phase"), self._control)
        self.subscribe_records(HybridState, topics.STATE, lambda m: self._add("state", m))
        self.subscribe_records(GaitPhase, topics.PHASE, lambda m: self._add("phase", m))
        self.create_service(SwitchGait, topics.SWITCH_GAIT, self.on_switch_gait)
        self.add_on_set_parameters_callback(self._on_parameters)
        self._cmd, self._status = codec_of(MotorCommand).defaults(), codec_of(HzdStatus).defaults()
        self._last_cycle = -1
        self._topic_of = {"state": self.name_of(topics.STATE), "phase": self.name_of(topics.PHASE)}   # as reported
        self.supervisor = Supervisor(self, self.config(CycleWindowConfig).cycle_window,
                                     owned=(topics.STATE, topics.PHASE))
        self.supervisor.starved_checks.append(lambda: self.join.waiting(self._topic_of))
        self.follow_window(self.supervisor)

    def _add(self, name: str, msg) -> None:
        """``msg``: a codec record (the raw subscription, the bus) or a message object (tools, tests)."""
        codec = self._in[name]
        if type(msg) is not codec.Record:
            msg = as_record(codec, msg)
        if msg.cycle == self._last_cycle:  # re-published sample: re-send the command
            self.pub_cmd.publish(self._cmd)
            return
        now = self.supervisor.window.now
        if (now is None or msg.cycle != now + 1) and \
                self.supervisor.admit(self._topic_of[name], "cycle", msg.cycle) != ACCEPT:
            return   # outside the window: rejected and reported; the join and "now" are untouched
        cycle = int(msg.cycle)
        join = self.join
        join.add(name, cycle, msg)
        if name == "state" and self.speculate and join.last_fired == cycle - 1 and self._phase_used is not None:
            # the phase of this cycle is not in yet (the commutation decides it from this very estimate):
            # compute now with the previous cycle's, while the commutation computes; _control confirms it
            self.core.speculate(msg.header_stamp_sec + msg.header_stamp_nanosec * 1e-9, cycle, msg, self._phase_used)

    def _on_parameters(self, params) -> SetParametersResult:
        for prm in params:
            if prm.name == "torso_offset_rad":
                try:
                    self.core.set_torso_offset(float(prm.value))
                except RabbitError as exc:
                    return SetParametersResult(successful=False, reason=str(exc))
            elif prm.name == "speculate":
                self.speculate = bool(prm.value)
        return SetParametersResult(successful=True)

    def on_switch_gait(self, request: SwitchGait.Request, response: SwitchGait.Response) -> SwitchGait.Response:
        try:
            gait = load_gait(library_gait_path(request.gait), expected_fingerprint=self.fingerprint)
            response.accepted, response.message = self.core.request_gait(gait)
        except RabbitError as exc:
            response.accepted, response.message = False, str(exc)
        except Exception as exc:  # noqa: BLE001 - a service request must never end the node
            response.accepted, response.message = False, f"{type(exc).__name__}: {exc}"
        shown = repr(request.gait) if len(request.gait) <= 120 else repr(request.gait[:120]) + "..."
        if response.accepted:
            self.pub_gait.publish(String(data=request.gait))
            self.get_logger().info(f"switch_gait gait={shown}: {response.message}")
        else:
            self.diag.error("rejected_gait_switches", f"{self.name_of(topics.SWITCH_GAIT)} gait={shown}: {response.message}")
        return response

    def _control(self, cycle: int, msgs) -> None:
        self.supervisor.acted(cycle)   # the join fired: this cycle is "now"
        state, phase = msgs["state"], msgs["phase"]
        sec, nsec = state.header_stamp_sec, state.header_stamp_nanosec
        t = sec + nsec * 1e-9
        # the speculated step if the phase agrees with its guess, else the step (never raises on bad values:
        # the safe command instead)
        out = self.core.step_confirmed(t, cycle, state, phase)
        self._phase_used = phase
        self._cmd = cmd = self._MC(sec, nsec, "", cycle, out.effort, out.mode)
        self._last_cycle = cycle
        self.pub_cmd.publish(cmd)    # the answer first: the bridge integrates on it
        self.sample_time(sec, nsec)   # then the clock (nothing above reads it)
        pub_status = self.pub_status
        matched = getattr(pub_status, "get_subscription_count", None)
        if matched is None or matched():   # an observer topic: nobody listening, nothing encoded nor sent
            self._status = st = self._HS(sec, nsec, "", cycle, out.gait, out.theta, out.s, out.y, out.dy,
                                         out.h_desired, out.h_actual, out.torso_offset, out.saturated, out.mode)
            pub_status.publish(st)
        if out.safe_reason:
            self.diag.count("safe_cycles")
            self.diag.last_error = out.safe_reason
        if self.diag.due(cycle):
            core = self.core
            self.diag.publish((sec, nsec), {"errors": out.errors, "gait": out.gait, "gait_switches": core.gait_switches,
                                            "speculated": core.speculation_hits,
                                            "speculation_undone": core.speculation_misses})


def main(args=None) -> int:
    return run_node(HzdControllerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
