"""Benchmarks (``rollsphere bench ...``): they measure and print, they never assert.

Each benchmark times whole time steps after a warm-up (the first call compiles or loads the numba
kernels from the cache; its time is reported separately as ``jit_or_cache_load_s``) and prints the
median over several timed batches; the last line is ``ns_per_cell_step: X``.
"""
from __future__ import annotations

import statistics
import time

import numba
import numpy as np

from .discrete.threads import threaded
from .scene import resolve


def poiseuille_scene(cells: int, name: str = "bench-fluid", **changes) -> dict:
    """The paper's channel without the particle: cubic box, N^3 cells, Re_ref = 10, laminar
    Poiseuille flow; ``changes`` replace whole top-level sections."""
    raw = {"name": f"{name}-{cells}", "domain": {"size": [1.0, 1.0, 1.0]},
           "grid": {"cells": [cells, cells, cells]}, "driving": {"re_ref": 10.0},
           "time": {"t_end": 1.0, "cfl": 0.5}}
    return resolve(dict(raw, **changes))


def time_steps(sim, steps: int, batches: int) -> tuple[float, list[float]]:
    """(warm-up seconds, seconds per step of each timed batch)."""
    t0 = time.perf_counter()
    dt = sim.stable_dt()
    sim.step(dt)
    warm = time.perf_counter() - t0
    per_step = []
    for _ in range(batches):
        t0 = time.perf_counter()
        for _ in range(steps):
            sim.step(dt)
        per_step.append((time.perf_counter() - t0) / steps)
    return warm, per_step


def report(name: str, cells: int, threads: int, warm: float, per_step: list[float], extra=()):
    med = statistics.median(per_step)
    print(f"benchmark: {name}")
    print(f"cells: {cells}")
    print(f"threads: {threads}")
    print(f"jit_or_cache_load_s: {warm:.3f}")
    print(f"step_s_batches: {' '.join(f'{s:.5f}' for s in per_step)}")
    for line in extra:
        print(line)
    print(f"step_s_median: {med:.5f}")
    print(f"ns_per_cell_step: {med / cells * 1e9:.1f}")


class PhaseTimer:
    """Exclusive wall time of named phases: methods and module functions of a running simulation
    wrapped in timers (a phase called inside another is taken out of the outer one)."""

    def __init__(self):
        self.seconds = {}
        self._stack = []
        self._undo = []

    def wrap(self, owner, attr: str, phase: str):
        if owner is None or not hasattr(owner, attr):
            return
        inner = getattr(owner, attr)

        def timed(*args, **kwargs):
            self._stack.append(0.0)
            t0 = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                dt = time.perf_counter() - t0
                child = self._stack.pop()
                self.seconds[phase] = self.seconds.get(phase, 0.0) + dt - child
                if self._stack:
                    self._stack[-1] += dt

        own = vars(owner)
        self._undo.append((owner, attr, attr in own, own.get(attr)))
        setattr(owner, attr, timed)

    def restore(self):
        for owner, attr, had_own, value in reversed(self._undo):
            if had_own:
                setattr(owner, attr, value)
            else:  # the timer shadowed a method of the class: remove it
                delattr(owner, attr)
        self._undo = []


def phase_timers(sim) -> PhaseTimer:
    """The phases of a step of ``sim`` (README "The command line", docs/performance.md)."""
    from .discrete import operators as op
    from .dynamics import simulation

    pt = PhaseTimer()
    fl = sim.fluid
    pt.wrap(op, "convection", "convection")
    pt.wrap(fl, "predictor", "predictor (explicit terms)")
    pt.wrap(fl, "helmholtz", "Helmholtz (implicit viscous)")
    pt.wrap(fl.solvers, "poisson", "Poisson solve")
    pt.wrap(fl, "project", "projection (divergence, gradient)")
    if sim.ibm is not None:
        pt.wrap(sim.ibm, "place", "IBM markers and supports")
        pt.wrap(sim.ibm, "force_converged", "IBM forcing solve (spread/interpolate)")
        pt.wrap(sim.ibm, "force", "IBM forcing loops (spread/interpolate)")
        pt.wrap(sim.ibm, "inner_integrals", "inner-fluid integrals")
        pt.wrap(sim, "update_particles", "particle update")
    if sim.collisions is not None:
        pt.wrap(simulation, "integrate", "collisions")
        pt.wrap(sim.collisions, "fluid_forces_off", "collisions")
    if sim.ledger is not None:
        for name in ("begin_step", "end_step", "fluid_explicit", "fluid_viscous", "ibm_force",
                     "particle_forces"):
            pt.wrap(sim.ledger, name, "ledger (budgets)")
    pt.wrap(simulation, "check_health", "health check")
    pt.wrap(sim, "record_history", "history")
    return pt


