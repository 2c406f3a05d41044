"""``rollsphere warm``: compile the kernels of a scene into numba's cache before a study's jobs
fan out (issue 16), so that no job of the study compiles a kernel another already compiled.

numba keys its cache on the argument types, not on the array sizes: three steps of the scene (the
fewest the instantaneous budgets need), its outputs and, when the scene records them, its
budgets, compile every kernel a full run of the scene and its ``rollsphere budgets`` call, for
each thread count asked (one thread compiles the serial variants, more the parallel ones,
``discrete/threads.py``). The temporary run folder is removed afterwards.
"""
from __future__ import annotations

import tempfile
import time

from .dynamics import timing

STEPS = 3


def warm(scene_path: str, sets=(), threads=(1,)) -> dict:
    """Warm the scene with overrides ``sets`` at each thread count; per thread count the jit time
    (compile + cache load), the compile time and the wall time of the warm-up, in seconds."""
    out = {"scene": str(scene_path), "set": list(sets), "threads": {}}
    for n in sorted(set(int(t) for t in threads)):
        out["threads"][str(n)] = warm_one(scene_path, sets, n)
    return out


def warm_one(scene_path: str, sets, threads: int) -> dict:
    from .dynamics.simulation import BlowUpError, Simulation
    from .io.outputs import write_outputs
    from .scene import load_scene

    scene = load_scene(scene_path, list(sets))
    t0, j0, c0 = time.perf_counter(), timing.JIT.total, timing.COMPILE.total
    sim = Simulation(scene, threads=threads)
    blew_up = None
    try:
        for _ in range(STEPS):
            sim.step(sim.next_dt())
    except BlowUpError as exc:  # what compiled up to here is cached; the case is a stress test
        blew_up = str(exc)
    if blew_up is None:
        with tempfile.TemporaryDirectory(prefix="rollsphere-warm-") as tmp:
            write_outputs(sim, tmp, 0.0)
            if scene["budgets"]["enabled"]:
                from .analysis import budgets

                budgets.compute(tmp)
    return {"jit_s": timing.JIT.total - j0, "compile_s": timing.COMPILE.total - c0,
            "wall_s": time.perf_counter() - t0, "blew_up": blew_up}
