"""Node `live_view`: the running graph over the Foxglove WebSocket protocol (issue 14, "watch it walk").

    ros2 run rabbit_control live_view [--ros-args -p host:=127.0.0.1 -p port:=8765 -p display_rate_hz:=30]

Open Foxglove, "Open connection", Foxglove WebSocket, ``ws://127.0.0.1:8765``, and import the
layout ``share/rabbit_control/view/layout.json`` (3D model of the ground truth and of the
estimate side by side, h_d vs h of seed Fig. 17, torques, phase, the bridge's deadline and
watchdog counters). Channels: every graph topic as received (``cdr`` + ``ros2msg``, as in
the bags), ``/robot_description`` (the installed URDF) and ``/tf`` (frames ``truth/<link>``
from /rabbit/sim/joint_states and ``estimate/<link>`` from /rabbit/state, in ``world``);
rabbit_control.view.core.

It never takes CPU from the control path: its subscriptions are best effort, depth 1
(latched topics: reliable, transient local, depth 1), never served by an executor; a
wall-clock timer at ``display_rate_hz`` takes the newest message of each topic (the
reader's history keeps nothing older) and forwards it; it runs at normal priority and
sets no CPU affinity. Log time and the server's time are the graph's sim time (/clock).
"""
from __future__ import annotations

from typing import Dict, Optional

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from rabbit_control.nodes.recorder import message_class
from rabbit_control.nodes.specs import LIVE_VIEW, LiveViewConfig
from rabbit_control.view import core
from rabbit_description.urdf import JOINT_NAMES
from rabbit_runtime import topics
from rabbit_runtime.lean import RawTakes
from rabbit_runtime.node import with_graph_clock
from rabbit_runtime.params import check_overrides, declare_spec

SAMPLED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                     durability=DurabilityPolicy.VOLATILE)
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def served_topics(config: LiveViewConfig) -> Dict[str, str]:
    """{channel: pkg/msg/Type}: the graph's topics by their names in the default namespace (the node
    subscribes to them in its own: ``topics.local``), other topics as given."""
    wanted = core.default_topics()
    if config.include_plant:
        wanted[topics.resolve(topics.SIM_PLANT)] = topics.RECORDED[topics.SIM_PLANT]
    for t in config.topics:
        name, _, type_name = t.partition(":=")
        graph = topics.local(name)
        if name and (type_name or graph in topics.RECORDED):
            wanted[topics.resolve(graph)] = type_name or topics.RECORDED[graph]
    return wanted