def phase_lines(sim, steps: int, per_step_s: float, shares=None) -> list[str]:
    """Per-phase breakdown of ``steps`` more steps (after the timed batches), and the output;
    ``shares``, a dict, receives each phase's share of the step."""
    import tempfile

    from .io.outputs import write_outputs

    pt = phase_timers(sim)
    dt = sim.stable_dt()
    t0 = time.perf_counter()
    try:
        for _ in range(steps):
            sim.step(dt)
    finally:
        pt.restore()
    total = (time.perf_counter() - t0) / steps
    with tempfile.TemporaryDirectory(prefix="rollsphere-bench-") as tmp:
        t1 = time.perf_counter()
        write_outputs(sim, tmp, 0.0)
        out_s = time.perf_counter() - t1
    lines = [f"phases of a step (ms per step, share; {steps} steps with timers, "
             f"{total * 1e3:.2f} ms per step against {per_step_s * 1e3:.2f} untimed):"]
    for name, sec in sorted(pt.seconds.items(), key=lambda kv: -kv[1]):
        if shares is not None:
            shares[name] = sec / steps / total
        lines.append(f"  {name:40s} {sec / steps * 1e3:9.3f}  {sec / steps / total:6.1%}")
    rest = total - sum(pt.seconds.values()) / steps
    lines.append(f"  {'other (time step, RK bookkeeping, ...)':40s} {rest * 1e3:9.3f}  {rest / total:6.1%}")
    lines.append(f"  {'output (run.h5, run.xmf, summary.json)':40s} {out_s * 1e3:9.3f}  once per run")
    return lines


# Memory traffic of one fluid sub-step, counted from the kernels (fluid.py, operators.py,
# poisson.py) in passes over a cell field (8 bytes per cell read or written; the write-allocate
# reads of the caches and the extra passes of the 2-D FFTs come on top, so this is a lower bound):
FLUID_SUBSTEP_PASSES = {
    "convection (reads u v w, writes N_u N_v N_w)": 6,
    "predictors u, v, w (each reads a, p, N, N_old, writes a~)": 15,
    "Helmholtz right-hand sides r = a~ - a (each reads 2, writes 1)": 9,
    "Helmholtz solves (each FFT r -> r^, Thomas r^ twice and its cp, FFT back)": 30,
    "a* = a + d (each reads 2, writes 1)": 9,
    "divergence (reads u* v* w*, writes r)": 4,
    "Poisson solve (FFT, Thomas, FFT back)": 10,
    "u = u* copies (each reads 1, writes 1)": 6,
    "projection (reads u v w p phi, writes u v w p)": 9,
}


def fluid_step_bytes_per_cell() -> int:
    """Bytes moved per cell and fluid step (three sub-steps), counted (FLUID_SUBSTEP_PASSES)."""
    return 3 * 8 * sum(FLUID_SUBSTEP_PASSES.values())


@threaded()
def _stream_copy(a, b):
    for i in numba.prange(a.shape[0]):
        a[i] = b[i]


@threaded()
def _stream_triad(a, b, c, s):
    for i in numba.prange(a.shape[0]):
        a[i] = b[i] + s * c[i]


