"""Where a run's wall time goes (issue 16): set-up, stepping, checkpoints, output, and apart from
them the time numba spends compiling kernels or loading them from its cache.

numba announces two events: ``numba:compiler_lock`` around every dispatch that needs the
compiler (a compilation or a cache load) and ``numba:compile`` around a compilation only. The
outermost of each are summed, so ``jit_s`` = compile + cache load and ``compile_s`` = compile; the
phases of :class:`PhaseClock` report their time with the jit time taken out, so the phases and
``jit_s`` add up to the total.
"""
from __future__ import annotations

import time

from numba.core import event


class _JitTimer(event.Listener):
    def __init__(self, kind: str):
        self.kind = kind
        self.depth = 0
        self.started = 0.0
        self.total = 0.0

    def on_start(self, ev):
        if self.depth == 0:
            self.started = time.perf_counter()
        self.depth += 1

    def on_end(self, ev):
        self.depth -= 1
        if self.depth == 0:
            self.total += time.perf_counter() - self.started


JIT = _JitTimer("numba:compiler_lock")
COMPILE = _JitTimer("numba:compile")
event.register(JIT.kind, JIT)
event.register(COMPILE.kind, COMPILE)

PHASES = ("setup", "stepping", "checkpoint", "output")


class PhaseClock:
    """Wall time per phase of one process's part of a run, without the jit time."""

    def __init__(self):
        self.seconds = dict.fromkeys(PHASES, 0.0)
        self.jit = 0.0
        self.compile = 0.0

    def mark(self) -> tuple[float, float, float]:
        return time.perf_counter(), JIT.total, COMPILE.total

    def add(self, phase: str, since: tuple[float, float, float]):
        """Charge the time since ``since`` (a :meth:`mark`) to ``phase``, its jit part to jit."""
        t0, j0, c0 = since
        jit = JIT.total - j0
        self.seconds[phase] += time.perf_counter() - t0 - jit
        self.jit += jit
        self.compile += COMPILE.total - c0

    def as_dict(self) -> dict:
        out = {f"{p}_s": s for p, s in self.seconds.items()}
        out.update(jit_s=self.jit, compile_s=self.compile,
                   cache_load_s=max(0.0, self.jit - self.compile),
                   total_s=sum(self.seconds.values()) + self.jit)
        return out
