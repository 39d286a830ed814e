"""The reporter protocol: how outputs plug into the simulation loop.

A reporter (OpenMM's word; HOOMD calls them writers) says at which step it next
wants to see the system, and is then handed a read-only :class:`Frame` of that
step.  The loop advances exactly to the nearest requested step, so output costs
nothing in between.  Reporters never change the state.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True)
class Periodic:
    """Trigger firing every ``every`` steps (and never when ``every`` is 0)."""

    every: int

    def __call__(self, step: int) -> bool:
        return self.every > 0 and step % self.every == 0

    def next_step(self, step: int) -> int | None:
        """The first step >= ``step`` at which the trigger fires."""
        if self.every <= 0:
            return None
        return -(-step // self.every) * self.every


@dataclass(frozen=True)
class SlipTrigger:
    """Trigger for dense frames while the interface slips.

    It is looked at every ``every`` steps (:meth:`next_step`, never when ``every`` is 0) and
    fires on a frame in which some bottom-layer particle has ``|v_x| > threshold`` (m/s).
    ``lookback`` is how many of the frames looked at just before it fired a writer keeps in
    memory, to record the nucleation too (see :class:`slipsim.io.h5md.H5MDWriter`).
    """

    every: int
    threshold: float
    lookback: int = 0

    def next_step(self, step: int) -> int | None:
        """The first step >= ``step`` at which the trigger is looked at."""
        return Periodic(self.every).next_step(step)

    def looks_at(self, step: int) -> bool:
        return Periodic(self.every)(step)

    def fires(self, frame: "Frame") -> bool:
        """Whether the interface slips in ``frame`` (any bottom |v_x| above the threshold)."""
        return bool(np.abs(frame.fields()["velocity"][..., 0]).max() > self.threshold)


@runtime_checkable
class Frame(Protocol):
    """The observed system at one step (all arrays read-only, SI units).

    Computed lazily and cached: a reporter that asks only for the series does
    not pay for the fields.
    """

    step: int
    time: float

    def series(self) -> dict[str, float | np.ndarray]:
        """Whole-slider observables, keys of :data:`slipsim.observables.SERIES`."""

    def fields(self) -> dict[str, np.ndarray]:
        """Bottom-layer fields, keys of :data:`slipsim.observables.FIELDS`, (ny, nx) [+ (3,)].

        ``dissipation`` and ``displacement`` are taken over the interval since step
        :attr:`since` (see :class:`MarksIntervals`).
        """

    @property
    def since(self) -> int:
        """The step of the last interval mark (0 if none): where the interval fields start."""

    def cumulative(self) -> dict[str, np.ndarray]:
        """Bottom-layer quantities since step 0, for any other interval (differences of two
        frames): ``dissipation`` (ny, nx) J and ``displacement`` from the initial positions
        (ny, nx, 3) m."""

    def positions(self) -> np.ndarray:
        """(n_slider, 3) slider positions, particle index i + nx*j + nx*ny*k."""

    def velocities(self) -> np.ndarray:
        """(n_slider, 3) slider velocities."""

    def forces(self) -> np.ndarray:
        """(n_slider, 3) total force on each slider particle."""

    def contacts(self) -> np.ndarray:
        """(n_slider,) number of base junctions of each particle (0 above the bottom layer)."""


@runtime_checkable
class Reporter(Protocol):
    def next_step(self, step: int) -> int | None:
        """The first step >= ``step`` at which this reporter wants a frame, or None."""

    def report(self, frame: Frame, final: bool = False) -> None:
        """Record ``frame``; ``final`` marks the last frame of the run (always recorded)."""

    def close(self) -> None:
        """Flush and release resources; called once, also after errors and Ctrl-C."""


@runtime_checkable
class MarksIntervals(Protocol):
    """A reporter that also says where the interval fields of the frames restart.

    After every frame, if any reporter's :meth:`marks_interval` says so, the interval
    quantities (``dissipation``, ``displacement``) count from that frame on.  The engine
    keeps one running float64 sum per bottom particle between marks, so the recorded
    values do not depend on how long the run has gone; the marks of all reporters
    together cut the intervals, so a reporter that wants intervals of its own without
    cutting the others' takes differences of :meth:`Frame.cumulative` instead.
    """

    def marks_interval(self, step: int) -> bool:
        """Whether the interval quantities restart after the frame of ``step``."""


@runtime_checkable
class BetweenFrames(Protocol):
    """A reporter that also acts where no frame is half reported (a checkpoint writer).

    :meth:`between_frames` is called before each advance to the next requested frame: every
    frame so far has been reported and its interval marked, so the whole state (the
    simulation's and the other reporters') can be saved there and resumed bit for bit.
    """

    def between_frames(self, step: int) -> None:
        """Act at the simulation's current ``step`` (reporters may be flushed, not fed)."""
