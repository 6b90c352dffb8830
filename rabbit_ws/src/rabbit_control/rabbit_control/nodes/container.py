"""Executable `control_container`: the four control nodes composed in one process, one executor.

    ros2 run rabbit_control control_container --ros-args -p use_sim_time:=true \\
        -p hzd_controller:gait:=walk_0p75 -p encoder_driver:reliable:=true ...

As in a ROS 2 component container, every node keeps its own name, parameters (address
one node's with the ``<node>:<param>:=`` prefix), topics and diagnostics; only the
transport hops stay in one process, and one /clock subscription drives the four nodes'
clocks (share_time_source). The executor is rclpy's EventsExecutor driven by a
``spin_once`` loop (its ``spin()`` hung in these wheels; README, Performance), or the
SingleThreadedExecutor with ``-p executor:=single``.
"""
from __future__ import annotations

from rabbit_description.node_support import run_nodes, share_time_source


def make_nodes(**kwargs):
    """The four control nodes, composable: ``kwargs`` (context, ...) go to each."""
    from rabbit_control.nodes.encoder_driver import EncoderDriverNode
    from rabbit_control.nodes.estimator import EstimatorNode
    from rabbit_control.nodes.hzd_controller import HzdControllerNode
    from rabbit_control.nodes.leg_commutation import LegCommutationNode
    return [cls(**kwargs) for cls in (EncoderDriverNode, EstimatorNode, LegCommutationNode, HzdControllerNode)]


def _composed():
    nodes = make_nodes()
    share_time_source(nodes)  # one /clock subscription for the four (README, Performance)
    return nodes


def main(args=None) -> int:
    return run_nodes(_composed, args, name="control_container")


if __name__ == "__main__":
    raise SystemExit(main())
