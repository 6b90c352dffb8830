"""The parameters every RABBIT node has (rclpy-free, so tools can check them)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from rabbit_runtime.settings import NodeSpec, setting, validate_config

MODES = ("lockstep", "realtime")
LOCKSTEP_READERS = ("auto", "best_effort", "reliable")   # rabbit_runtime.qos.lockstep_readers_reliable
EXECUTORS = ("single", "events")


@dataclass(frozen=True)
class NodeCommonConfig:
    """Declared by every node shell (``rabbit_runtime.node.RabbitNode``)."""

    robot_parameters: Optional[str] = setting(
        None, "-", "path of RABBIT's parameter file; unset = the installed config/rabbit_parameters.yaml",
        optional=True, kind="str")
    mode: str = setting(
        "lockstep", "-", "clock mode of the graph: lockstep (sim time; a node acts when its inputs of a cycle are "
        "in; reliable QoS with deep queues) or realtime (the bridge ticks on the wall clock; best effort, depth 1)",
        choices=MODES)
    lockstep_readers: str = setting(
        "auto", "-", "lockstep: QoS of this node's control-path subscriptions (the control nodes' and the bridge's; "
        "the recorder and the tools keep their own; publishers stay reliable): "
        "best_effort (nothing can be lost on one host: the loop waits for this node; saves Fast DDS's "
        "per-message timer and acknowledgements), reliable (across hosts over UDP), or auto = best_effort "
        "with the project's one-host DDS profile in force, else reliable (rabbit_runtime.qos)",
        choices=LOCKSTEP_READERS)
    executor: str = setting("single", "-", "executor when this process runs: rclpy's SingleThreadedExecutor "
                            "or EventsExecutor", choices=EXECUTORS)
    cpu_affinity: Optional[tuple] = setting(
        None, "-", "CPUs to pin this node's process to, applied once after start-up (unset = no pinning; "
        "refused by the OS = a logged notice)", optional=True, kind="int[]", length=0, lo=0, hi=1023, integer=True)
    realtime_priority: int = setting(0, "-", "SCHED_FIFO priority of this node's process (1..99; 0 = normal "
                                     "scheduling; refused by the OS = a logged notice)", lo=0, hi=99, integer=True)
    publication_counts_file: Optional[str] = setting(
        None, "-", "at exit, write here (JSON) how many messages this node published on each control-path topic "
        "it advertises (rabbit walk compares them with what its recorder wrote); unset = not written",
        optional=True, kind="str")

    def __post_init__(self) -> None:
        validate_config(self)

    @property
    def lockstep(self) -> bool:
        return self.mode == "lockstep"


def node_spec(name: str, *configs, prefixed=()) -> NodeSpec:
    """A node's spec: the common parameters, then its own config classes (unprefixed), then
    ``prefixed`` (config class, prefix) pairs."""
    return NodeSpec(name, ((NodeCommonConfig, ""), *((c, "") for c in configs), *prefixed))
