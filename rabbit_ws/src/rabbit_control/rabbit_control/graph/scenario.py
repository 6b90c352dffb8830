"""What happens to the robot during a run: its start, the push, when walking begins, gait
switches. One type, shared by `rabbit walk` (the ROS graph) and the offline loop, so
every default is written once (rclpy-free).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Tuple

from rabbit_runtime.settings import setting, validate_config

STARTS = ("rest", "orbit")


@dataclass(frozen=True)
class Scenario:
    """A run's script.

    Push start (seed: the controller active in the open stance, a push on the torso):
    walking enabled as the push begins; 115 N for 0.25 s leaves the hip at 0.47 m/s, over
    the first step with no backward step and converged (< 1 %) by step 6 on walk_0p75.
    The threshold is a hip speed of about 0.39 m/s at the end of the push (105 N x 0.25 s
    walks, 100 N x 0.25 s rocks back first). On the orbit, walking starts at cycle 0 and
    there is no push.
    """

    start: str = setting("rest", "-", "rest: push start from the gait's post-impact posture at rest (the seed's); "
                         "orbit: on the gait's periodic orbit", choices=STARTS)
    walk_at_s: float = setting(0.3, "s", "sim time walking is enabled (start rest)", lo=0.0, hi=1e6)
    push_at_s: float = setting(0.3, "s", "sim time of the start push (start rest)", lo=0.0, hi=1e6)
    push_force_n: float = setting(115.0, "N", "forward hip push of the start (start rest)", lo=-2000.0, hi=2000.0)
    push_duration_s: float = setting(0.25, "s", "duration of the start push", lo=0.0, hi=10.0)
    gait_schedule: Tuple[Tuple[int, str], ...] = ()   # (step, gait): switch after that many steps
    # Disturbances (offline loop; on the graph they are the bridge's DisturbanceConfig parameters
    # `pushes`, `initial_offset_rad`, `initial_offset_rad_s`): pushes at a step and phase,
    # "STEP:S:FORCE_N:DURATION_S" (rabbit_sim_bridge.io.faults.parse_push), and a start moved off
    # the orbit (start orbit; (base_pitch, stance hip, stance knee, swing hip, swing knee) and rates).
    pushes: Tuple[str, ...] = ()
    initial_offset_rad: Tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)
    initial_offset_rad_s: Tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        validate_config(self)
        for item in self.gait_schedule:
            if not (isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], int) and item[0] >= 0
                    and isinstance(item[1], str) and item[1]):
                raise ValueError(f"Scenario.gait_schedule: expected (step >= 0, gait name) pairs, got {item!r}")
        from rabbit_sim_bridge.io.faults import parse_push
        for text in self.pushes:
            parse_push(text, "Scenario.pushes")
        for name in ("initial_offset_rad", "initial_offset_rad_s"):
            if len(getattr(self, name)) != 5:
                raise ValueError(f"Scenario.{name}: expected 5 numbers, got {getattr(self, name)!r}")

    @property
    def walk_time_s(self) -> float:
        """Sim time walking is enabled."""
        return self.walk_at_s if self.start == "rest" else 0.0

    @property
    def push(self) -> Optional[Tuple[float, Tuple[float, float], float]]:
        """(time [s], (F_x, F_z) [N], duration [s]) of the start push, or None."""
        if self.start != "rest":
            return None
        return self.push_at_s, (float(self.push_force_n), 0.0), float(self.push_duration_s)