def stream(cells: int, threads: int, repeats: int = 20):
    """STREAM-like bandwidth of the machine on arrays the size of an N^3 field: copy (a = b, 16
    bytes per element) and triad (a = b + s c, 24 bytes), with numba kernels (serial or parallel by
    ``threads``), best of ``repeats``; and the counted traffic of the fluid step against it."""
    n = cells ** 3
    a, b, c = np.zeros(n), np.ones(n), np.full(n, 2.0)
    _stream_copy(a, b)
    _stream_triad(a, b, c, 3.0)
    best = {"copy": np.inf, "triad": np.inf}
    for _ in range(repeats):
        t0 = time.perf_counter()
        _stream_copy(a, b)
        best["copy"] = min(best["copy"], time.perf_counter() - t0)
        t0 = time.perf_counter()
        _stream_triad(a, b, c, 3.0)
        best["triad"] = min(best["triad"], time.perf_counter() - t0)
    copy_gbs = 16 * n / best["copy"] / 1e9
    triad_gbs = 24 * n / best["triad"] / 1e9
    print("benchmark: stream")
    print(f"cells: {n}")
    print(f"threads: {threads}")
    print(f"copy_GBs: {copy_gbs:.2f}")
    print(f"triad_GBs: {triad_gbs:.2f}")
    print(f"fluid_step_bytes_per_cell_counted: {fluid_step_bytes_per_cell()}")
    print(f"fluid_step_ns_per_cell_at_copy_bandwidth: {fluid_step_bytes_per_cell() / copy_gbs:.1f}")


def fluid_step(cells: int, threads: int, steps: int, batches: int, phases: bool = True):
    from .dynamics.simulation import Simulation

    sim = Simulation(poiseuille_scene(cells), threads=threads)
    warm, per_step = time_steps(sim, steps, batches)
    med = statistics.median(per_step)
    nbytes = fluid_step_bytes_per_cell()
    extra = [f"fft_backend: {sim.fluid.solvers.backend}",
             f"bytes_per_cell_step_counted: {nbytes}",
             f"effective_bandwidth_GBs: {nbytes / (med / sim.grid.cells * 1e9):.2f}"]
    if phases:
        extra += phase_lines(sim, steps, statistics.median(per_step))
    report("fluid-step", sim.grid.cells, threads, warm, per_step, extra)


def scene_step(scene_path: str, threads: int, steps: int, batches: int, overrides=()):
    """Steps of a scene (default the paper's, budgets off unless asked) against the particle-free
    fluid step of the same grid. The batches of the two alternate in one process, so that their
    ratio is robust to a machine whose load changes."""
    from .scene import load_scene
    from .dynamics.simulation import Simulation

    scene = load_scene(scene_path, ["budgets.enabled=false", *overrides])
    sim = Simulation(scene, threads=threads)
    ref = Simulation(dict(scene, particles=[], name=scene["name"] + "-fluid-only"), threads=threads)
    warm, _ = time_steps(sim, 1, 0)
    time_steps(ref, 1, 0)
    per_step, per_step_ref = [], []
    for _ in range(batches):
        per_step += time_steps(sim, steps, 1)[1]
        per_step_ref += time_steps(ref, steps, 1)[1]
    med_ref = statistics.median(per_step_ref)
    ratios = [a / b for a, b in zip(per_step, per_step_ref)]
    extra = [f"markers: {sim.ibm.n_markers if sim.ibm else 0}",
             f"fluid_only_step_s_median: {med_ref:.5f}",
             f"ratio_batches: {' '.join(f'{r:.3f}' for r in ratios)}",
             # the fastest batch of each is the least disturbed by other work on the machine
             f"ratio_of_fastest_batches: {min(per_step) / min(per_step_ref):.3f}",
             f"ratio_to_fluid_step: {statistics.median(ratios):.3f}"]
    extra += phase_lines(sim, steps, statistics.median(per_step))
    report(f"scene-step {scene['name']}", sim.grid.cells, threads, warm, per_step, extra)


