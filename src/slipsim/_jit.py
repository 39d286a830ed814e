"""One place for Numba: compilation options and the on-disk cache location.

The cache directory is ``$SLIPSIM_CACHE_DIR`` if set, else Numba's own choice
(next to the sources when writable, else the user cache directory), so that a
read-only installation still caches.  It must be set before Numba is imported.
"""
from __future__ import annotations

import functools
import os
import types

if os.environ.get("SLIPSIM_CACHE_DIR") and not os.environ.get("NUMBA_CACHE_DIR"):
    os.environ["NUMBA_CACHE_DIR"] = os.environ["SLIPSIM_CACHE_DIR"]

import llvmlite.binding  # noqa: E402
import numba  # noqa: E402

#: error_model="numpy" lets LLVM vectorise loops with divisions (no ZeroDivisionError branch).
_OPTIONS = dict(cache=True, error_model="numpy", boundscheck=False, nogil=True)

#: Serial kernels.
kernel = functools.partial(numba.njit, **_OPTIONS)
#: Kernels with ``prange`` loops: threads split rows, never a sum (results do not depend on threads).
#: No loop fusion: the time loop's loops differ in range or are split by serial work, so none
#: fuses, and the fusion analysis of their large bodies cost a tenth of the cold compile.
parallel_kernel = functools.partial(numba.njit, parallel={"fusion": False}, **_OPTIONS)
#: Scalar laws, inlined into the kernels that map them over the system (by Numba, before
#: typing, so that their loops vectorise).
law = functools.partial(numba.njit, inline="always", **_OPTIONS)
#: A small law written out many times in a vectorised loop (one bond of the 18): compiled
#: once and inlined by LLVM, not by Numba.  The results are bitwise the same, and Numba's
#: inlining of 4 × 18 copies took most of the cold compilation (docs/performance.md).
inlined_by_llvm = functools.partial(numba.njit, **_OPTIONS)

#: Kernels for one thread, the twins of parallel ones (``serial_twin``).  No NRT: its reference
#: counts of the arrays handed to inlined functions are calls inside the particle loops, and
#: LLVM vectorises no loop with a call in it.
serial_kernel = functools.partial(numba.njit, _nrt=False, **_OPTIONS)

prange = numba.prange

#: How many run-time overlap checks of its arrays LLVM may emit to vectorise a loop
#: (``-vectorize-memory-check-threshold``, 128 by default).  In a parfor body Numba tells
#: LLVM that no two arrays overlap; outside one it cannot, and the particle loops of a
#: serial twin, which read and write some twenty arrays, need up to a thousand checks: under
#: the default they stay scalar, 3.5x slower (docs/performance.md, round five).  The checks
#: are exact, so no result changes, here or in any other code compiled in this process.
VECTORIZE_MEMORY_CHECKS = 4096
llvmlite.binding.set_option("slipsim", f"-vectorize-memory-check-threshold={VECTORIZE_MEMORY_CHECKS}")


def serial_twin(parallel: numba.core.registry.CPUDispatcher, name: str):
    """``parallel``'s Python function compiled as a ``serial_kernel`` (each ``prange`` a
    ``range``) under another name: Numba's cache tells its entries apart by the function's
    name and bytecode, not by its compile options, so two builds of one function would
    overwrite each other's."""
    fn = parallel.py_func
    code = fn.__code__.replace(co_name=name, **({"co_qualname": name}
                                                 if hasattr(fn.__code__, "co_qualname") else {}))
    twin = types.FunctionType(code, fn.__globals__, name, fn.__defaults__, fn.__closure__)
    twin.__qualname__ = name
    twin.__module__ = fn.__module__
    twin.__doc__ = f"``{fn.__name__}`` compiled for one thread (``_jit.serial_twin``)."
    return serial_kernel(twin)


def available_threads() -> int:
    return numba.config.NUMBA_NUM_THREADS


def set_threads(n: int) -> None:
    numba.set_num_threads(n)
