"""The simulation: owns the state and the only time loop.

Loop order (``Simulation.run``):

1. let the reporters that act between frames (checkpoints) act, then ask every reporter
   for the next step it wants (the final step is always wanted);
2. advance the compiled kernel to one step past it, in chunks short enough for
   progress lines and Ctrl-C (the kernel runs many steps per call);
3. build one :class:`SystemFrame` of that step — both leapfrog buffers together hold
   x(t) and v(t) — and hand it to every reporter that asked for it;
4. repeat until the final step has been reported.

A blow-up detected by the kernel raises :class:`SimulationBlowUp` naming the
quantity, particle, step and time, after the last step whose state passed every check
has been reported as the final frame (so a run that blows up at once still records
step 0); reporters are closed by the caller.
"""
from __future__ import annotations

import contextlib
import signal
import threading
import time as _time
from functools import cached_property
from typing import Callable, Iterable, NamedTuple

import numpy as np

from .._jit import available_threads, set_threads
from ..errors import ConfigError, SimulationBlowUp
from ..interactions import contacts, gravity, load, micro_junctions, piston
from ..interactions.contacts import (
    ERR_BROKEN_TABLE_FULL,
    ERR_JUNCTION_TABLE_FULL,
    ERR_OVERCOMPRESSED,
    OVERCOMPRESSED,
)
from ..model.derived import derive, required_base_length
from .kernels import (
    ACC_DISSIPATED,
    ACC_PISTON_FX,
    ACC_WORK,
    AGE,
    ERR_NONFINITE,
    ERR_OUTSIDE,
    advance,
    advance_serial,
    lattice_energy,
)
from ..io.reporters import BetweenFrames, MarksIntervals
from .system import build_system
from .threads import ThreadChooser

#: Below this many slider particles one thread is faster than starting a parallel region per step.
SERIAL_BELOW = 2000
#: Wall time one compiled call aims at, so that progress and Ctrl-C stay responsive.
CHUNK_SECONDS = 0.25
#: Signals that stop a run between chunks (KeyboardInterrupt from :meth:`Simulation.run`).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class _Mark(NamedTuple):
    """The last interval mark: its step, the bottom layer's positions then (3, ny, nx),
    and the energy each bottom particle had dissipated by then."""

    step: int
    bottom: np.ndarray
    dissipated: np.ndarray