def startup(cells: int, threads: int, steps: int | None, cfl: float | None):
    """Time to solution: start-up Poiseuille flow of the paper's channel (N^3 cells, Re_ref = 10)
    from rest to exactly t = 2.5 t_ref, end to end; prints the wall time and the profile error
    max |<u> - u_exact| / u_exact(centre) against the Fourier series."""
    from .analysis.exact import startup_poiseuille
    from .dynamics.simulation import Simulation

    time_control = {"t_end": 2.5, "unit": "t_ref"}
    time_control.update({"cfl": cfl} if cfl else {"dt": 2.5 / (steps or 110)})
    scene = poiseuille_scene(cells, "startup", initial={"flow": "rest"}, time=time_control)
    sim = Simulation(scene, threads=threads)
    sim.step(1e-6)  # compile or load the kernels: not part of the time to solution
    sim = Simulation(scene, threads=threads)
    t0 = time.perf_counter()
    while sim.time < scene["time"]["t_end"] * (1 - 1e-14):
        sim.step(sim.next_dt())
    wall = time.perf_counter() - t0
    g, fl = sim.grid, sim.fluid
    exact = startup_poiseuille(g.y_centre, sim.time, g.ly, fl.nu, fl.body_force[0] / fl.rho)
    centre = startup_poiseuille(g.ly / 2, sim.time, g.ly, fl.nu, fl.body_force[0] / fl.rho)
    err = float(np.abs(fl.state.u.mean(axis=(0, 2)) - exact).max() / centre)
    print("benchmark: startup")
    print(f"cells: {g.cells}")
    print(f"threads: {threads}")
    print(f"steps: {sim.step_count}")
    print(f"t_end: {sim.time:.15g}")
    print(f"profile_error: {err:.3e}")
    print(f"wall_time_s: {wall:.3f}")


def many_particles_scene(n: int = 100, cpd: float = 6.0) -> dict:
    """n free spheres (D = 0.1) resting side by side on the bottom wall of a sheared 1 x 0.5 x 1
    channel under gravity (a square lattice, every sphere touching the wall and its neighbours):
    the worst case for the contact model."""
    d = 0.1
    side = int(round(n ** 0.5))
    pos = [[(i + 0.5) * d, d / 2, (k + 0.5) * d] for i in range(side) for k in range(side)][:n]
    length = side * d
    return resolve({
        "name": f"bench-{n}-particles", "domain": {"size": [length, 0.5, length]},
        "grid": {"cells_per_diameter": cpd}, "fluid": {"viscosity": 0.01},
        "walls": {"top_velocity": [1.0, 0.0]}, "gravity": {"vector": [0.0, -5.0, 0.0]},
        "particles": [{"diameter": d, "density_ratio": 2.5, "position": p} for p in pos],
        "time": {"t_end": 10.0, "cfl": 0.5},
    })


def collisions_cost(n: int, threads: int, steps: int, batches: int):
    """Share of the step spent in the collision model (pair search, forces, sub-stepping) for a
    scene with n free particles."""
    from .dynamics.simulation import Simulation

    sim = Simulation(many_particles_scene(n), threads=threads)
    for _ in range(20):  # let the bed settle into contacts
        sim.step(sim.next_dt())
    warm, per_step = time_steps(sim, steps, batches)
    contacts = int(sim.collisions.records()["touching"].sum())
    shares = {}
    phases = phase_lines(sim, steps, statistics.median(per_step), shares)
    report(f"collisions {n} particles", sim.grid.cells, threads, warm, per_step,
           [f"particles: {n}", f"contacts_touching: {contacts}", *phases,
            f"collision_share_of_step: {shares.get('collisions', 0.0):.4f}"])


def bed_scene(n: int, cpd: float = 8.0, size=(16, 8, 16)) -> dict:
    """A bed of n grains (D = ly / size[1]) settled on the bottom wall of a laminar channel, the
    bed study's scene (config/scenes/bed.yaml) on a fixed grid: n only changes the grains (all
    free: a fixed bottom layer would hold every grain of the thin beds out of the contact model)."""
    from .scene import load_scene

    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "config/scenes/bed.yaml"
    return load_scene(str(path), [
        f"domain.size_in_diameters={list(size)}", f"grid.cells_per_diameter={cpd}",
        f"bed.count={n}", f"bed.diameter={1.0 / size[1]!r}", "bed.settle.loose_fraction=0.3",
        "bed.fixed_bottom_layer=false", "initial.flow=laminar"])


