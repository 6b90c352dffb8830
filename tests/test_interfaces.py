"""Every rabbit_msgs interface crosses a process boundary intact (DDS, CDR, typesupport)."""
import os
import subprocess
import sys
import textwrap
import time

import pytest

pytestmark = pytest.mark.graph

# Values chosen so that every field differs from its default.
FILL = textwrap.dedent('''
    import numpy as np
    from rabbit_msgs import msg as M
    def fill(name):
        m = getattr(M, name)()
        m.header.stamp.sec = 12; m.header.stamp.nanosec = 345000; m.header.frame_id = "rabbit"
        for field, typ in m.get_fields_and_field_types().items():
            if field == "header":
                continue
            v = getattr(m, field)
            if typ.startswith("uint") or typ.startswith("int"):
                setattr(m, field, 7 if "[" not in typ else [3, -4, 5, -6][:len(v)] if typ.startswith("int") else [3, 4][:len(v)])
            elif typ.startswith("double") or typ.startswith("float"):
                setattr(m, field, 0.125 if "[" not in typ else [0.5 + i for i in range(len(v))])
            elif typ == "boolean":
                setattr(m, field, True)
            elif typ.startswith("boolean["):
                setattr(m, field, [True, False])
            elif typ == "string":
                setattr(m, field, "text é")
            elif typ.startswith("sequence<string"):
                setattr(m, field, ["impact left", "slip right"])
            elif typ == "geometry_msgs/Vector3":
                v.x, v.y, v.z = 1.5, 0.0, -2.5
            else:
                raise AssertionError(f"test does not know how to fill {name}.{field}: {typ}")
        return m
''')

PUBLISHER = FILL + textwrap.dedent('''
    import sys, time, rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy
    names = sys.argv[1:]
    rclpy.init()
    node = rclpy.create_node("interface_pub")
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pubs = {n: node.create_publisher(getattr(M, n), "/test/" + n, qos) for n in names}
    for n, p in pubs.items():
        p.publish(fill(n))
    end = time.monotonic() + 20
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.1)
    rclpy.shutdown()
''')

TYPES = ["RawSensors", "MotorCommand", "ContactState", "HybridState", "GaitPhase", "HzdStatus", "PlantState",
         "Push", "BridgeStatus"]


def test_every_rabbit_msgs_type_round_trips_between_two_processes(ros_domain, tmp_path):
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rabbit_msgs import msg as M

    ns = {}
    exec(FILL, ns)
    script = tmp_path / "pub.py"
    script.write_text(PUBLISHER)
    proc = subprocess.Popen([sys.executable, str(script), *TYPES], env=os.environ.copy())
    got = {}
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        node = rclpy.create_node("interface_sub", context=ctx)
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        for n in TYPES:
            node.create_subscription(getattr(M, n), "/test/" + n, lambda m, n=n: got.setdefault(n, m), qos)
        executor = rclpy.executors.SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        deadline = time.monotonic() + 20
        while len(got) < len(TYPES) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
    finally:
        rclpy.shutdown(context=ctx)
        proc.kill()
        proc.wait()
    assert sorted(got) == sorted(TYPES), f"not received: {set(TYPES) - set(got)}"
    for n in TYPES:
        assert got[n] == ns["fill"](n), n


def test_switch_gait_service_type_is_generated():
    from rabbit_msgs.srv import SwitchGait
    req = SwitchGait.Request(gait="walk_0p75")
    assert req.gait == "walk_0p75"
    assert "accepted" in SwitchGait.Response.get_fields_and_field_types()
