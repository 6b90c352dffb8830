"""Executable `control_container`: the four control nodes composed in one process, one executor.

    ros2 run rabbit_control control_container --ros-args -p use_sim_time:=true \\
        -p hzd_controller:gait:=walk_0p75 -p encoder_driver:reliable:=true ...

As in a ROS 2 component container, every node keeps its own name, parameters (address
one node's with the ``<node>:<param>:=`` prefix), topics and diagnostics; only the
transport hops stay in one process. The executor is rclpy's EventsExecutor driven by a
``spin_once`` loop (its ``spin()`` hung in these wheels; README, Performance), or the
SingleThreadedExecutor with ``-p executor:=single``.
"""
from __future__ import annotations

import signal
import sys
import traceback

import rclpy
from rclpy.executors import ExternalShutdownException

from rabbit_description.errors import RabbitError
from rabbit_description.node_support import spin_nodes



def make_nodes(**kwargs):
    """The four control nodes, composable: ``kwargs`` (context, ...) go to each."""
    from rabbit_control.nodes.encoder_driver import EncoderDriverNode
    from rabbit_control.nodes.estimator import EstimatorNode
    from rabbit_control.nodes.hzd_controller import HzdControllerNode
    from rabbit_control.nodes.leg_commutation import LegCommutationNode
    return [cls(**kwargs) for cls in (EncoderDriverNode, EstimatorNode, LegCommutationNode, HzdControllerNode)]


def main(args=None) -> int:
    rclpy.init(args=args)
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    nodes = []
    try:
        nodes = make_nodes()
        kind = nodes[0].get_parameter("executor").value
        spin_nodes(nodes, executor_kind=kind)
        return 0
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    except RabbitError as exc:
        print(f"[control_container] error: {exc}", file=sys.stderr)
        return 2
    except Exception:  # noqa: BLE001
        traceback.print_exc()
        return 1
    finally:
        for n in nodes:
            n.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    raise SystemExit(main())
