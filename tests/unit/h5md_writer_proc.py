"""Fake frames for the H5MD tests, and a writer process to kill or to read from.

Imported by ``test_h5md.py`` (for :class:`FakeFrame` and the expected values) and run by
it as a subprocess::

    python h5md_writer_proc.py loop DIR      # write frames forever, flushing constantly
    python h5md_writer_proc.py hold DIR N    # write N frames, flush, print "flushed",
                                             # wait for a line on stdin, write N more, close
"""
from __future__ import annotations

import json
import sys

import numpy as np

from slipsim.observables import FIELDS, SERIES

DT = 0.5e-3
SHAPE = (6, 4, 3)  # nx, ny, nz
CONFIG_TOML = 'title = "fake"\n\n[slider]\nnx = 6\nny = 4\nnz = 3\n\n[output]\nseries_every = 1\n'
CONFIG_JSON = json.dumps({"title": "fake", "slider": {"nx": 6, "ny": 4, "nz": 3}})
DERIVED = {"l0": 0.25, "m0": 2.0, "n_junctions_max": 7, "dt": DT}


def series_value(name: str, step: int):
    k = list(SERIES).index(name)
    if SERIES[name].vector:
        return np.array([step + 0.25 * k, -float(step), 100.0 * k + 0.5])
    return float(step) + 0.25 * k


def field_value(name: str, step: int, nx: int, ny: int) -> np.ndarray:
    k = list(FIELDS).index(name)
    iy, ix = np.mgrid[0:ny, 0:nx]
    a = step + 10.0 * iy + 0.1 * ix + 1000.0 * k
    if FIELDS[name].vector:
        return np.stack([a, -a, a + 0.5], axis=-1)
    return a


def positions(step: int, n: int) -> np.ndarray:
    return np.arange(3 * n, dtype=np.float64).reshape(n, 3) * 1e-3 + step


def velocities(step: int, n: int) -> np.ndarray:
    return -positions(step, n) * 2.0


def forces(step: int, n: int) -> np.ndarray:
    return positions(step, n) * 3.0


def contacts(step: int, n: int) -> np.ndarray:
    return np.arange(n, dtype=np.float64) % 3 + step


class FakeFrame:
    """A deterministic stand-in for the engine's Frame; counts what was asked for."""

    calls: dict

    def __init__(self, step: int, shape=SHAPE):
        self.step = int(step)
        self.time = self.step * DT
        self.nx, self.ny, self.nz = shape
        self.calls = {"series": 0, "fields": 0, "positions": 0, "velocities": 0, "forces": 0, "contacts": 0}

    def series(self):
        self.calls["series"] += 1
        return {name: series_value(name, self.step) for name in SERIES}

    def fields(self):
        self.calls["fields"] += 1
        return {name: field_value(name, self.step, self.nx, self.ny) for name in FIELDS}

    def positions(self):
        self.calls["positions"] += 1
        return positions(self.step, self.nx * self.ny * self.nz)

    def velocities(self):
        self.calls["velocities"] += 1
        return velocities(self.step, self.nx * self.ny * self.nz)

    def forces(self):
        self.calls["forces"] += 1
        return forces(self.step, self.nx * self.ny * self.nz)

    def contacts(self):
        self.calls["contacts"] += 1
        return contacts(self.step, self.nx * self.ny * self.nz)


def base_positions(n: int = 10) -> np.ndarray:
    return np.column_stack([np.arange(n) * 0.1, np.zeros(n), np.full(n, -0.05)])


def make_writer(directory, *, series_every=1, field_every=3, snapshot_every=5, flush_seconds=2.0,
                shape=SHAPE, base=None, **kw):
    from slipsim.io.h5md import H5MDWriter

    return H5MDWriter(
        directory,
        config_toml=CONFIG_TOML,
        config_json=CONFIG_JSON,
        derived=DERIVED,
        seed=1234,
        version="0.1.0-test",
        shape=shape,
        base_positions=base_positions() if base is None else base,
        series_every=series_every,
        field_every=field_every,
        snapshot_every=snapshot_every,
        flush_seconds=flush_seconds,
        **kw,
    )


def drive(writer, start: int, stop: int) -> int:
    """Advance like the engine would: jump to next_step, report, repeat; return the next step."""
    step = start
    while step < stop:
        nxt = writer.next_step(step)
        if nxt is None or nxt >= stop:
            return stop
        writer.report(FakeFrame(nxt))
        step = nxt + 1
    return step


def main(argv):
    mode, directory = argv[0], argv[1]
    if mode == "loop":
        # a bigger slider so that much of the time is spent inside HDF5 writes and flushes
        shape = (24, 16, 4)
        w = make_writer(directory, series_every=1, field_every=2, snapshot_every=3,
                        flush_seconds=0.0, shape=shape)
        print("started", flush=True)
        step = 0
        while True:
            f = FakeFrame(step, shape)
            w.report(f)
            step = w.next_step(step + 1)
    elif mode == "hold":
        n = int(argv[2])
        w = make_writer(directory, flush_seconds=3600.0)
        step = drive(w, 0, n)
        w.flush()
        print("flushed", flush=True)
        sys.stdin.readline()
        drive(w, step, 2 * n)
        w.report(FakeFrame(2 * n), final=True)
        w.close()
        print("closed", flush=True)
    else:
        raise SystemExit(f"unknown mode {mode!r}")


if __name__ == "__main__":
    main(sys.argv[1:])
