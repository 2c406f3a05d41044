"""Thread count and the kernels that follow it (issue 16).

A ``prange`` kernel is compiled twice, each on first use: plainly (``prange`` then runs as
``range``) while numba runs one thread, and with ``parallel=True`` otherwise. The loop bodies are
the same arithmetic in the same order within each i, so the two give bitwise the same result; the
serial one compiles about three times faster (2.7 s against 8 s for ``convection``, measured) and
skips the thread pool, and a one-thread run never compiles the parallel one.
"""
from __future__ import annotations

import functools
import os
import types

# numba's OpenMP threads spin after each parallel region, and FFTW's own threads then wait for the
# cores: with two of each the 48^3 step took 143 ms against 46 ms with passive waiting (measured,
# docs/performance.md). Read when the OpenMP runtime starts, so set before numba launches its
# threads; a value the user set is kept.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numba  # noqa: E402

_state = {"threads": 1}


def set_threads(threads: int):
    """numba's thread count (process-wide) and the choice of kernel variant."""
    numba.set_num_threads(threads)
    _state["threads"] = int(threads)


def threads() -> int:
    return _state["threads"]


class ThreadedKernel:
    """``serial`` and ``parallel`` dispatchers of one Python function; a call goes to the one that
    matches :func:`set_threads`. Only for kernels called from Python (numba cannot call it)."""

    def __init__(self, fn, flags):
        self.serial = numba.njit(cache=True, **flags)(fn)
        twin = types.FunctionType(fn.__code__, fn.__globals__, fn.__name__, fn.__defaults__,
                                  fn.__closure__)
        twin.__qualname__ = fn.__qualname__ + "_parallel"  # its own numba cache file
        twin.__module__ = fn.__module__
        self.parallel = numba.njit(cache=True, parallel=True, **flags)(twin)
        functools.update_wrapper(self, fn)

    def __call__(self, *args):
        if _state["threads"] > 1:
            return self.parallel(*args)
        return self.serial(*args)


def threaded(**flags):
    """Decorator: a :class:`ThreadedKernel` with numba ``flags`` (besides cache and parallel)."""
    return lambda fn: ThreadedKernel(fn, flags)
