"""Debounced contact switches.

A leg-end switch bounces when the foot strikes the ground and can flicker when it
scuffs. The debounced state changes only after the raw switch has read the new state
for N consecutive samples (``close_samples`` to accept a contact, ``open_samples`` to
accept a lift-off); a raw change that reverts earlier is a *bounce*, counted per leg.
The debounced state starts open, so a foot standing on the ground is reported in
contact ``close_samples`` samples after start-up.
"""
from __future__ import annotations


class ContactDebouncer:
    """Debounce for the two leg-end switches (left, right)."""

    def __init__(self, close_samples: int, open_samples: int) -> None:
        if close_samples < 1 or open_samples < 1:
            raise ValueError("close_samples and open_samples must be >= 1")
        self.close_samples = int(close_samples)
        self.open_samples = int(open_samples)
        self.state = [False, False]
        self.bounces = [0, 0]
        self._pending = [0, 0]  # consecutive samples disagreeing with the debounced state

    def reset_pending(self) -> None:
        """Forget partly counted changes (a gap broke their consecutiveness); not bounces."""
        self._pending = [0, 0]

    def update(self, raw: tuple[bool, bool]) -> tuple[bool, bool]:
        state, pending = self.state, self._pending
        for leg in (0, 1):
            r = bool(raw[leg])
            if r != state[leg]:
                n = pending[leg] + 1
                if n >= (self.close_samples if r else self.open_samples):
                    state[leg] = r
                    n = 0
                pending[leg] = n
            elif pending[leg]:
                self.bounces[leg] += 1
                pending[leg] = 0
        return state[0], state[1]
