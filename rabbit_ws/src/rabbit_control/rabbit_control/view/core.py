"""The live view's core (rclpy-free): what goes out to Foxglove and how it is encoded.

Every channel is what Foxglove expects of ROS 2 data: message encoding ``cdr``, schema
encoding ``ros2msg`` with the full definition, exactly as in the bags
(rabbit_control.recording.schema builds those texts for the recorder and here).

- the graph's topics (rabbit_runtime.topics.RECORDED, less ``/rabbit/sim/plant`` unless
  asked: the bridge only computes it when subscribed) are forwarded as received, the
  newest message per topic at the display rate (the node's display timer);
- ``/robot_description`` (std_msgs/msg/String): the installed URDF, as ROS publishes it;
- ``/tf`` (tf2_msgs/msg/TFMessage, encoded here: tf2 has no wheels): every link's pose in
  ``world`` from the ground truth (/rabbit/sim/joint_states, frames ``truth/<link>``) and
  from the estimator (/rabbit/state, frames ``estimate/<link>``), by Pinocchio's forward
  kinematics (rabbit_description.model), side by side in one 3D panel.

The server is the maintained foxglove-sdk (``import foxglove``), bound to 127.0.0.1:8765
by default. ``layout.json`` next to this file is a ready-made Foxglove layout.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np

from rabbit_runtime import topics

TF_TOPIC = "/tf"
ROBOT_DESCRIPTION_TOPIC = "/robot_description"
TF_TYPE = "tf2_msgs/msg/TFMessage"
STRING_TYPE = "std_msgs/msg/String"
TRUTH_PREFIX = "truth/"
ESTIMATE_PREFIX = "estimate/"
WORLD = "world"
LAYOUT_FILE = Path(__file__).resolve().parent / "layout.json"

# Topics the view leaves out unless asked: computed by the bridge only when subscribed.
ON_REQUEST = (topics.SIM_PLANT,)
LATCHED = (topics.SIM_STATUS, topics.GAIT_COMMAND, topics.SIM_START, topics.RECORDER_READY)
CDR_HEADER = b"\x00\x01\x00\x00"   # CDR, little endian


def default_topics() -> Dict[str, str]:
    """{topic: pkg/msg/Type} the view forwards by default, each named as in the default namespace
    (the channel names, whatever the graph's namespace: the layout's)."""
    return {topics.resolve(t): ty for t, ty in topics.RECORDED.items() if t not in ON_REQUEST}


def tf_schema_text() -> str:
    """tf2_msgs/msg/TFMessage's ros2msg text, nested definitions expanded as rosbag2 does."""
    from rabbit_control.recording.schema import DELIMITER, message_definition
    ts = message_definition("geometry_msgs/msg/TransformStamped")
    return ("geometry_msgs/TransformStamped[] transforms\n" + "\n" + DELIMITER
            + "MSG: geometry_msgs/TransformStamped\n" + ts.text)


# ---- CDR, little endian, by hand (the types rclpy cannot build here) ---------------------
class _Cdr:
    def __init__(self) -> None:
        self.buf = bytearray(CDR_HEADER)

    def _align(self, n: int) -> None:
        pad = (-(len(self.buf) - 4)) % n
        self.buf += b"\x00" * pad

    def u32(self, v: int) -> None:
        self._align(4)
        self.buf += struct.pack("<I", v)

    def i32(self, v: int) -> None:
        self._align(4)
        self.buf += struct.pack("<i", v)

    def f64s(self, vs: Sequence[float]) -> None:
        self._align(8)
        self.buf += struct.pack(f"<{len(vs)}d", *vs)

    def string(self, s: str) -> None:
        b = s.encode("utf-8")
        self.u32(len(b) + 1)
        self.buf += b + b"\x00"


def encode_string(text: str) -> bytes:
    """std_msgs/msg/String as CDR."""
    c = _Cdr()
    c.string(text)
    return bytes(c.buf)


@dataclass(frozen=True)
class Transform:
    parent: str
    child: str
    translation: Tuple[float, float, float]
    rotation: Tuple[float, float, float, float]   # x, y, z, w


