"""One place for Numba: compilation options and the on-disk cache location.

The cache directory is ``$SLIPSIM_CACHE_DIR`` if set, else Numba's own choice
(next to the sources when writable, else the user cache directory), so that a
read-only installation still caches.  It must be set before Numba is imported.
"""
from __future__ import annotations

import functools
import os

if os.environ.get("SLIPSIM_CACHE_DIR") and not os.environ.get("NUMBA_CACHE_DIR"):
    os.environ["NUMBA_CACHE_DIR"] = os.environ["SLIPSIM_CACHE_DIR"]

import numba  # noqa: E402

#: error_model="numpy" lets LLVM vectorise loops with divisions (no ZeroDivisionError branch).
_OPTIONS = dict(cache=True, error_model="numpy", boundscheck=False, nogil=True)

#: Serial kernels.
kernel = functools.partial(numba.njit, **_OPTIONS)
#: Kernels with ``prange`` loops: threads split rows, never a sum (results do not depend on threads).
parallel_kernel = functools.partial(numba.njit, parallel=True, **_OPTIONS)
#: Scalar laws, inlined into the kernels that map them over the system.
law = functools.partial(numba.njit, inline="always", **_OPTIONS)

prange = numba.prange


def available_threads() -> int:
    return numba.config.NUMBA_NUM_THREADS


def set_threads(n: int) -> None:
    numba.set_num_threads(n)
