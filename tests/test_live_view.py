"""The live view (issue 14): a Foxglove WebSocket client watches a lockstep walk.

`ros2 run rabbit_control live_view` and `rabbit walk --start orbit --steps 4` run as
processes in one ROS domain; a WebSocket client written here with the stdlib (foxglove-sdk
brings no client) speaks the Foxglove protocol (subprotocol foxglove.sdk.v1), subscribes to
/tf, the ground-truth joint states, the commands and /robot_description, decodes each
message with the schema the server advertised (mcap_ros2's ros2msg/CDR decoder), and sees
the robot advance.
"""
from __future__ import annotations

import base64
import json
import os
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.graph

ROOT = Path(__file__).resolve().parents[1]


class WsClient:
    """A minimal WebSocket client (RFC 6455, client side: masked frames, no extensions)."""

    def __init__(self, host: str, port: int, subprotocol: str = "foxglove.sdk.v1", timeout: float = 10.0):
        self.sock = socket.create_connection((host, port), timeout=timeout)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f"GET / HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\n"
                           f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
                           f"Sec-WebSocket-Protocol: {subprotocol}\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(1)
            if not chunk:
                raise ConnectionError("closed during the handshake")
            head += chunk
        if b" 101 " not in head.split(b"\r\n", 1)[0]:
            raise ConnectionError(f"handshake refused: {head.decode(errors='replace')}")

    def _read(self, n: int) -> bytes:
        buf = b""
        while len(buf) < n:
            chunk = self.sock.recv(n - len(buf))
            if not chunk:
                raise ConnectionError("connection closed")
            buf += chunk
        return buf

    def recv(self):
        """One message: (is_text, payload). Pings are answered here."""
        data, first_op = b"", None
        while True:
            b0, b1 = self._read(2)
            op, n = b0 & 0x0F, b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._read(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._read(8))[0]
            mask = self._read(4) if b1 & 0x80 else None
            payload = self._read(n)
            if mask:
                payload = bytes(c ^ mask[i % 4] for i, c in enumerate(payload))
            if op == 0x9:
                self._send(0xA, payload)
                continue
            if op == 0xA:
                continue
            if op == 0x8:
                raise ConnectionError("server closed the connection")
            if op:
                first_op = op
            data += payload
            if b0 & 0x80:
                return first_op == 0x1, data

    def _send(self, op: int, payload: bytes) -> None:
        mask, n = os.urandom(4), len(payload)
        head = bytes([0x80 | op])
        if n < 126:
            head += bytes([0x80 | n])
        elif n < 65536:
            head += bytes([0x80 | 126]) + struct.pack(">H", n)
        else:
            head += bytes([0x80 | 127]) + struct.pack(">Q", n)
        self.sock.sendall(head + mask + bytes(c ^ mask[i % 4] for i, c in enumerate(payload)))

    def send_json(self, obj) -> None:
        self._send(0x1, json.dumps(obj).encode())

    def close(self) -> None:
        try:
            self._send(0x8, b"")
        except OSError:
            pass
        self.sock.close()


def _decoders(channels):
    from mcap_ros2._dynamic import generate_dynamic
    return {c["id"]: (c["topic"], generate_dynamic(c["schemaName"], c["schema"])[c["schemaName"]])
            for c in channels}


def test_layout_is_valid_json_and_names_served_topics():
    from rabbit_control.view.core import LAYOUT_FILE, default_topics
    layout = json.loads(LAYOUT_FILE.read_text())
    assert any(k.startswith("3D!") for k in layout["configById"])
    text = LAYOUT_FILE.read_text()
    for t in ("/rabbit/hzd/status.h_desired", "/rabbit/hzd/status.h_actual", "/rabbit/hw/command.effort",
              "/rabbit/phase", "/rabbit/sim/status", "/robot_description", "truth/", "estimate/"):
        assert t in text, t
    assert {"/rabbit/hzd/status", "/rabbit/hw/command", "/rabbit/phase", "/rabbit/sim/status"} <= set(default_topics())


