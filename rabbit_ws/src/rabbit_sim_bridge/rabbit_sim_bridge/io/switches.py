"""Contact switches at the leg ends (seed: they replaced the force sensors), with bounce.

A switch reads the plant's contact state. With a bounce time > 0, for that long after
each change of the true contact state the switch chatters: every sample it reads the
previous state with probability ``chatter_probability``. The randomness comes from a
seeded generator owned by the switches, so a run is reproducible.
"""
from __future__ import annotations

import numpy as np


class ContactSwitches:
    """The (left, right) switches; ``read`` is called once per sample, in time order."""

    def __init__(self, *, bounce_s: float, chatter_probability: float, seed: int) -> None:
        self.bounce_s = float(bounce_s)
        self.chatter_probability = float(chatter_probability)
        self._seed = int(seed)
        self.reset((False, False), 0.0)

    def reset(self, contact: tuple[bool, bool], t_s: float) -> None:
        """Start with the true ``contact`` at time ``t_s`` (no chatter pending)."""
        self._rng = np.random.default_rng(self._seed)
        self._state = (bool(contact[0]), bool(contact[1]))
        self._changed_at = [-np.inf, -np.inf]
        self._before = list(self._state)

    def read(self, contact: tuple[bool, bool], t_s: float) -> tuple[bool, bool]:
        """The switch readings at sample time ``t_s`` [s] given the true ``contact``."""
        out = []
        for leg in (0, 1):
            now = bool(contact[leg])
            if now != self._state[leg]:
                self._before[leg] = self._state[leg]
                self._changed_at[leg] = t_s
            reading = now
            if self.bounce_s > 0.0 and t_s - self._changed_at[leg] < self.bounce_s:
                if self._rng.random() < self.chatter_probability:
                    reading = self._before[leg]
            out.append(reading)
        self._state = (bool(contact[0]), bool(contact[1]))
        return out[0], out[1]
