"""Launching and pacing nodes for a recording: played back into a ROS graph, or a lockstep run
re-produced from it. What is read from the recording and how it is compared lives in
``rabbit_control.recording`` (playback, plan, verify); this module only starts and paces nodes.

    run_replay(path, rate=1.0, recover=False, ...) -> 0      `rabbit replay FILE` (the replayer node, in-process)
    run_verify(path, recover=False, topics=...) -> Divergence | None     `rabbit replay FILE --verify`

Verification (docs/CONVENTIONS.md: fed the same sensor messages, fresh nodes publish the same
messages): ``recording.plan.VerifyPlan`` takes from the recording the sensor samples (cycle by cycle),
the recorded outputs of the control nodes, the inputs a user sent while the run went
on (/rabbit/cmd/walk, /rabbit/cmd/gait) and the nodes' parameters (the ``rabbit_graph``
metadata record `rabbit walk --record` writes). ``run_verify`` starts fresh
encoder_driver, estimator, leg_commutation and hzd_controller (their ros2-run
executables, composed or one process each, as recorded) in a ROS domain of their own,
and acts as the bridge: it publishes /clock and the recorded /rabbit/hw/sensors of
cycle k, waits until every output the recording holds for cycle k has been re-produced
(the command answering k last), compares them (``recording.verify.Verifier``: every
field, floats by their bits) in the chain's order, then publishes cycle k + 1. The first
divergence -- topic, cycle, field, both values -- ends the run.

What cannot be re-produced exactly: inputs sent by hand during the run are replayed
before the sample that follows their log time (the recorder's sim clock when they
arrived), which is exact only to within the recorder's lag; a gait switch
(/rabbit/cmd/gait, a result of the SwitchGait service) is re-issued through the fresh
controller's service. Parameters changed while running (torso_offset_rad) are not
recorded. A recording made in real time is verified with the lockstep pacing (each
sample waits for the previous answers): a difference then shows what real-time
scheduling changed.
"""
from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any, Callable, Dict, Iterable, Optional, Sequence, Tuple

from rabbit_control.errors import RecordingError
from rabbit_control.nodes.specs import CONTROL_NODES
from rabbit_control.recording.plan import CycleCollector, VerifyPlan
from rabbit_control.recording.reader import BagReader
from rabbit_control.recording.verify import OUTPUT_TOPICS, Divergence, cycle_of
from rabbit_runtime.topics import absolute as T   # the names recordings store
from rabbit_runtime.network import local_graph_environment

def run_replay(path: str | os.PathLike[str], *, rate: float = 1.0, recover: bool = False,
               topics: Optional[Sequence[str]] = None, remap: Sequence[str] = (), loop: bool = False,
               fast: bool = False, clock: str = "bag", delay_s: float = 0.0, quiet: bool = False) -> int:
    """`rabbit replay FILE`: play the recording onto the graph of this ROS_DOMAIN_ID (0 on success)."""
    from rabbit_control.nodes.replayer import play_in_process
    return play_in_process(str(path), rate=rate, recover=recover, topics=list(topics or []), remap=list(remap),
                           loop=loop, fast=fast, clock=clock, delay_s=delay_s, quiet=quiet)


def _installed_type_checks(reader: BagReader, names: Iterable[str]) -> None:
    """Refuse to decode a topic with this build's type when the recording's type hash differs."""
    from rabbit_control.recording.schema import type_hash
    for name in names:
        info = reader.topics[name]
        mine = type_hash(info.type_name)
        if info.type_hash and info.type_hash != mine:
            raise RecordingError(f"{reader.path}: topic {name} was recorded as {info.type_name} with type hash "
                                 f"{info.type_hash}; this build's {info.type_name} is {mine}: the interface "
                                 "changed since the recording, so its messages cannot be re-produced")


def _message_class(type_name: str):
    from rabbit_control.nodes.recorder import message_class
    return message_class(type_name)


