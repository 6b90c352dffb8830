"""Node `replayer`: a recording published back onto the graph, with its original timing.

    ros2 run rabbit_control replayer --ros-args -p bag:=run.mcap [-p rate:=0.5] [-p loop:=true]
        [-p topics:="[/rabbit/hw/sensors]"] [-p "remap:=['/rabbit/hw/sensors:=/replay/sensors']"]
        [-p as_fast_as_possible:=true] [-p clock:=bag|log_time|none] [-p wait_for_subscribers:=true]

Every recorded topic (or those in ``topics``) is published with its recorded type, as the
recorded CDR bytes (never deserialised), on a publisher offering the recorded QoS
(reliable / transient local only where every recorded profile was). Message i is sent
``(log_time_i - log_time_0) / rate`` after the start, or at once with
``as_fast_as_possible``; ``loop`` starts over at the end. (The remap items must be quoted
in the list: ``:=`` is not a plain YAML scalar.) /clock: the recorded /clock
messages (``bag``, the default), a /clock generated from the log times (``log_time``;
the recorded one is not played), or none. ``remap`` entries ``OLD:=NEW`` publish a
recorded topic under another name. ``wait_for_subscribers``: start only once every
played topic has a subscriber (at most ``wait_timeout_s``). A damaged file is refused
unless ``recover`` (then its readable prefix is played). The node exits when the
recording has been played and reliable subscribers acknowledged it (at most 5 s; Fast DDS
acknowledges on its heartbeat, about 3 s).
The scheduling is rabbit_control.recording.playback.Playback.
"""
from __future__ import annotations

import time
from typing import Dict, List, Optional

import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from rabbit_control.recording.playback import Playback, rclpy_qos_settings
from rabbit_control.nodes.recorder import message_class
from rabbit_control.recording.reader import BagReader
from rabbit_description.errors import ParameterError, RabbitError
from rabbit_runtime.params import check_overrides, declare_spec
from rabbit_control.nodes.specs import REPLAYER, ReplayConfig


def _qos(profiles) -> QoSProfile:
    rel, dur, depth = rclpy_qos_settings(profiles)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if rel == "reliable" else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if dur == "transient_local"
                      else DurabilityPolicy.VOLATILE)