def test_tf_encoding_decodes_with_the_advertised_schema():
    import numpy as np
    from mcap_ros2._dynamic import generate_dynamic
    from rabbit_control.view.core import LinkPoses, encode_tf, tf_schema_text
    lp = LinkPoses()
    q = np.array([0.3, 0.0, 0.1, 0.2, 0.3, -0.2, 0.1])
    ts = lp.transforms(q, "truth/")
    msg = generate_dynamic("tf2_msgs/msg/TFMessage", tf_schema_text())["tf2_msgs/msg/TFMessage"](
        encode_tf(ts, 3_001_500_000))
    byname = {t.child_frame_id: t for t in msg.transforms}
    assert byname["truth/hip"].header.frame_id == "world"
    assert byname["truth/hip"].header.stamp.sec == 3 and byname["truth/hip"].header.stamp.nanosec == 1_500_000
    assert byname["truth/hip"].transform.translation.x == pytest.approx(0.3)
    r = byname["truth/torso"].transform.rotation
    assert (r.x, r.z) == (0.0, 0.0) and r.y == pytest.approx(np.sin(0.05)) and r.w == pytest.approx(np.cos(0.05))


def test_a_foxglove_client_watches_the_robot_walk(tmp_path, ros_domain):
    from rabbit_control.graph.processes import ProcessGroup
    from rabbit_control.recording.schema import message_definition
    from rabbit_control.view.core import tf_schema_text
    port_file = tmp_path / "port"
    with ProcessGroup(tmp_path / "logs") as group:
        view = group.start("live_view", "rabbit_control", "live_view",
                           ["--ros-args", "-p", "port:=0", "-p", f"port_file:={port_file}"])
        deadline = time.monotonic() + 60
        while not port_file.exists():
            group.check_alive()
            assert time.monotonic() < deadline, "the live view did not start serving"
            time.sleep(0.1)
        port = int(port_file.read_text())
        client = WsClient("127.0.0.1", port)
        channels = []
        while True:   # serverInfo, then the advertisements
            is_text, data = client.recv()
            assert is_text
            msg = json.loads(data)
            if msg["op"] == "advertise":
                channels += msg["channels"]
                if {"/tf", "/rabbit/hw/command", "/rabbit/sim/joint_states", "/robot_description"} <= \
                        {c["topic"] for c in channels}:
                    break
        for c in channels:   # ROS 2 data as Foxglove expects it, schemas as in the bags
            assert (c["encoding"], c["schemaEncoding"]) == ("cdr", "ros2msg"), c
            if c["topic"] == "/tf":
                assert c["schemaName"] == "tf2_msgs/msg/TFMessage" and c["schema"] == tf_schema_text()
            else:
                assert c["schema"] == message_definition(c["schemaName"]).text, c["topic"]
        wanted = [c for c in channels if c["topic"] in ("/tf", "/rabbit/hw/command", "/rabbit/sim/joint_states",
                                                        "/robot_description")]
        client.send_json({"op": "subscribe", "subscriptions": [{"id": i, "channelId": c["id"]}
                                                               for i, c in enumerate(wanted)]})
        decode = {i: (c["topic"], _decoders([c])[c["id"]][1]) for i, c in enumerate(wanted)}
        walk = subprocess.Popen([sys.executable, "-m", "rabbit_control.cli", "walk", "--start", "orbit",
                                 "--steps", "4"], cwd=tmp_path, env=dict(os.environ),
                                stdout=open(tmp_path / "walk.log", "wb"), stderr=subprocess.STDOUT,
                                start_new_session=True)
        got = {t: [] for t, _ in decode.values()}
        hip_x = []
        estimates = 0
        try:
            client.sock.settimeout(5.0)
            deadline = time.monotonic() + 600
            while walk.poll() is None and time.monotonic() < deadline:
                try:
                    is_text, data = client.recv()
                except socket.timeout:
                    continue
                if is_text or data[0] != 0x01:   # 0x01 = message data; 0x02 = time
                    continue
                sub, ts = struct.unpack_from("<IQ", data, 1)
                topic, dec = decode[sub]
                m = dec(data[13:])
                got[topic].append(ts)
                if topic == "/tf":
                    frames = {t.child_frame_id: t for t in m.transforms}
                    if "truth/hip" in frames:
                        hip_x.append(frames["truth/hip"].transform.translation.x)
                        assert "truth/left_foot" in frames and "truth/torso_tip" in frames
                    estimates += "estimate/hip" in frames
                elif topic == "/rabbit/hw/command":
                    assert len(m.effort) == 4
                elif topic == "/rabbit/sim/joint_states":
                    assert list(m.name)[:1] == ["base_x"]
                elif topic == "/robot_description":
                    assert "<robot" in m.data
            walk.wait(timeout=60)
        finally:
            if walk.poll() is None:
                os.killpg(walk.pid, 15)
                walk.wait(timeout=30)
            client.close()
        assert walk.returncode == 0, (tmp_path / "walk.log").read_text()[-3000:]
        assert view.proc.poll() is None, "the live view died during the walk"
    counts = {t: len(v) for t, v in got.items()}
    print(f"live view: messages received per topic {counts}; truth hip x {hip_x[0]:.3f} -> {hip_x[-1]:.3f} m")
    assert min(counts.values()) >= 5, counts
    # the estimate beside the truth once the control nodes run (before, the bridge waits at sample 0)
    assert estimates >= 0.5 * counts["/tf"], (estimates, counts)
    assert len(hip_x) >= 20 and hip_x[-1] > hip_x[0] + 0.5, (hip_x[:3], hip_x[-3:])
    assert sum(b >= a for a, b in zip(hip_x, hip_x[1:])) >= 0.9 * (len(hip_x) - 1)  # forward, sample after sample


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_rabbit_replay_view_serves_a_recording(tmp_path, ros_domain):
    """`rabbit replay FILE --view PORT`: the bag played onto the graph and served by the same live view."""
    bag = tmp_path / "w.mcap"
    rec = subprocess.run([sys.executable, "-m", "rabbit_control.cli", "walk", "--start", "orbit", "--steps", "2",
                          "--container", "composed", "--record", str(bag)], cwd=tmp_path, capture_output=True,
                         timeout=600)
    assert rec.returncode == 0, rec.stdout[-2000:] + rec.stderr[-2000:]
    port = _free_port()
    play = subprocess.Popen([sys.executable, "-m", "rabbit_control.cli", "replay", str(bag), "--view", str(port),
                             "--delay", "3"], cwd=tmp_path, stdout=open(tmp_path / "replay.log", "wb"),
                            stderr=subprocess.STDOUT, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                client = WsClient("127.0.0.1", port)
                break
            except OSError:
                assert play.poll() is None and time.monotonic() < deadline, (tmp_path / "replay.log").read_text()
                time.sleep(0.2)
        channels = []
        while not {"/tf", "/rabbit/hzd/status"} <= {c["topic"] for c in channels}:
            is_text, data = client.recv()
            msg = json.loads(data)
            if msg["op"] == "advertise":
                channels += msg["channels"]
        tf = next(c for c in channels if c["topic"] == "/tf")
        client.send_json({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": tf["id"]}]})
        dec = _decoders([tf])[tf["id"]][1]
        client.sock.settimeout(5.0)
        xs, stamps = [], []
        while play.poll() is None:
            try:
                is_text, data = client.recv()
            except (socket.timeout, ConnectionError):
                continue
            if not is_text and data[0] == 0x01:
                frames = {t.child_frame_id: t for t in dec(data[13:]).transforms}
                if "truth/hip" in frames:
                    xs.append(frames["truth/hip"].transform.translation.x)
                    stamps.append(frames["truth/hip"].header.stamp.sec + frames["truth/hip"].header.stamp.nanosec * 1e-9)
        client.close()
        assert play.wait(timeout=60) == 0, (tmp_path / "replay.log").read_text()
    finally:
        if play.poll() is None:
            os.killpg(play.pid, 15)
            play.wait(timeout=30)
    print(f"replay --view: {len(xs)} /tf messages, truth hip x {xs[0]:.3f} -> {xs[-1]:.3f} m, "
          f"sim time {stamps[0]:.2f} -> {stamps[-1]:.2f} s")
    assert len(xs) >= 10 and xs[-1] > xs[0] + 0.3
    assert stamps[-1] > stamps[0]   # stamped with the recording's /clock
