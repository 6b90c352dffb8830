"""Cycle time: sample k is taken at t_k = k * period, the period read from the parameter file.

No module writes 1.5 ms by hand: the period is ``sensors.sample_period_s`` of RABBIT's
parameter file (seed: 1.5 ms), turned into whole nanoseconds once. Stamps are exact:
``cycle * period_ns`` nanoseconds, so a stamp maps back to its cycle without rounding
error. rclpy-free (headers are duck-typed: anything with ``stamp.sec``/``stamp.nanosec``).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Optional, Tuple

NS_PER_S = 1_000_000_000


@dataclass(frozen=True)
class CycleClock:
    """Sample times of one robot: cycle <-> (sec, nanosec) <-> seconds."""

    period_ns: int

    def __post_init__(self) -> None:
        if isinstance(self.period_ns, bool) or not isinstance(self.period_ns, int) or self.period_ns <= 0:
            raise ValueError(f"CycleClock.period_ns must be a positive whole number of ns, got {self.period_ns!r}")

    @staticmethod
    def from_parameters(params) -> "CycleClock":
        """From a RabbitParameters (its ``sample_period_s``)."""
        return CycleClock(int(round(params.sample_period_s * NS_PER_S)))

    @property
    def period_s(self) -> float:
        return self.period_ns / NS_PER_S

    def time(self, cycle: int) -> Tuple[int, int]:
        """(sec, nanosec) of sample ``cycle``."""
        ns = int(cycle) * self.period_ns
        return ns // NS_PER_S, ns % NS_PER_S

    def time_ns(self, cycle: int) -> int:
        return int(cycle) * self.period_ns

    def seconds(self, cycle: int) -> float:
        return int(cycle) * self.period_ns / NS_PER_S

    def set_stamp(self, header, cycle: int) -> None:
        """Stamp ``header`` (std_msgs/Header) with the time of sample ``cycle``."""
        header.stamp.sec, header.stamp.nanosec = self.time(cycle)

    def cycle_of_ns(self, ns: int) -> int:
        """The cycle nearest to a time in ns."""
        return (int(ns) + self.period_ns // 2) // self.period_ns

    def cycle_of(self, stamp) -> int:
        """The cycle of a sim-time stamp (JointState carries no cycle field)."""
        return self.cycle_of_ns(stamp_to_ns(stamp))

    def cycle_at_s(self, t_s: float) -> int:
        """The sample at (nearest to) time ``t_s`` [s]."""
        return int(round(t_s * NS_PER_S / self.period_ns))


def stamp_to_ns(stamp) -> int:
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def stamp_to_s(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


@lru_cache(maxsize=8)
def _clock_of(path: Optional[str]) -> CycleClock:
    from rabbit_description.parameters import load_parameters
    return CycleClock.from_parameters(load_parameters(path))


def default_clock(parameter_file: Optional[str] = None) -> CycleClock:
    """The clock of the installed parameter file (or of ``parameter_file``)."""
    return _clock_of(str(parameter_file) if parameter_file else None)