class ReplayerNode(Node):
    """The shell: parameters -> Playback; one publisher per played topic; ``play()`` runs the passes."""

    def __init__(self, config: Optional[ReplayConfig] = None, **kwargs):
        kwargs.setdefault("automatically_declare_parameters_from_overrides", False)
        super().__init__("replayer", **kwargs)
        if config is None:
            config = declare_spec(self, REPLAYER)[ReplayConfig]
            check_overrides([self])
        if not config.bag:
            raise ParameterError("node 'replayer': parameter 'bag' (the recording to play) is required")
        self.config = config
        reader = BagReader(config.bag, recover=config.recover)
        for d in reader.damage:
            self.get_logger().warning(f"damaged recording: {d}; playing the readable prefix")
        self.playback = Playback(reader, rate=config.rate, fast=config.as_fast_as_possible,
                                 topics=config.topics or None, remap=config.remap, clock=config.clock)
        self._pubs: Dict[str, object] = {}
        for pt in self.playback.topics.values():
            if pt.topic not in self._pubs:
                self._pubs[pt.topic] = self.create_publisher(message_class(pt.type_name), pt.topic, _qos(pt.qos_profiles))
        if config.clock == "log_time":
            from rosgraph_msgs.msg import Clock
            self._clock_msg = Clock()
            self._pubs[self.playback.clock_topic] = self.create_publisher(
                Clock, self.playback.clock_topic, QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
        self.counts: Dict[str, int] = {t: 0 for t in self._pubs}
        self.passes = 0
        self.play_s = 0.0   # wall time from the first message to the end of the last pass [s]
        meta = reader.rosbag2_metadata or {}
        self.recorded_s = meta.get("duration", {}).get("nanoseconds", 0) * 1e-9  # 0 when unknown (damaged file)

    def _ok(self) -> bool:
        return self.context.ok()

    def _sleep_until(self, t: float) -> bool:
        while self._ok():
            left = t - time.monotonic()
            if left <= 0:
                return True
            time.sleep(min(left, 0.05))
        return False

    def wait_for_subscribers(self) -> None:
        deadline = time.monotonic() + self.config.wait_timeout_s
        while self._ok():
            lonely = [t for t, pub in self._pubs.items() if pub.get_subscription_count() < 1]
            if not lonely:
                return
            if time.monotonic() > deadline:
                raise RabbitError(f"node 'replayer': no subscriber on {', '.join(sorted(lonely))} after "
                                  f"{self.config.wait_timeout_s:g} s (wait_for_subscribers)")
            time.sleep(0.05)

    def play(self) -> Dict[str, int]:
        """Publish the recording (every pass when looping) until done or shut down; counts per topic."""
        cfg = self.config
        log = self.get_logger()
        log.info(f"playing {cfg.bag}: {len(self.playback.topics)} topics"
                 + (" as fast as possible" if cfg.as_fast_as_possible else f" at rate {cfg.rate:g}")
                 + (", looping" if cfg.loop else ""))
        if cfg.wait_for_subscribers:
            self.wait_for_subscribers()
        start = time.monotonic() + cfg.delay_s
        if not self._sleep_until(start):
            return self.counts
        self.play_s = 0.0
        while self._ok():
            t0 = time.monotonic()
            for item in self.playback.schedule():
                if not cfg.as_fast_as_possible and not self._sleep_until(t0 + item.due_s):
                    return self.counts
                if not self._ok():
                    return self.counts
                if item.generated_clock:
                    self._clock_msg.clock.sec, self._clock_msg.clock.nanosec = divmod(item.log_time_ns, 1_000_000_000)
                    self._pubs[item.topic].publish(self._clock_msg)
                else:
                    self._pubs[item.topic].publish(item.data)
                self.counts[item.topic] += 1
            self.passes += 1
            self.play_s = time.monotonic() - start
            if not cfg.loop:
                break
        self._drain()
        log.info(f"played {sum(self.counts.values())} messages in {self.passes} pass(es)")
        return self.counts

    def _drain(self, timeout_s: float = 5.0) -> None:
        """Let reliable subscribers acknowledge what was sent before the process ends."""
        deadline = time.monotonic() + timeout_s
        for pub in self._pubs.values():
            if pub.qos_profile.reliability == ReliabilityPolicy.RELIABLE and self._ok():
                pub.wait_for_all_acked(Duration(nanoseconds=max(0, int((deadline - time.monotonic()) * 1e9))))


def play_in_process(bag: str, *, rate: float = 1.0, recover: bool = False, topics: Optional[List[str]] = None,
                    remap: Optional[List[str]] = None, loop: bool = False, fast: bool = False, clock: str = "bag",
                    delay_s: float = 0.0, quiet: bool = False) -> int:
    """`rabbit replay FILE`: the replayer in this process, on this environment's ROS domain."""
    cfg = ReplayConfig(bag=bag, rate=float(rate), as_fast_as_possible=fast, topics=tuple(topics or ()),
                       remap=tuple(remap or ()), loop=loop, clock=clock, recover=recover, delay_s=delay_s)
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = None
    try:
        node = ReplayerNode(cfg, context=ctx)
        counts = node.play()
        if not quiet:
            print(f"replay: {bag}: published {sum(counts.values())} messages on {len(counts)} topics "
                  f"in {node.passes} pass(es), {node.play_s:.2f} s"
                  + (f" (recorded span {node.recorded_s:.2f} s)" if node.recorded_s else ""))
        return 0
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def main(args=None) -> int:
    from rabbit_runtime.executor import run_main
    return run_main("replayer", REPLAYER, ReplayerNode, ReplayerNode.play, args)


if __name__ == "__main__":
    raise SystemExit(main())