def bed_scaling(counts, threads: int, steps: int, batches: int, cpd: float = 8.0,
                compare_threads: int | None = None):
    """Cost of a step against the number of grains at a fixed grid (issue 17): for each count, the
    step's median, its phases and the collision model's share; a table at the end. With
    ``compare_threads`` T each bed is stepped again on T threads in the same process (the same
    settled bed, memoised, from the same state), alternating one batch each; the table's step
    times are then those A/B batches' medians, with the speed-up (the phases are of the first,
    one-thread timing)."""
    from .discrete.threads import set_threads
    from .dynamics.simulation import Simulation

    rows = []
    for n in counts:
        t0 = time.perf_counter()
        scene = bed_scene(n, cpd)
        sim = Simulation(scene, threads=threads)
        setup = time.perf_counter() - t0
        warm, per_step = time_steps(sim, steps, batches)
        shares = {}
        med = statistics.median(per_step)
        phases = phase_lines(sim, steps, med, shares)
        ibm = sum(v for k, v in shares.items() if k.startswith(("IBM", "inner", "particle update")))
        med_t = None
        if compare_threads:
            set_threads(compare_threads)
            other = Simulation(scene, threads=compare_threads)
            warm_t, _ = time_steps(other, steps, 0)
            set_threads(threads)
            other.load_state_dict(sim.state_dict())  # the same flow and bed from here on
            other.restore_clock(sim.time, sim.step_count, sim.max_divergence)
            one, more = [], []
            for _ in range(batches):  # A/B in turn: the same machine load for both
                for s_, out, t in ((sim, one, threads), (other, more, compare_threads)):
                    set_threads(t)
                    out.extend(time_steps(s_, steps, 1)[1])
            med, med_t = statistics.median(one), statistics.median(more)
            report(f"bed of {n} grains, {compare_threads} threads", other.grid.cells,
                   compare_threads, warm_t, more, [f"particles: {n}"])
            print()
            set_threads(threads)
        rows.append((n, sim.ibm.n_markers if sim.ibm else 0, med, ibm, shares.get("collisions", 0.0),
                     setup, med_t))
        report(f"bed of {n} grains", sim.grid.cells, threads, warm, per_step,
               [f"particles: {n}", f"set_up_with_settling_s: {setup:.2f}", *phases])
        print()
    print(f"bed scaling at {rows and sim.grid.cells} cells, {threads} thread(s): per step")
    extra = f" {f'{compare_threads} thr ms':>10s} {'speed-up':>9s}" if compare_threads else ""
    print(f"  {'grains':>7s} {'markers':>8s} {'step ms':>9s} {'IBM+particles':>14s} "
          f"{'collisions':>11s} {'ms per grain':>13s}{extra}")
    base = rows[0][2] * (1 - rows[0][3] - rows[0][4]) if rows else 0.0
    for n, m, med, ibm, col, _, med_t in rows:
        more = f" {med_t * 1e3:10.1f} {med / med_t:9.2f}" if med_t else ""
        print(f"  {n:7d} {m:8d} {med * 1e3:9.1f} {ibm:14.1%} {col:11.1%} "
              f"{(med - base) / n * 1e3:13.3f}{more}")


_COLD_START = """
import sys, time
t0 = time.perf_counter()
from rollsphere.scene import load_scene
from rollsphere.dynamics.simulation import Simulation
t1 = time.perf_counter()
sim = Simulation(load_scene(sys.argv[1], sys.argv[2:]), threads=1)
t2 = time.perf_counter()
dt = sim.next_dt()
sim.step(dt)
t3 = time.perf_counter()
sim.step(dt)
t4 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2, t4 - t3)
"""


def cold_start(scene_path: str, overrides=()):
    """Time before the first step of a scene in a new process with an empty numba cache, then again
    with the cache that process left: import, set-up, the first step (which compiles or loads the
    kernels), less one step. One thread."""
    import os
    import subprocess
    import sys
    import tempfile

    print("benchmark: cold-start")
    print(f"scene: {scene_path}")
    with tempfile.TemporaryDirectory(prefix="rollsphere-cold-") as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("empty_cache", "warm_cache"):
            res = subprocess.run([sys.executable, "-c", _COLD_START, scene_path, *overrides],
                                 env=env, capture_output=True, text=True, check=True)
            imp, setup, first, step = (float(x) for x in res.stdout.split())
            print(f"{label}: import {imp:.2f} s, set-up {setup:.2f} s, first step {first:.2f} s, "
                  f"a step {step:.3f} s")
            print(f"{label}_before_first_step_s: {imp + setup + first - step:.2f}")