def run_verify(path: str | os.PathLike[str], *, recover: bool = False, topics: Sequence[str] = OUTPUT_TOPICS,
               container: Optional[str] = None, log_dir: Optional[str | os.PathLike[str]] = None,
               answer_timeout_s: float = 10.0, connect_timeout_s: float = 60.0,
               quiet: bool = False, progress_stream=None) -> Optional[Divergence]:
    """`rabbit replay FILE --verify`: the first divergence of a fresh lockstep run from the recording, or None.

    While the lockstep runs, progress (``rabbit_control.progress.ProgressLine``, total = the
    recording's cycles) goes to ``progress_stream`` (default stderr); ``quiet``: no notes, no progress.

    Raises:
        RecordingError: the recording cannot be read (truncated/corrupt without ``recover``),
            lacks what a re-run needs, or names a topic that is not an output of the graph.
        LaunchError: a fresh node cannot be started or dies.
    """
    from rclpy.serialization import deserialize_message

    reader = BagReader(path, recover=recover)
    compared = tuple(dict.fromkeys(t for t in topics if t))
    not_outputs = [t for t in compared if t not in OUTPUT_TOPICS]
    if not_outputs:
        raise RecordingError(f"--verify compares the control nodes' outputs ({', '.join(OUTPUT_TOPICS)}); "
                             f"{', '.join(not_outputs)} is not one of them")
    decoded = [t for t in (T.HW_SENSORS, *OUTPUT_TOPICS) if t in reader.topics]
    _installed_type_checks(reader, decoded)
    classes = {t: _message_class(reader.topics[t].type_name) for t in decoded}
    classes[T.GAIT_COMMAND] = classes[T.WALK_COMMAND] = _message_class("std_msgs/msg/String")

    def decode(topic: str, data: bytes) -> Any:
        try:
            return deserialize_message(data, classes[topic])
        except Exception as exc:  # rclpy raises plain errors on bad CDR
            raise RecordingError(f"{reader.path}: a {topic} message does not decode as "
                                 f"{reader.topics[topic].type_name} ({type(exc).__name__}: {exc})") from None

    plan = VerifyPlan.from_reader(reader, lambda t, d: cycle_of(decode(t, d)))
    absent = [t for t in compared if t not in reader.topics]
    if absent:
        raise RecordingError(f"{reader.path}: not in the recording, so not comparable: {', '.join(absent)}")
    say = (lambda *a: None) if quiet else (lambda msg: print(f"verify: {msg}", flush=True))
    for d in plan.damage:
        say(f"damaged recording: {d}; verifying the readable prefix")
    say(f"{plan.path}: cycles {plan.first_cycle}..{plan.last_cycle} "
        f"({len(plan.sensors)} samples), comparing {', '.join(compared)}")
    for k, topic, data in plan.inputs:
        if k <= plan.last_cycle:
            how = "through the fresh hzd_controller's switch_gait" if topic == T.GAIT_COMMAND else "published"
            say(f"input {topic} {decode(topic, data).data!r} replayed before cycle {max(k, plan.first_cycle)} ({how})")
    collector = CycleCollector(plan, compared, decode)
    run = _LockstepRun(plan, collector, decode, container=container, log_dir=log_dir,
                       answer_timeout_s=answer_timeout_s, connect_timeout_s=connect_timeout_s,
                       quiet=quiet, progress_stream=progress_stream)
    divergence = run.run()
    if divergence is None:
        divergence = collector.finish()
    if run.t_connected is not None:
        lockstep = max(run.t_end - run.t_connected, 1e-9)
        say(f"fresh {run.container} graph connected in {run.t_connected - run.t_start:.1f} s; "
            f"{run.cycles_run} cycles in {lockstep:.1f} s ({run.cycles_run / lockstep:.0f} cycles/s); "
            f"{collector.verifier.compared} messages compared"
            + (f"; stopped at cycle {divergence.cycle}" if divergence else ""))
    return divergence


