"""Executable `control_container`: the four control nodes composed in one process, one executor.

    ros2 run rabbit_control control_container --ros-args -p use_sim_time:=true \\
        -p hzd_controller:gait:=walk_0p75 -p hzd_controller:law:=pd ...
    ros2 run rabbit_control control_container --ros-args --params-file run_params.yaml
    ros2 run rabbit_control control_container --help      # every parameter of the four nodes

As in a ROS 2 component container, every node keeps its own name, parameters (address
one node's with the ``<node>:<param>:=`` prefix), topics and diagnostics; only the
transport hops stay in one process: the topics between the four (joint states, contacts,
state, phase) are delivered in-process by direct calls (LocalBus; they are still
published to the middleware for the recorder, monitors and other processes;
``--no-local-delivery`` sends them through the middleware only), and the four nodes' sim-time
clocks follow the samples' stamps together (rabbit_runtime.lean.SampleClock: no /clock
subscription per cycle; run_nodes sets it up). Every message is a codec record in process and
raw CDR on the wire (rabbit_runtime.lean). The executor is rclpy's EventsExecutor driven by a
``spin_once`` loop (its ``spin()`` hung in these wheels; docs/PERFORMANCE.md,
"What was changed for the hot path, and what each change measured", item 9), or the
SingleThreadedExecutor with ``-p executor:=single``.
"""
from __future__ import annotations

from rabbit_runtime import topics
from rabbit_control.nodes.specs import ENCODER_DRIVER, ESTIMATOR, HZD_CONTROLLER, LEG_COMMUTATION
from rabbit_runtime.bus import LocalBus
from rabbit_runtime.executor import run_nodes, share_time_source


def make_nodes(**kwargs):
    """The four control nodes, composable: ``kwargs`` (context, ...) go to each."""
    from rabbit_control.nodes.encoder_driver import EncoderDriverNode
    from rabbit_control.nodes.estimator import EstimatorNode
    from rabbit_control.nodes.hzd_controller import HzdControllerNode
    from rabbit_control.nodes.leg_commutation import LegCommutationNode
    return [cls(**kwargs) for cls in (EncoderDriverNode, EstimatorNode, LegCommutationNode, HzdControllerNode)]


LOCAL_TOPICS = (topics.JOINT_STATES, topics.CONTACTS, topics.STATE, topics.PHASE)


def make_composed(local_delivery: bool = True, **kwargs):
    """The four nodes as the container runs them: the topics between them delivered in-process
    (LocalBus; still published to the middleware for everyone else). Their clocks: one shared
    /clock subscription here (share_time_source), replaced by one SampleClock when run_nodes spins them."""
    nodes = make_nodes(bus=LocalBus(LOCAL_TOPICS) if local_delivery else None, **kwargs)
    share_time_source(nodes)
    return nodes


def main(args=None) -> int:
    import sys

    from rclpy.utilities import remove_ros_args
    argv = list(sys.argv if args is None else args)
    rest = [a for a in remove_ros_args(argv)[1:] if a not in ("--help", "-h")]
    if rest not in ([], ["--no-local-delivery"]):
        print("usage: control_container [--no-local-delivery] [--help] [--ros-args ...]", file=sys.stderr)
        return 2
    return run_nodes(lambda: make_composed(local_delivery=not rest), argv, name="control_container",
                     specs=(ENCODER_DRIVER, ESTIMATOR, LEG_COMMUTATION, HZD_CONTROLLER))


if __name__ == "__main__":
    raise SystemExit(main())
