"""Progress display: ``Progress`` for runs (step, simulated time, speed, ETA), ``Members`` for
the members of a sweep (done, running, failed, pending, ETA), ``Count``
for work over a known number of items (files exported, frames drawn).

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


class _Line:
    """One status line: redrawn in place on a terminal, else printed every ``every`` seconds."""

    def __init__(self, stream=None, every_seconds: float | None = None):
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.every = every_seconds if every_seconds is not None else (0.2 if self.tty else 10.0)
        self._last = -math.inf
        self._shown = False

    def _due(self, force: bool) -> bool:
        now = time.monotonic()
        if not force and now - self._last < self.every:
            return False
        self._last = now
        return True

    def _show(self, line: str) -> None:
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


class Progress(_Line):
    """Callable handed to :meth:`Simulation.run`; prints to ``stream`` (stderr)."""

    def __call__(self, *, step, total, sim_time, particle_steps_per_s, eta_s, force=False):
        if not self._due(force or step >= total):
            return
        pct = 100.0 * step / total if total else 100.0
        self._show(f"step {step:>{len(str(total))}}/{total} ({pct:5.1f}%)  t = {sim_time:.6g} s  "
                   f"{particle_steps_per_s / 1e6:6.2f} M particle-steps/s  ETA {_duration(eta_s)}")


class Count(_Line):
    """Progress over a known number of items: ``count(done)`` after each (frames written, drawn)."""

    def __init__(self, what: str, total: int, stream=None, every_seconds: float | None = None):
        super().__init__(stream, every_seconds)
        self.what, self.total = what, total
        self._start = time.monotonic()

    def __call__(self, done: int) -> None:
        if not self._due(done >= self.total):
            return
        elapsed = time.monotonic() - self._start
        eta = (self.total - done) * elapsed / done if done else math.nan
        pct = 100.0 * done / self.total if self.total else 100.0
        self._show(f"{self.what} {done:>{len(str(self.total))}}/{self.total} ({pct:5.1f}%)  "
                   f"ETA {_duration(eta)}")


class Members(_Line):
    """Progress of a sweep: ``members(done=, running=, failed=, pending=, eta_s=)``."""

    def __call__(self, *, done: int, running: int, failed: int, pending: int, eta_s: float,
                 force: bool = False) -> None:
        total = done + running + failed + pending
        if not self._due(force or not (running or pending)):
            return
        self._show(f"members {done:>{len(str(total))}}/{total} done, {running} running, "
                   f"{failed} failed, {pending} pending  ETA {_duration(eta_s)}")