class LiveViewNode(Node):
    """Raw, unserved subscriptions; a timer forwards the newest of each to the ViewServer."""

    def __init__(self, config: Optional[LiveViewConfig] = None, **kwargs):
        kwargs.setdefault("automatically_declare_parameters_from_overrides", False)
        kwargs["cli_args"] = with_graph_clock(kwargs.get("cli_args"))   # on sim time: the graph's clock
        super().__init__("live_view", **kwargs)
        if config is None:
            config = declare_spec(self, LIVE_VIEW)[LiveViewConfig]
            check_overrides([self])
        self.config = config
        wanted = served_topics(config)
        self.view = core.ViewServer(wanted, host=config.host, port=config.port)
        self.poses = core.LinkPoses()
        self._urdf = core.encode_string(core.robot_description_text())
        self._takes_node = rclpy.create_node("live_view_takes", namespace=self.get_namespace(), context=self.context,
                                             start_parameter_services=False, enable_rosout=False,
                                             cli_args=with_graph_clock())
        self._takes = RawTakes(self._takes_node)   # taken by the display timer (tick): the newest of each
        self._newest: Dict[str, bytes] = {}
        for name, type_name in sorted(wanted.items()):
            qos = LATCHED if topics.local(name) in core.LATCHED else SAMPLED
            self._takes.add(message_class(type_name), topics.local(name), qos,
                            lambda data, _info, name=name: self._newest.__setitem__(name, data))
        self._truth_cls = message_class(topics.RECORDED[topics.SIM_JOINT_STATES])
        self._state_cls = message_class(topics.RECORDED[topics.STATE])
        self._clock, self._truth, self._state = (topics.resolve(t) for t in (topics.CLOCK, topics.SIM_JOINT_STATES,
                                                                              topics.STATE))
        self.sim_ns = 0
        self.truth_q = None
        self.estimate_q = None
        self.ticks = 0
        self.forwarded = 0
        from rclpy.clock import Clock, ClockType
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0 / config.display_rate_hz, self.tick, clock=steady)
        self.create_timer(1.0, self._describe, clock=steady)
        self._describe()
        if config.port_file:
            from pathlib import Path
            Path(config.port_file).write_text(f"{self.view.port}\n")
        self.get_logger().info(f"serving {len(wanted)} topics, /tf and /robot_description on "
                               f"ws://{config.host}:{self.view.port} at {config.display_rate_hz:g} Hz")

    def _describe(self) -> None:   # re-sent once a second: a client connecting later gets the model too
        self.view.send(core.ROBOT_DESCRIPTION_TOPIC, self._urdf, self.sim_ns)

    def tick(self) -> None:
        """Take the newest message of every topic; forward them, then the frames they give."""
        from rclpy.serialization import deserialize_message
        self._newest = newest = {}
        self._takes.take_all()
        clock = newest.get(self._clock)
        if clock is not None:
            self.sim_ns = core.clock_ns(clock) or self.sim_ns
        for name, data in newest.items():
            self.view.send(name, data, self.sim_ns)
            self.forwarded += 1
        fresh = False
        if self._truth in newest:
            js = deserialize_message(newest[self._truth], self._truth_cls)
            pos = dict(zip(js.name, js.position))
            if all(n in pos for n in JOINT_NAMES):
                self.truth_q, fresh = [pos[n] for n in JOINT_NAMES], True
        if self._state in newest:
            st = deserialize_message(newest[self._state], self._state_cls)
            self.estimate_q, fresh = list(st.q), True
        if fresh:   # both robots in every /tf message (each at its newest configuration)
            frames = []
            if self.truth_q is not None:
                frames += self.poses.transforms(self.truth_q, core.TRUTH_PREFIX)
            if self.estimate_q is not None:
                frames += self.poses.transforms(self.estimate_q, core.ESTIMATE_PREFIX)
            self.view.send(core.TF_TOPIC, core.encode_tf(frames, self.sim_ns), self.sim_ns)
        if self.sim_ns:
            self.view.time(self.sim_ns)
        self.ticks += 1

    def destroy_node(self):
        try:
            self.view.stop()
        finally:
            self._takes_node.destroy_node()
            super().destroy_node()


def serve_in_thread(*, host: str = "127.0.0.1", port: int = 8765, display_rate_hz: float = 30.0):
    """The live view in this process on its own context and thread (`rabbit replay FILE --view`).
    Returns a stop() callable."""
    import threading
    from rclpy.executors import SingleThreadedExecutor
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = LiveViewNode(LiveViewConfig(host=host, port=port, display_rate_hz=display_rate_hz), context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    th = threading.Thread(target=lambda: _spin(ex, ctx), name="live_view", daemon=True)
    th.start()
    print(f"live view: ws://{host}:{node.view.port} (Foxglove; layout {core.LAYOUT_FILE})")

    def stop() -> None:
        rclpy.try_shutdown(context=ctx)
        th.join(timeout=5)
        node.destroy_node()
    return stop


def _spin(ex, ctx) -> None:
    try:
        while ctx.ok():
            ex.spin_once(timeout_sec=0.1)
    except Exception:  # noqa: BLE001 - shut down while spinning
        pass


def _cannot_serve(exc: Exception) -> Optional[str]:
    if "address" in str(exc).lower():
        return f"cannot serve: {exc} (another live view? -p port:=...)"
    return None


def main(args=None) -> int:
    from rabbit_runtime.executor import run_main
    return run_main("live_view", LIVE_VIEW, LiveViewNode, rclpy.spin, args, explain=_cannot_serve)


if __name__ == "__main__":
    raise SystemExit(main())