@contextlib.contextmanager
def _interrupt_between_chunks():
    """Turn SIGINT and SIGTERM (a scheduler's wall time) into a flag checked between chunks
    (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield lambda: False
        return
    hits = []
    previous = {sig: signal.signal(sig, lambda signum, frame: hits.append(signum))
                for sig in STOP_SIGNALS}
    try:
        yield lambda: bool(hits)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


class SystemFrame:
    """The observed system at ``step`` (implements :class:`slipsim.io.reporters.Frame`).

    Valid only while reporters are being called: the next advance overwrites the
    buffers it reads.  Every array it returns is a fresh copy.
    """

    def __init__(self, sim: "Simulation", step: int):
        self._sim = sim
        self.step = step
        self.time = step * sim.derived.dt
        s, b = sim.system, step % 2
        self._buffer = b
        # views only: a reporter that looks at the bottom layer (the slip trigger, every
        # few steps) pays for nothing else; the arrays below are computed on first use
        self._half = s.lattice(s.vel, b)                                        # v(t − dt/2)
        self._ahead = s.lattice(s.vel, 1 - b)                                   # v(t + dt/2)
        self._pos = s.lattice(s.pos, b)                                         # x(t)

    @cached_property
    def _vel(self) -> np.ndarray:
        return 0.5 * (self._half + self._ahead)                                 # v(t)

    @cached_property
    def _bottom_vel(self) -> np.ndarray:
        """v(t) of the bottom layer (3, ny, nx), the same values as ``_vel[:, 0]``."""
        return 0.5 * (self._half[:, 0] + self._ahead[:, 0])

    @cached_property
    def _force(self) -> np.ndarray:
        # the kick of step t applied the total force: F(t) = m0 (v(t + dt/2) − v(t − dt/2)) / dt
        d = self._sim.derived
        return (self._ahead - self._half) * (d.m0 / d.dt)

    @cached_property
    def _contact(self) -> np.ndarray:
        # the junction damping was applied with v(t − dt/2): report the force as applied
        c = self._sim.system.contacts
        return c.force - c.damping * self._half[:, 0].reshape(3, -1)

    def positions(self) -> np.ndarray:
        return self._pos.reshape(3, -1).T.copy()

    def velocities(self) -> np.ndarray:
        return self._vel.reshape(3, -1).T.copy()

    def forces(self) -> np.ndarray:
        return self._force.reshape(3, -1).T.copy()

    def contacts(self) -> np.ndarray:
        counts = np.zeros(self._sim.derived.n_slider)
        count = self._sim.system.contacts.count
        counts[:count.size] = count
        return counts

    @cached_property
    def _series(self) -> dict:
        sim, s, d = self._sim, self._sim.system, self._sim.derived
        pos, vel = self._pos, self._vel
        p, acc = s.piston, s.totals.acc
        xw = piston.wall_position(self.time, p.starts, p.positions, p.velocities)
        piston_force = np.array([acc[ACC_PISTON_FX], 0.0, 0.0])
        base_force = self._contact.sum(axis=1)
        # gravity and the load on the top face (normal_load = M g′ + applied)
        total = piston_force + base_force + np.array([0.0, 0.0, -d.normal_load])
        face_x = pos.reshape(3, -1)[0, p.face_index]   # the face's particles in the piston's band
        return {
            "piston_position": xw,
            "piston_force": piston_force,
            "base_force": base_force,
            "total_force": total,
            "com_position": pos.reshape(3, -1).mean(axis=1),
            "com_velocity": vel.reshape(3, -1).mean(axis=1),
            "com_acceleration": total / d.mass_total,
            "contacts": float(s.contacts.count.sum()),
            "energy_kinetic": 0.5 * d.m0 * float((vel * vel).sum()),
            "energy_springs": lattice_energy(s.pos[self._buffer, 0], s.pos[self._buffer, 1],
                                             s.pos[self._buffer, 2], s.springs, s.pad),
            "energy_contacts": sim.junction_energy(pos[:, 0]),
            "energy_piston": piston.energy(face_x, xw, d.kw) if p.face_index.size else 0.0,
            "energy_gravity": gravity.energy(pos[2], d.m0, d.g),
            "energy_load": load.energy(pos[2, -1], d.top_force),
            "work_piston": float(acc[ACC_WORK]),
            "energy_dissipated": float(acc[ACC_DISSIPATED]),
        }

    def series(self) -> dict:
        return dict(self._series)

    @cached_property
    def _fields(self) -> dict:
        sim, s = self._sim, self._sim.system
        nx, ny, _ = s.shape
        bottom = self._pos[:, 0]
        v = self._bottom_vel.transpose(1, 2, 0)  # (ny, nx, 3) view; np.moveaxis costs more
        force = self._contact
        fields = {
            "speed": np.sqrt((v * v).sum(axis=-1)),
            "velocity": v,
            "shear_force": force[0].reshape(ny, nx),
            "normal_force": force[2].reshape(ny, nx),
            "height": bottom[2].copy(),
            "contacts": s.contacts.count.reshape(ny, nx).astype(np.float64),
            # the interval quantities: since the last mark (Simulation.run)
            "dissipation": s.contacts.dissipation.reshape(ny, nx).copy(),
            "displacement": (bottom - sim._mark.bottom).transpose(1, 2, 0),
        }
        if s.law.aging:
            fields["junction_age"] = sim.junction_age().reshape(ny, nx)
        elif s.micro.on:
            attached = s.sites.wait <= 0.0
            n_attached = attached.sum(axis=1)
            fields["attached_fraction"] = (n_attached / attached.shape[1]).reshape(ny, nx)
            age = np.where(attached, s.sites.age, 0.0).sum(axis=1)
            fields["junction_age"] = (age / np.maximum(n_attached, 1)).reshape(ny, nx)
        return fields

    def fields(self) -> dict:
        return dict(self._fields)

    @property
    def since(self) -> int:
        return self._sim._mark.step

    def cumulative(self) -> dict:
        sim, s = self._sim, self._sim.system
        nx, ny, _ = s.shape
        initial = sim._initial_bottom
        return {"dissipation": (sim._mark.dissipated + s.contacts.dissipation).reshape(ny, nx),
                "displacement": np.moveaxis(self._pos[:, 0] - initial, 0, -1)}


class Simulation:
    """A run of the slider-spring model.

    >>> from slipsim.model.parameters import load_config
    >>> sim = Simulation(load_config(None, ["run.steps=20", "slider.nx=4", "slider.ny=4"]))
    >>> sim.run()
    >>> sim.step > 20
    True
    """

    def __init__(self, config, rng: np.random.Generator | None = None):
        self.config = config
        self.derived = derive(config)
        self.seed_sequence = np.random.SeedSequence(config.seed)
        if rng is None:
            # one child per random component (only the base's roughness so far)
            rng = np.random.default_rng(self.seed_sequence.spawn(1)[0])
        self.system = build_system(config, self.derived, rng)
        self.threads = self._choose_threads(config.integrator.threads)
        # configured for one thread: the serial build (a configuration compiles one of the
        # two; sweep members run on one thread); else the parallel one, also for its chunks
        # on one thread (a busy machine)
        self._kernel = advance_serial if self.threads == 1 else advance
        self.step = 0             # the buffers hold x(t_step), v(t_step − dt/2)
        self._next_observed = 0   # the first step not yet reported
        self._initial_bottom = self.system.lattice(self.system.pos, 0)[:, 0].copy()
        self._mark = _Mark(0, self._initial_bottom, np.zeros(self.system.contacts.count.size))
        self._init_half_step_velocity()

    # -- set-up ------------------------------------------------------------------------
    def _choose_threads(self, threads: int | None) -> int:
        available = available_threads()
        if threads is not None and threads > available:
            raise ConfigError(f"integrator.threads: must be ≤ {available} on this machine "
                              f"(got {threads})")
        n = threads or available
        if self.derived.n_slider < SERIAL_BELOW and threads is None:
            n = 1
        return n

    def _init_half_step_velocity(self) -> None:
        """Set v(−dt/2) = v(0) − F(0) dt/(2 m0) from one probe step on a copy of the state."""
        s = self.system
        saved = s.copy_state()
        self._advance_kernel(0, 1)
        kick = s.vel[1] - s.vel[0]          # F(0) dt / m0 (zero in the unused slots)
        s.restore_state(saved)
        s.vel[0] -= 0.5 * kick

    # -- the loop ------------------------------------------------------------------------
    def _advance_kernel(self, step0: int, n: int, threads: int | None = None) -> int:
        s = self.system
        set_threads(threads or self.threads)
        return self._kernel(s.pos, s.vel, step0, n, *s.kernel_args())

    def advance(self, n: int, threads: int | None = None) -> None:
        """Advance ``n`` steps on ``threads`` threads (default: the configured number; the
        results do not depend on it); raises SimulationBlowUp if the state becomes
        unphysical."""
        done = self._advance_kernel(self.step, n, threads)
        self.step += done
        if self.system.totals.error[0] != 0:
            raise SimulationBlowUp(self._blowup_message())

    def run(self, steps: int | None = None, reporters: Iterable = (),
            progress: Callable | None = None) -> None:
        """Run until step ``steps`` (default: the configured total) has been reported.

        Ctrl-C (SIGINT) and SIGTERM are honoured between compiled chunks, never inside one
        nor inside a reporter, so the state is always consistent (and can be saved, see
        :class:`~slipsim.io.reporters.BetweenFrames`) when KeyboardInterrupt propagates.
        Each chunk runs on the configured threads, or on one while one is faster (a busy
        machine: :mod:`slipsim.engine.threads`); the results are the same.
        """
        with _interrupt_between_chunks() as interrupted:
            self._run(steps, list(reporters), progress, interrupted)

    def _run(self, steps, reporters, progress, interrupted) -> None:
        final = self.derived.steps if steps is None else steps
        # after a bare advance() the buffers hold step − 1 and later only
        self._next_observed = max(self._next_observed, self.step - 1)
        particles = self.derived.n_slider
        chooser = ThreadChooser(self.threads, CHUNK_SECONDS)
        # once: a Protocol isinstance check costs more than a frame the slip trigger looks at
        marking = [r for r in reporters if isinstance(r, MarksIntervals)]
        pausing = [r for r in reporters if isinstance(r, BetweenFrames)]
        t_start = _time.perf_counter()
        steps_start = self.step
        while True:
            for r in pausing:
                r.between_frames(self.step)
            wants = [w for r in reporters if (w := r.next_step(self._next_observed)) is not None]
            target = min(min(wants, default=final), final)
            while self.step < target + 1:
                threads, n = chooser.steps(target + 1 - self.step)
                if interrupted():
                    raise KeyboardInterrupt
                t0 = _time.perf_counter()
                try:
                    self.advance(n, threads)
                except SimulationBlowUp:
                    self.observe_last(reporters)  # the last good frame (step 0 at least)
                    raise
                chooser.record(threads, n, _time.perf_counter() - t0)
                if progress is not None:
                    wall = _time.perf_counter() - t_start
                    done = self.step - steps_start
                    progress(step=min(self.step, final), total=final,
                             sim_time=min(self.step, final) * self.derived.dt,
                             particle_steps_per_s=particles * done / wall if wall > 0 else 0.0,
                             eta_s=(final - self.step) / (done / wall) if done and wall > 0
                             else float("nan"))
            frame = SystemFrame(self, target)
            is_final = target == final
            for r in reporters:
                if is_final or r.next_step(target) == target:
                    r.report(frame, final=is_final)
            if any(r.marks_interval(target) for r in marking):
                self._mark_interval(target)
            self._next_observed = target + 1
            if is_final:
                return

    def save_state(self) -> dict:
        """A copy of the whole dynamical state (in memory), for :meth:`restore_state`."""
        return {"step": self.step, "next_observed": self._next_observed,
                "mark": self._mark._replace(bottom=self._mark.bottom.copy(),
                                            dissipated=self._mark.dissipated.copy()),
                "system": self.system.copy_state()}

    def restore_state(self, saved: dict) -> None:
        """Return to a state from :meth:`save_state`; the run continues bit for bit from it."""
        self.system.restore_state(saved["system"])
        self.step = saved["step"]
        self._next_observed = saved["next_observed"]
        step, bottom, dissipated = saved["mark"]   # a _Mark, or its fields from a checkpoint
        self._mark = _Mark(int(step), bottom.copy(), dissipated.copy())

    def _mark_interval(self, step: int) -> None:
        """Start a new interval after the frame of ``step``: its quantities count from here.

        The dissipation accumulates in place (the kernel's own float64 sum, so that an
        interval's value does not depend on how long the run had been going).
        """
        s = self.system
        open_ = s.contacts.dissipation
        self._mark = _Mark(step, s.lattice(s.pos, step % 2)[:, 0].copy(),
                           self._mark.dissipated + open_)
        open_[...] = 0.0

    def observe_last(self, reporters: Iterable) -> int | None:
        """Report the last complete state as the final frame (after a blow-up); returns its
        step, None when there is none."""
        last = self.step - 1
        if last < 0 or not self._passed_checks(last):
            return None
        # writers skip a step a schedule has already recorded, so this completes the others
        frame = SystemFrame(self, last)
        for r in reporters:
            r.report(frame, final=True)
        self._next_observed = last + 1
        return last

    def _passed_checks(self, last: int) -> bool:
        """Whether the state of step ``last`` (= step − 1) passed every check of the kernel.

        After a blow-up the kernel has completed step ``last``, so its frame can be built,
        but only the position it reached (step ``last`` + 1) may be what failed; a junction
        check of ``last`` itself, or a velocity ahead of it that is not finite, rules its
        frame out too (the frame before is already overwritten).
        """
        s = self.system
        code, _, at = s.totals.error
        if code == 0:
            return True
        return (at == self.step and not s.contacts.err.any()
                and bool(np.isfinite(s.lattice(s.vel, 1 - last % 2)).all()))

    # -- observables needing the junction table ---------------------------------------------
    def junction_energy(self, bottom: np.ndarray) -> float:
        """½ kb (|d| − l0)² over the junctions (the Oslo law: its junctions' and foundation's
        energy, interactions/micro_junctions.py); ``bottom`` is (3, ny, nx)."""
        s, d = self.system, self.derived
        if s.micro.on:
            return micro_junctions.energy(bottom.reshape(3, -1), s.micro.z0, d.kn, d.kt,
                                          s.sites.anchor_x, s.sites.anchor_y)
        return contacts.junction_energy(bottom.reshape(3, -1), s.base.position, s.table.base,
                                        d.kb, d.l0)

    def junction_age(self) -> np.ndarray:
        """Mean age (s) of each bottom particle's junctions at the last step, 0 where it has
        none (the aging law; the ages are those the kernel tested at that step)."""
        s = self.system
        on = s.table.base >= 0
        total = np.where(on, s.table.columns[..., AGE], 0.0).sum(axis=1)
        return total / np.maximum(s.contacts.count, 1)

    def _off_the_base_end(self, pos: np.ndarray) -> str | None:
        """Where a particle below the domain at ``pos`` went off the far end of the base and
        the ``base.length`` the run needs (None: it is not past the end, a real blow-up)."""
        s, d = self.system, self.derived
        base = s.base.position
        if s.micro.on or base.shape[0] == 0 or pos[2] >= s.box.z_lo:
            return None
        end = float(base[:, 0].max())
        if pos[0] <= end:
            return None
        length, need = self.config.base.length, required_base_length(self.config, d)
        told = (f"this run needs base.length >= {need} (the slider's {d.nx} l0, the piston's "
                f"travel of {d.piston_travel / d.l0:.3g} l0 and half a spacing; got {length})"
                if need > length else
                f"base.length = {length} covers the piston's travel of "
                f"{d.piston_travel / d.l0:.3g} l0: the slider slid beyond it")
        return f"(x = {pos[0]:.4g} m, its last particle at x = {end:.4g} m); {told}"

    def _blowup_message(self) -> str:
        code, index, step = (int(v) for v in self.system.totals.error)
        nx, ny, _ = self.system.shape
        ix, iy, iz = index % nx, (index // nx) % ny, index // (nx * ny)
        where = f"particle {index} (ix={ix}, iy={iy}, iz={iz})"
        when = f"at step {step} (t = {step * self.derived.dt:.6g} s)"
        p = self.system.box
        pos = self.system.lattice(self.system.pos, step % 2).reshape(3, -1)[:, index]
        if code == ERR_OUTSIDE and (off := self._off_the_base_end(pos)) is not None:
            return f"the slider left the base {when}: {where} fell off its end {off}"
        if code == ERR_NONFINITE:
            what = "position or velocity is not finite"
        elif code == ERR_OUTSIDE:
            what = (f"left the domain: position ({pos[0]:.4g}, {pos[1]:.4g}, {pos[2]:.4g}) m "
                    f"outside x [{p.x_lo:.3g}, {p.x_hi:.3g}], y [{p.y_lo:.3g}, {p.y_hi:.3g}], "
                    f"z [{p.z_lo:.3g}, {p.z_hi:.3g}]")
        elif code == ERR_OVERCOMPRESSED:
            what = f"junction compressed below {OVERCOMPRESSED}·l0 (driven into the base)"
        elif code == ERR_JUNCTION_TABLE_FULL:
            what = "has more junctions than its table holds (adhesion reach too large?)"
        elif code == ERR_BROKEN_TABLE_FULL:
            what = "has more irreversibly broken junctions than its table holds"
        else:
            what = f"unknown error {code}"
        return f"simulation blew up {when}: {where} {what}"
