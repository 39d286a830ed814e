"""Progress display for long runs: step, simulated time, speed and ETA.

On a terminal one line is redrawn in place; otherwise (logs, CI) a plain line is
printed every ``every_seconds`` of wall time.
"""
from __future__ import annotations

import math
import sys
import time


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    seconds = int(round(seconds))
    h, rem = divmod(seconds, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m:d}:{s:02d}"


class Progress:
    """Callable handed to :meth:`Simulation.run`; prints to ``stream`` (stderr)."""

    def __init__(self, stream=None, every_seconds: float | None = None):
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.every = every_seconds if every_seconds is not None else (0.2 if self.tty else 10.0)
        self._last = -math.inf
        self._shown = False

    def __call__(self, *, step, total, sim_time, particle_steps_per_s, eta_s, force=False):
        now = time.monotonic()
        if not force and now - self._last < self.every and step < total:
            return
        self._last = now
        pct = 100.0 * step / total if total else 100.0
        line = (f"step {step:>{len(str(total))}}/{total} ({pct:5.1f}%)  t = {sim_time:.6g} s  "
                f"{particle_steps_per_s / 1e6:6.2f} M particle-steps/s  ETA {_duration(eta_s)}")
        if self.tty:
            self.stream.write("\r" + line + "\033[K")
        else:
            self.stream.write(line + "\n")
        self.stream.flush()
        self._shown = True

    def close(self):
        if self.tty and self._shown:
            self.stream.write("\n")
            self.stream.flush()
