"""A bag recorded by hand (`ros2 run rabbit_control recorder`, no params file) is verifiable: the
recorder asks the running control nodes for their parameters through their parameter services and
embeds them, so `rabbit replay --verify` starts its fresh nodes as the recorded ones were."""
import os
import signal
import subprocess
import sys
import time

import pytest

from rabbit_control.graph.processes import ProcessGroup
from rabbit_control.recording.plan import recorded_node_parameters
from rabbit_control.recording.reader import BagReader

pytestmark = [pytest.mark.graph]

NODES = ("encoder_driver", "estimator", "leg_commutation", "hzd_controller")


def test_a_hand_recorded_bag_carries_the_nodes_parameters_and_verifies(ros_domain, tmp_path):
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Empty, String

    bag = tmp_path / "hand.mcap"
    with ProcessGroup(tmp_path / "logs", env=dict(os.environ)) as group:
        group.start("sim_bridge", "rabbit_sim_bridge", "sim_bridge",
                    ["--ros-args", "-p", "wait_for_start:=true", "-p", "max_cycles:=400"])
        for n in NODES:
            extra = ["-p", "pd_kd_hip_nms_rad:=12.0"] if n == "hzd_controller" else []
            group.start(n, "rabbit_control", n, ["--ros-args", "-p", "use_sim_time:=true", *extra])
        rec = group.start("recorder", "rabbit_control", "recorder",
                          ["--ros-args", "-p", f"output:={bag}", "-p", "use_sim_time:=true"])
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        ctx = rclpy.Context()
        rclpy.init(context=ctx)
        node = rclpy.create_node("test_starter", context=ctx)
        ready = []
        node.create_subscription(String, "/rabbit/recorder/ready", ready.append, latched)
        start = node.create_publisher(Empty, "/rabbit/sim/start", latched)
        ex = rclpy.executors.SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        try:
            end = time.monotonic() + 90
            while not ready and time.monotonic() < end:   # every recorded topic has its publisher
                ex.spin_once(timeout_sec=0.1)
                group.check_alive()
            assert ready, "the recorder never became ready"
            time.sleep(3.0)                                # its parameter queries are answered
            start.publish(Empty())
            end = time.monotonic() + 120
            while time.monotonic() < end and not (tmp_path / "logs" / "done").exists():
                ex.spin_once(timeout_sec=0.1)
                if bag.exists() and BagReader(bag, recover=True).topics.get("/rabbit/hw/command") \
                        and BagReader(bag, recover=True).topics["/rabbit/hw/command"].message_count >= 400:
                    break
            time.sleep(1.0)
        finally:
            ex.shutdown()
            node.destroy_node()
            rclpy.try_shutdown(context=ctx)
        os.killpg(rec.proc.pid, signal.SIGTERM)
        rec.proc.wait(timeout=30)
    params = recorded_node_parameters(BagReader(bag))
    assert set(params) == set(NODES)
    assert params["hzd_controller"]["pd_kd_hip_nms_rad"] == 12.0, "the value the node was started with"
    assert params["hzd_controller"]["law"] == "pd" and params["estimator"]["use_sim_time"] is True
    out = subprocess.run([sys.executable, "-m", "rabbit_control.cli", "replay", str(bag), "--verify"],
                         capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "every output message re-produced identically" in out.stdout
