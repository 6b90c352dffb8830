"""Progress of a long run, for people: total, rate and ETA (rclpy-free).

On a terminal: one line refreshed in place twice a second. Off a terminal (a log, CI):
one plain line every ``every_s`` seconds, never a carriage return. ``quiet``: nothing.
``start``: what was already done before this run (a resumed study): the rate counts only the rest.
Used by rabbit walk, study, replay --verify, report, gait design, gait library and bench (stderr).
"""
from __future__ import annotations

import math
import sys
import time
from typing import Optional


class ProgressLine:
    def __init__(self, label: str, total: float, unit: str, *, quiet: bool = False, stream=None,
                 every_s: float = 5.0, clock=time.monotonic, start: float = 0.0):
        self.label, self.total, self.unit, self.quiet = label, float(total), unit, quiet
        self.start = float(start)
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.every_s = 0.5 if self.tty else every_s
        self.clock = clock
        self.t0 = clock()
        self._last = -math.inf
        self._drawn = False

    def line(self, done: float, extra: str = "") -> str:
        elapsed = self.clock() - self.t0
        rate = (done - self.start) / elapsed if elapsed > 0 else 0.0
        frac = min(1.0, done / self.total) if self.total > 0 else 0.0
        eta = (self.total - done) / rate if rate > 0 and self.total > done else (0.0 if done >= self.total else math.inf)
        eta_txt = f"{eta:.0f} s" if math.isfinite(eta) else "?"
        bar = ""
        if self.tty:
            n = int(round(20 * frac))
            bar = "[" + "#" * n + "." * (20 - n) + "] "
        total = f"{self.total:g}"
        return (f"{self.label}: {bar}{done:g}/{total} {self.unit} ({100 * frac:.0f} %), {rate:.2f} {self.unit}/s, "
                f"ETA {eta_txt}" + (f", {extra}" if extra else ""))

    def update(self, done: float, extra: str = "", *, force: bool = False) -> Optional[str]:
        now = self.clock()
        if self.quiet or (not force and now - self._last < self.every_s):
            return None
        self._last = now
        text = self.line(done, extra)
        if self.tty:
            self.stream.write("\r\x1b[K" + text)
            self._drawn = True
        else:
            self.stream.write(text + "\n")
        self.stream.flush()
        return text

    def clear(self) -> None:
        """On a terminal, erase the drawn line so other output can be printed; the next update redraws it."""
        if self.tty and self._drawn and not self.quiet:
            self.stream.write("\r\x1b[K")
            self.stream.flush()
            self._drawn = False

    def close(self) -> None:
        if self.tty and self._drawn and not self.quiet:
            self.stream.write("\n")
            self.stream.flush()
