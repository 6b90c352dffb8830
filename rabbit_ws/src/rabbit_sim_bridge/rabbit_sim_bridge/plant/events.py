"""Hybrid events of the plant: what happened, to which foot, when."""
from __future__ import annotations

from dataclasses import dataclass

from rabbit_sim_bridge.plant.contact import LEG_NAMES

# Event kinds. Rigid ground: impact, liftoff, slip, stick, tangential_impact (a sliding foot
# stopped by an impulse where no contact set is consistent, Painleve); compliant ground:
# touchdown, liftoff, slip; both: fall.
IMPACT = "impact"
LIFTOFF = "liftoff"
SLIP = "slip"
STICK = "stick"
TANGENTIAL_IMPACT = "tangential_impact"
TOUCHDOWN = "touchdown"
FALL = "fall"
SATURATED = "saturated"  # added by the simulator: a held command beyond the torque limit


@dataclass(frozen=True)
class PlantEvent:
    """One hybrid event; ``str()`` is the text of rabbit_msgs/PlantState.events ("impact left")."""

    kind: str
    time_s: float           # when it happened (located inside the period on rigid ground)
    leg: int | None = None  # 0 left, 1 right; None for whole-robot events
    detail: str = ""        # e.g. "hip below 0.35 m" for a fall
    joint: str | None = None  # an actuated joint's URDF name, for actuator events

    def __str__(self) -> str:
        if self.joint is not None:
            return f"{self.kind} {self.joint}"
        if self.leg is not None:
            text = f"{self.kind} {LEG_NAMES[self.leg]}"
            return f"{text}: {self.detail}" if self.detail else text
        return f"{self.kind}: {self.detail}" if self.detail else self.kind
