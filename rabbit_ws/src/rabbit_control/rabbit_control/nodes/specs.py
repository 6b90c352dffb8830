"""The parameters of every control-graph node, as declared settings (rclpy-free).

Each node's parameters are exactly the fields of its spec's config classes (and every
node's common ones, rabbit_runtime.common.NodeCommonConfig): the node shell declares
them, `rabbit walk --set NODE.PARAM=VALUE` and `--params-file` are checked against them
before anything starts, and `ros2 run rabbit_control NODE --help` prints them.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Optional

from rabbit_control.commutation.leg_commutation import CommutationConfig
from rabbit_control.control.hzd_controller import ControllerConfig
from rabbit_control.driver.encoder_driver import EncoderDriverConfig
from rabbit_control.estimation.estimator import EstimatorConfig
from rabbit_runtime.common import node_spec
from rabbit_runtime.settings import NodeSpec, setting, validate_config
from rabbit_runtime.window import CycleWindowConfig


@dataclass(frozen=True)
class GaitChoice:
    """The gait a node starts with."""

    gait: str = setting("walk_0p75", "-", "the active gait: a name of the shipped library or a gait file")

    def __post_init__(self) -> None:
        validate_config(self)


@dataclass(frozen=True)
class CommutationNodeConfig:
    """leg_commutation's own start setting."""

    start_walking_at_s: Optional[float] = setting(
        None, "s", "sim time at which walking starts without a message (reproducible lockstep starts); "
        "unset = on /rabbit/cmd/walk \"start\"", lo=0.0, hi=1e6, optional=True, kind="float")

    def __post_init__(self) -> None:
        validate_config(self)


@dataclass(frozen=True)
class ControllerNodeConfig:
    """hzd_controller's settings of the node itself (both settable while running)."""

    torso_offset_rad: float = setting(0.0, "rad", "torso lean offset, + = forward (faster); settable while walking",
                                      lo=-0.3, hi=0.3)
    speculate: bool = setting(True, "bool", "compute the command as soon as the estimate is in, with the previous "
                              "cycle's phase, and publish it when the cycle's own phase agrees (else computed "
                              "again): the same commands, the controller's compute off the critical path; "
                              "settable while running")

    def __post_init__(self) -> None:
        validate_config(self)


@dataclass(frozen=True)
class RecorderConfig:
    """What the recorder writes."""

    output: Optional[str] = setting(None, "-", "MCAP file to write (required; must end in .mcap)", optional=True,
                                    kind="str")
    topics: Optional[tuple] = setting(None, "-", "extra topics to record besides the graph's "
                                      "(name:=pkg/msg/Type or a name); unset = none", optional=True, kind="str[]")
    discover: bool = setting(True, "bool", "also record topics that appear later (checked once a second)")
    compression: str = setting("zstd", "-", "chunk compression", choices=("zstd", "lz4", "none"))
    counts_file: Optional[str] = setting(None, "-", "write the per-topic message counts here (JSON) at the end; "
                                         "unset = nowhere", optional=True, kind="str")
    metadata_file: Optional[str] = setting(None, "-", "JSON {record name: {key: text}} written as MCAP metadata "
                                           "records at the start (rabbit walk: the run's description)",
                                           optional=True, kind="str")
    params_file: Optional[str] = setting(None, "-", "the run's node-keyed ROS 2 parameters file, embedded in the "
                                         "recording (rabbit replay --verify starts the nodes from it)",
                                         optional=True, kind="str")

    def __post_init__(self) -> None:
        validate_config(self)


@dataclass(frozen=True)
class LiveViewConfig:
    """Where the live view serves the graph (Foxglove WebSocket) and how often (issue 14)."""

    host: str = setting("127.0.0.1", "-", "address the Foxglove WebSocket server binds (0.0.0.0: every interface; "
                        "it has no authentication)")
    port: int = setting(8765, "1", "TCP port of the Foxglove WebSocket server (0 = any free port)", lo=0, hi=65535,
                        integer=True)
    display_rate_hz: float = setting(30.0, "Hz", "the newest message of each topic is forwarded this often",
                                     lo=0.1, hi=1000.0)
    topics: tuple = setting((), "-", "extra topics to serve (name:=pkg/msg/Type), besides the graph's",
                            kind="str[]", length=0)
    include_plant: bool = setting(False, "bool", "also serve /rabbit/sim/plant (the bridge computes it only "
                                  "when subscribed)")
    port_file: str = setting("", "-", "write the bound port here once serving ('' = nowhere; tests, port 0)")

    def __post_init__(self) -> None:
        validate_config(self)


