"""Contact of the point feet with the ground z = 0: rigid modes and the compliant force law.

Rigid ground (seed, "Seven-DOF Model" and eq. 3): a foot is

* ``FREE``  -- off the ground, no force;
* ``STICK`` -- pinned, both its x and z accelerations are constrained and the ground
  supplies (F_T, F_N), valid while F_N >= 0 and |F_T| <= mu F_N;
* ``SLIDE`` -- on the ground (z constrained) but sliding along x in direction ``s``
  (+1 forward), with Coulomb friction F_T = -mu s F_N (the "dynamic friction model"
  the seed calls for when the cone is violated).

Compliant ground (seed refs. 25-29): a nonlinear spring-damper of Hunt-Crossley type
for the normal force and a regularised Coulomb law for the tangential force.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

LEG_NAMES = ("left", "right")


class FootMode(enum.Enum):
    FREE = "free"
    STICK = "stick"
    SLIDE = "slide"


@dataclass(frozen=True)
class ContactMode:
    """The rigid-contact mode of both feet, (left, right), and the sliding directions."""

    feet: tuple[FootMode, FootMode] = (FootMode.FREE, FootMode.FREE)
    slide_dir: tuple[int, int] = (0, 0)  # sign of a sliding foot's x velocity (+1 forward); 0 otherwise
    # Derived (filled in __post_init__; the mode is queried at every RK4 stage).
    stuck: tuple[int, ...] = field(init=False, repr=False, compare=False)     # feet sticking
    grounded: tuple[int, ...] = field(init=False, repr=False, compare=False)  # feet on the ground
    sliding: bool = field(init=False, repr=False, compare=False)              # a foot slides

    def __post_init__(self) -> None:
        object.__setattr__(self, "stuck", tuple(i for i in (0, 1) if self.feet[i] is FootMode.STICK))
        object.__setattr__(self, "grounded", tuple(i for i in (0, 1) if self.feet[i] is not FootMode.FREE))
        object.__setattr__(self, "sliding", FootMode.SLIDE in self.feet)

    @staticmethod
    def from_contact(in_contact: tuple[bool, bool]) -> "ContactMode":
        """Feet on the ground sticking, the others free."""
        return ContactMode(tuple(FootMode.STICK if c else FootMode.FREE for c in in_contact))  # type: ignore[arg-type]

    def with_foot(self, leg: int, mode: FootMode, direction: int = 0) -> "ContactMode":
        feet = list(self.feet)
        dirs = list(self.slide_dir)
        feet[leg] = mode
        dirs[leg] = direction if mode is FootMode.SLIDE else 0
        return ContactMode(tuple(feet), tuple(dirs))  # type: ignore[arg-type]

    def on_ground(self, leg: int) -> bool:
        return self.feet[leg] is not FootMode.FREE

    @property
    def in_contact(self) -> tuple[bool, bool]:
        return (self.on_ground(0), self.on_ground(1))

    def describe(self) -> str:
        return ", ".join(f"{LEG_NAMES[i]} {self.feet[i].value}" for i in (0, 1))


@dataclass(frozen=True)
class CompliantGround:
    """Normal force F_N = k d^n (1 + 3/2 alpha d_dot) >= 0 (Hunt & Crossley 1975; d = -z the
    penetration [m]), tangential force F_T = -mu F_N vx / sqrt(vx^2 + v_eps^2) [N]."""

    stiffness_n_per_m_n: float
    exponent: float
    damping_s_per_m: float
    friction_coefficient: float
    slip_velocity_mps: float

    def force(self, z_m: float, vz_mps: float, vx_mps: float) -> tuple[float, float]:
        """(F_T, F_N) [N] on a foot at height ``z_m`` moving at (vx, vz) [m/s]."""
        if z_m >= 0.0:
            return 0.0, 0.0
        depth = -z_m
        spring = self.stiffness_n_per_m_n * depth ** self.exponent
        # The damping term may not pull the foot down: the ground only pushes (F_N >= 0).
        normal = max(0.0, spring * (1.0 + 1.5 * self.damping_s_per_m * (-vz_mps)))
        tangential = -self.friction_coefficient * normal * vx_mps / math.sqrt(vx_mps * vx_mps
                                                                              + self.slip_velocity_mps ** 2)
        return tangential, normal

    def static_penetration_m(self, normal_force_n: float) -> float:
        """Depth [m] at which the spring alone carries ``normal_force_n`` (d = (F/k)^(1/n))."""
        return (normal_force_n / self.stiffness_n_per_m_n) ** (1.0 / self.exponent)