def encode_tf(transforms: Iterable[Transform], stamp_ns: int) -> bytes:
    """tf2_msgs/msg/TFMessage as CDR (every transform stamped ``stamp_ns``)."""
    items = list(transforms)
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    c = _Cdr()
    c.u32(len(items))
    for t in items:
        c.i32(sec)
        c.u32(nsec)
        c.string(t.parent)
        c.string(t.child)
        c.f64s(t.translation)
        c.f64s(t.rotation)
    return bytes(c.buf)


def clock_ns(cdr: bytes) -> Optional[int]:
    """rosgraph_msgs/msg/Clock CDR -> nanoseconds (None if too short)."""
    if len(cdr) < 12:
        return None
    sec, nsec = struct.unpack_from("<iI", cdr, 4)
    return sec * 1_000_000_000 + nsec


class LinkPoses:
    """Every URDF link's pose in ``world`` for a configuration q (Pinocchio forward kinematics)."""

    def __init__(self, rabbit=None) -> None:
        import pinocchio as pin
        from rabbit_description.model import RabbitModel, installed_urdf_path
        self._pin = pin
        self.rabbit = rabbit if rabbit is not None else RabbitModel(urdf_path=installed_urdf_path())
        self.data = self.rabbit.create_data()
        m = self.rabbit.model
        self.frames = [(i, f.name) for i, f in enumerate(m.frames)
                       if f.type in (pin.FrameType.BODY,) and f.name not in ("universe",)]

    def transforms(self, q: Sequence[float], prefix: str) -> List[Transform]:
        pin = self._pin
        qa = np.asarray(q, dtype=float)
        self.rabbit.forward(self.data, qa)
        out = [Transform(WORLD, prefix + WORLD, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))]
        for i, name in self.frames:
            if name == WORLD:
                continue
            o = self.data.oMf[i]
            x, y, z, w = pin.Quaternion(o.rotation).coeffs()
            out.append(Transform(WORLD, prefix + name, tuple(float(v) for v in o.translation),
                                 (float(x), float(y), float(z), float(w))))
        return out


class ViewServer:
    """The Foxglove WebSocket server and its channels (foxglove-sdk), fed by the node or a replay."""

    def __init__(self, topic_types: Dict[str, str], *, host: str = "127.0.0.1", port: int = 8765,
                 name: str = "rabbit live view") -> None:
        import foxglove
        from rabbit_control.recording.schema import message_definition
        self._foxglove = foxglove
        self.context = foxglove.Context()
        self.channels: Dict[str, object] = {}
        for topic, type_name in sorted(topic_types.items()):
            d = message_definition(type_name)
            self._add(topic, d.name, d.text)
        self._add(TF_TOPIC, TF_TYPE, tf_schema_text())
        self._add(ROBOT_DESCRIPTION_TOPIC, STRING_TYPE, message_definition(STRING_TYPE).text)
        self.server = foxglove.start_server(name=name, host=host, port=port, context=self.context,
                                            capabilities=[foxglove.Capability.Time])
        self.port = self.server.port
        self.sent = 0

    def _add(self, topic: str, schema_name: str, text: str) -> None:
        fx = self._foxglove
        self.channels[topic] = fx.Channel(
            topic, schema=fx.Schema(name=schema_name, encoding="ros2msg", data=text.encode("utf-8")),
            message_encoding="cdr", context=self.context)

    def send(self, topic: str, data: bytes, log_ns: int) -> None:
        ch = self.channels.get(topic)
        if ch is not None:
            ch.log(bytes(data), log_time=int(log_ns))
            self.sent += 1

    def time(self, ns: int) -> None:
        self.server.broadcast_time(int(ns))

    def stop(self) -> None:
        self.server.stop()


def robot_description_text() -> str:
    from rabbit_description.model import installed_urdf_path
    return installed_urdf_path().read_text(encoding="utf-8")


__all__ = ["TF_TOPIC", "ROBOT_DESCRIPTION_TOPIC", "TRUTH_PREFIX", "ESTIMATE_PREFIX", "LAYOUT_FILE", "Transform",
           "encode_tf", "encode_string", "clock_ns", "LinkPoses", "ViewServer", "default_topics",
           "tf_schema_text", "robot_description_text", "LATCHED"]