ENCODER_DRIVER = node_spec("encoder_driver", CycleWindowConfig, EncoderDriverConfig)
ESTIMATOR = node_spec("estimator", CycleWindowConfig, EstimatorConfig)
LEG_COMMUTATION = node_spec("leg_commutation", CycleWindowConfig, GaitChoice, CommutationNodeConfig, CommutationConfig)
HZD_CONTROLLER = node_spec("hzd_controller", CycleWindowConfig, GaitChoice, ControllerNodeConfig, ControllerConfig)
RECORDER = node_spec("recorder", RecorderConfig)
LIVE_VIEW = NodeSpec("live_view", ((LiveViewConfig, ""),))

CONTROL_NODES = ("encoder_driver", "estimator", "leg_commutation", "hzd_controller")


def graph_specs() -> Dict[str, NodeSpec]:
    """Every node `rabbit walk` starts, by name: what a params file or --set is checked against."""
    from rabbit_sim_bridge.config import SIM_BRIDGE
    return {s.node: s for s in (SIM_BRIDGE, ENCODER_DRIVER, ESTIMATOR, LEG_COMMUTATION, HZD_CONTROLLER, RECORDER)}


@dataclass(frozen=True)
class ReplayConfig:
    """What the replayer plays and how (its parameters)."""

    bag: str = setting("", "-", "the recording to play: a .mcap file or a rosbag2 directory (required)")
    rate: float = setting(1.0, "1", "playback rate: 1 = recorded speed, 2 = twice as fast", lo=1e-6, hi=1e6)
    as_fast_as_possible: bool = setting(False, "bool", "ignore the recorded timing: publish each message at once")
    topics: tuple = setting((), "-", "topics to play (empty: every recorded topic)", kind="str[]", length=0)
    remap: tuple = setting((), "-", "OLD:=NEW: publish recorded topic OLD on NEW", kind="str[]", length=0)
    loop: bool = setting(False, "bool", "start over when the end is reached")
    clock: str = setting("bag", "-", "/clock: the recorded one, generated from the log times, or none",
                         choices=("bag", "log_time", "none"))
    recover: bool = setting(False, "bool", "play every intact part of a truncated or damaged recording")
    delay_s: float = setting(0.0, "s", "wait this long before the first message", lo=0.0, hi=3600.0)
    wait_for_subscribers: bool = setting(False, "bool", "start once every played topic has a subscriber")
    wait_timeout_s: float = setting(30.0, "s", "give up waiting for subscribers after this long", lo=0.0, hi=3600.0)

    def __post_init__(self) -> None:
        validate_config(self)


REPLAYER = NodeSpec("replayer", ((ReplayConfig, ""),))


# ---- example params files (installed under share/<package>/config/) ------------------------------
def example_specs() -> Dict[str, tuple]:
    """{node: (package, spec)} of every node with an installed example params file."""
    from rabbit_sim_bridge.config import SIM_BRIDGE
    out = {"sim_bridge": ("rabbit_sim_bridge", SIM_BRIDGE)}
    for spec in (ENCODER_DRIVER, ESTIMATOR, LEG_COMMUTATION, HZD_CONTROLLER, RECORDER, LIVE_VIEW, REPLAYER):
        out[spec.node] = ("rabbit_control", spec)
    return out


def example_path(src_root, package: str, node: str):
    """Where the example params file of ``node`` lives in the source tree (``rabbit_ws/src``)."""
    from pathlib import Path
    return Path(src_root) / package / "config" / f"{node}.params.yaml"


def write_examples(src_root) -> list:
    """(Re)write every example params file from the specs; returns the paths written."""
    from rabbit_runtime.settings import example_params_yaml
    written = []
    for node, (package, spec) in example_specs().items():
        path = example_path(src_root, package, node)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(example_params_yaml(spec))
        written.append(path)
    return written


if __name__ == "__main__":   # python -m rabbit_control.nodes.specs rabbit_ws/src
    import sys
    for p in write_examples(sys.argv[1] if len(sys.argv) > 1 else "rabbit_ws/src"):
        print(p)