class _LockstepRun:
    """The bridge side of a verification: fresh control nodes in their own domain, fed sample by sample."""

    def __init__(self, plan: VerifyPlan, collector: CycleCollector, decode: Callable[[str, bytes], Any], *,
                 container: Optional[str], log_dir: Optional[str | os.PathLike[str]], answer_timeout_s: float,
                 connect_timeout_s: float, quiet: bool = False, progress_stream=None) -> None:
        self.plan, self.collector, self.decode = plan, collector, decode
        self.quiet, self.progress_stream = quiet, progress_stream
        self.container = container or plan.graph.get("container") or "composed"
        self.log_dir = Path(log_dir) if log_dir else Path("out") / "logs" / time.strftime("verify-%Y%m%d-%H%M%S")
        self.answer_timeout_s = answer_timeout_s
        self.connect_timeout_s = connect_timeout_s
        self.t_start = time.monotonic()
        self.t_connected: Optional[float] = None
        self.t_end = self.t_start
        self.cycles_run = 0

    def _params(self) -> Dict[str, Dict[str, Any]]:
        # Lockstep (reliable delivery) whatever the recording's mode: the pacing makes it lockstep.
        return {n: dict(self.plan.node_parameters[n], mode="lockstep", use_sim_time=True) for n in CONTROL_NODES}

    def run(self) -> Optional[Divergence]:
        from rabbit_control.graph.bringup import start_control_nodes, write_params_file
        from rabbit_control.graph.domain import allocate_domain_id
        from rabbit_control.graph.processes import ProcessGroup
        with allocate_domain_id() as domain:
            env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
            env = local_graph_environment(env)
            with ProcessGroup(self.log_dir, env=env) as group:
                self._domain = domain
                params_file = write_params_file((self.log_dir / "params.yaml").resolve(), self._params())
                start_control_nodes(group, self.container, params_file)
                return self._drive(group, domain)

    def _drive(self, group, domain: int) -> Optional[Divergence]:
        import rclpy
        from rosgraph_msgs.msg import Clock

        from rabbit_runtime.qos import command_qos, control_qos
        ctx = rclpy.Context()
        rclpy.init(context=ctx, domain_id=domain)
        node = None
        executor = None
        progress = None
        try:
            node = rclpy.create_node("rabbit_replay_verify", context=ctx)
            qos = control_qos(lockstep=True, depth=2000)
            pub_clock = node.create_publisher(Clock, T.CLOCK, control_qos(lockstep=True))
            pub_sensors = node.create_publisher(_message_class("rabbit_msgs/msg/RawSensors"), T.HW_SENSORS,
                                                control_qos(lockstep=True))
            String = _message_class("std_msgs/msg/String")
            pub_walk = node.create_publisher(String, T.WALK_COMMAND, command_qos())
            switch = None
            if any(t == T.GAIT_COMMAND for _, t, _ in self.plan.inputs):
                from rabbit_msgs.srv import SwitchGait
                switch = node.create_client(SwitchGait, T.SWITCH_GAIT)
            for topic in self.plan.outputs:
                node.create_subscription(_message_class(self.plan.types[topic]), topic,
                                         lambda data, topic=topic: self._on_output(topic, data), qos, raw=True)
            executor = _executor(ctx)
            executor.add_node(node)
            self._wait_connected(node, executor, group, switch)
            self.t_connected = time.monotonic()
            from rabbit_control.progress import ProgressLine
            progress = ProgressLine("verify", self.plan.last_cycle - self.plan.first_cycle + 1, "cycles",
                                    quiet=self.quiet, stream=self.progress_stream)
            inputs = sorted(self.plan.inputs, key=lambda x: x[0])  # stable: recorded order within a cycle
            i_in = 0
            clock = Clock()
            for k in range(self.plan.first_cycle, self.plan.last_cycle + 1):
                while i_in < len(inputs) and inputs[i_in][0] <= k:
                    self._deliver(node, executor, group, pub_walk, switch, inputs[i_in])
                    i_in += 1
                data = self.plan.sensors[k]
                clock.clock = self.decode(T.HW_SENSORS, data).header.stamp
                self._publish_sample(pub_clock, pub_sensors, clock, data)
                divergence = self._await(k, executor, group, lambda: self._publish_sample(pub_clock, pub_sensors,
                                                                                          clock, data))
                self.cycles_run += 1
                if divergence is not None:
                    return divergence
                progress.update(self.cycles_run)   # prints at most twice a second: one clock read a cycle
            return None
        finally:
            self.t_end = time.monotonic()
            if progress is not None:
                progress.update(self.cycles_run, force=True)
                progress.close()
            if executor is not None:
                executor.shutdown()
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown(context=ctx)

    def _on_output(self, topic: str, data: bytes) -> None:
        self.collector.on_output(topic, cycle_of(self.decode(topic, data)), bytes(data))

    @staticmethod
    def _publish_sample(pub_clock, pub_sensors, clock, data: bytes) -> None:
        pub_clock.publish(clock)
        pub_sensors.publish(data)

    def _await(self, k: int, executor, group, republish: Callable[[], None]) -> Optional[Divergence]:
        """Spin until every recorded output of cycle k is in (re-publishing the sample each second), then compare."""
        start = last = time.monotonic()
        while not self.collector.complete(k):
            executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            if now - last > 1.0:
                group.check_alive()
                republish()   # a sample lost while the endpoints were still matching
                last = now
            if now - start > self.answer_timeout_s:
                break
        return self.collector.flush(k)

    def _wait_connected(self, node, executor, group, switch) -> None:
        """Until this node's endpoints are matched with the fresh nodes' (and the service is up, if needed).

        The links between the nodes are not checked from here (composed nodes may deliver them
        in-process); a sample one of them misses while still matching is re-published by ``_await``,
        and the nodes answer a re-published sample again."""
        from rabbit_control.graph.processes import LaunchError
        need_subs = {T.HW_SENSORS: 1, T.CLOCK: 1}
        deadline = time.monotonic() + self.connect_timeout_s
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
            group.check_alive()
            crowd = [t for t in (T.HW_SENSORS, *self.plan.outputs) if node.count_publishers(t) > 1]
            if crowd:
                raise LaunchError(f"ROS domain {self._domain}: more than one publisher on {', '.join(crowd)}: another "
                                  "graph shares the domain, so the re-run would not be isolated")
            ok = all(node.count_publishers(t) >= 1 for t in self.plan.outputs)
            ok = ok and all(node.count_subscribers(t) >= n for t, n in need_subs.items())
            ok = ok and (switch is None or switch.service_is_ready())
            if ok:
                settle = time.monotonic() + 0.3
                while time.monotonic() < settle:
                    executor.spin_once(timeout_sec=0.05)
                return
        raise LaunchError(f"the fresh control nodes did not connect within {self.connect_timeout_s:.0f} s; "
                          f"see the logs in {group.log_dir}")

    def _deliver(self, node, executor, group, pub_walk, switch, item: Tuple[int, str, bytes]) -> None:
        """A recorded user input, before the sample it preceded; given time to arrive."""
        _, topic, data = item
        if topic == T.GAIT_COMMAND:
            from rabbit_msgs.srv import SwitchGait
            name = self.decode(T.GAIT_COMMAND, data).data
            fut = switch.call_async(SwitchGait.Request(gait=name))
            deadline = time.monotonic() + self.answer_timeout_s
            while not fut.done() and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.05)
                group.check_alive()
            if not fut.done():
                raise RecordingError(f"replaying the gait switch to {name!r}: the fresh hzd_controller did not answer")
        else:
            pub_walk.publish(data)
        settle = time.monotonic() + 0.2   # the controller's /rabbit/cmd/gait, or the walk command, reaching its node
        while time.monotonic() < settle:
            executor.spin_once(timeout_sec=0.02)


__all__ = ["run_replay", "run_verify"]


def _executor(ctx):
    """The bridge side's executor: rclpy's EventsExecutor (driven by spin_once, docs/ENVIRONMENT.md) unless
    RABBIT_VERIFY_EXECUTOR=single."""
    import rclpy
    if os.environ.get("RABBIT_VERIFY_EXECUTOR", "events") == "single":
        return rclpy.executors.SingleThreadedExecutor(context=ctx)
    from rclpy.experimental import EventsExecutor
    return EventsExecutor(context=ctx)
