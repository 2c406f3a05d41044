"""The memory a run needs, estimated from the resolved scene before anything is allocated
(README "The command line": ``rollsphere run --dry-run``), and the memory the machine has.

The estimate counts the arrays the solver allocates (``Simulation``: the fluid state and its
provisional copy, the convective terms of two sub-steps, the FFT buffers and the tridiagonal work
arrays of ``discrete.poisson``, the zero fields of the converged forcing), the markers and their
kernel supports (``ibm``), the snapshots held until the end, the particle histories and the budget
ledger, the buffers of the run file written at the end (``io.outputs``: a copy of the final fields,
their cell-centred versions and the temporaries of the transposition), and the resident memory of
the interpreter with numpy, scipy, numba, h5py and the compiled kernels loaded from numba's cache.
That last part and the output buffers are calibrated on this machine from the peak resident memory
(``/usr/bin/time -v``) of the paper scene at 8, 24 and 48 cells per diameter and of a 128^3 channel
(README "The command line"). A first run after an installation compiles the kernels, which takes
about 250 MiB more for a few minutes; that is not counted.
"""
from __future__ import annotations

import math
import os

import numpy as np

from ..analysis.exact import laminar_profile
from .ibm import marker_count
from .ledger import PROFILE_TERMS
from .particles import FORCE_NAMES, STATE_NAMES
from .timestep import dt_limit

F8 = 8  # bytes of a float64
MIB = 2 ** 20
# resident memory of the interpreter, the libraries and the kernels loaded from numba's cache
# (measured: 224 MiB for a channel, 235 MiB with a particle, whose kernels are more)
BASELINE = 224 * MIB
BASELINE_PARTICLES = 11 * MIB
# writing run.h5: besides the copy of the final fields, their cell-centred versions and the
# temporaries of np.roll and of the transposition to (nz, ny, nx): about 4 cell fields (measured)
OUTPUT_EXTRA_FIELDS = 4.0
# per marker: position, desired velocity, force (3 floats each), owner, direction (3), volume,
# active flag, kernel supports (27 indices, 27 weights) and the six (3, n) work vectors of the
# converged forcing
MARKER_BYTES = F8 * (3 * 3 + 1 + 3 + 1 + 27 + 27 + 6 * 3 + 1) + 1
# per array held in a Python list (histories): the numpy object itself
ARRAY_OVERHEAD = 112


def initial_dt(scene) -> float | None:
    """The first time step of the run (``timestep.stable_dt`` on the initial state), None when the
    run would stop at once for want of a step (nothing moves and no time.dt or time.dt_max)."""
    t = scene["time"]
    if t["dt"] is not None:
        return t["dt"]
    d, g = scene["domain"], scene["grid"]
    dx, dy, dz = d["lx"] / g["nx"], d["ly"] / g["ny"], d["lz"] / g["nz"]
    rate = 0.0
    if scene["initial"]["flow"] == "laminar":
        y = (np.arange(g["ny"]) + 0.5) * dy
        mu, f = scene["fluid"]["viscosity"], scene["driving"]["body_force"]
        wb, wt = scene["walls"]["bottom_velocity"], scene["walls"]["top_velocity"]
        u = np.abs(laminar_profile(y, d["ly"], mu, f[0], wb[0], wt[0]))
        w = np.abs(laminar_profile(y, d["ly"], mu, f[2], wb[1], wt[1]))
        rate = float(np.max(u / dx + w / dz))
    h = min(dx, dy, dz)
    acc = max(abs(a) for a in scene["driving"]["body_force"]) / scene["fluid"]["density"]
    if _grains(scene):
        speeds = [sum(abs(c) for c in p["velocity"]) for p in _grains(scene)]
        rate = max(rate, max(speeds) / h)
        acc = max(acc, math.sqrt(sum(c * c for c in scene["gravity"])))
    dt = dt_limit(t, rate, h, acc)
    return dt if math.isfinite(dt) else None


def _grains(scene) -> list:
    """The explicit particles and, for a bed, its grains at the mean diameter and at rest (what
    the estimates need, without settling the bed)."""
    bed = scene.get("bed")
    if not bed:
        return scene["particles"]
    grain = {"diameter": bed["diameter"], "velocity": [0.0, 0.0, 0.0]}
    return scene["particles"] + [grain] * bed["count"]


def estimate_steps(scene) -> int | None:
    """Steps to t_end at the initial time step (the landings on snapshot times and the graded
    start included); a CFL-limited step changes with the flow, so this is an estimate."""
    dt = initial_dt(scene)
    if dt is None:
        return None
    t = scene["time"]
    steps = t["t_end"] / dt + len(scene["output"]["snapshots"])
    if t["startup"] > 0:
        steps += min(t["startup"], t["t_end"]) / dt
    return int(min(math.ceil(steps * (1 - 1e-12)), 2 ** 62))


def estimate(scene) -> dict:
    """The memory of a run of ``scene`` in bytes, by part, and the cells and steps."""
    g = scene["grid"]
    nx, ny, nz = g["nx"], g["ny"], g["nz"]
    n = nx * ny * nz                      # a cell-centred field (u, w, p)
    nv = nx * (ny + 1) * nz               # v, with both walls
    spec, spec_v = nx * ny * (nz // 2 + 1) * 2, nx * (ny + 1) * (nz // 2 + 1) * 2  # float views
    state = 3 * n + nv                    # u, v, w, p
    particles = _grains(scene)
    n_p = len(particles)
    converged = bool(particles) and scene["ibm"]["forcing"] == "cg"

    parts = {}
    parts["fields"] = F8 * 2 * state      # the state and its provisional copy (u~, u*, phi)
    solver = 2 * (2 * n + nv)             # convective terms of this and the previous sub-step
    solver += n + spec + nv + spec_v      # FFT buffers (physical and spectral) for u, w, phi and v
    solver += spec + spec_v               # tridiagonal work arrays
    if converged:
        solver += 2 * n + nv              # zero fields of the converged forcing
    if scene["numerics"]["fft"] == "scipy":
        solver += n + spec                # scipy.fft returns new arrays
    parts["solver"] = F8 * solver

    h = scene["domain"]["lx"] / nx
    markers = sum(marker_count(p["diameter"] / 2 - scene["ibm"]["marker_retraction"] * h, h)
                  for p in particles)
    box = [(math.floor(p["diameter"] / h) + 5) ** 3 for p in particles]  # particle_box, one to spare
    parts["markers"] = MARKER_BYTES * markers + F8 * (max(box, default=0) + 64 * n_p)

    n_snap = len(scene["output"]["snapshots"])
    parts["snapshots"] = F8 * n_snap * (state + 3 * n_p)
    parts["output"] = F8 * (state + OUTPUT_EXTRA_FIELDS * n)

    steps = estimate_steps(scene)
    records = 1 + (steps or 0) // scene["output"]["history_every"] if particles else 0
    listed = scene["output"].get("history_particles", "all")
    n_forces = n_p if listed == "all" else len(listed)   # the particles whose forces are kept
    per_record = (len(STATE_NAMES) * (F8 * 3 * n_p + ARRAY_OVERHEAD)
                  + len(FORCE_NAMES) * (F8 * 3 * n_forces + ARRAY_OVERHEAD)
                  + F8 * n_p + ARRAY_OVERHEAD)   # and the wall-contact code
    parts["history"] = 2 * records * per_record   # the lists, and their stacked copy when written

    ledger = 0
    if scene["budgets"]["enabled"]:
        window = min(scene["budgets"]["window_steps"], steps or 1)
        record = F8 * ((len(PROFILE_TERMS) + 3) * (ny + 1) + 20 * n_p + 8) + 30 * ARRAY_OVERHEAD
        ledger = (window + 1) * record + F8 * sum(box)   # records, totals, the particles' edge fractions
    parts["ledger"] = ledger
    parts["baseline"] = BASELINE + (BASELINE_PARTICLES if particles else 0)
    return {"cells": n, "grid": [nx, ny, nz], "markers": markers, "steps": steps,
            "dt": initial_dt(scene), "bytes": parts, "total": sum(parts.values())}


def available() -> tuple[int | None, str]:
    """(bytes, where from): the memory this process may still take, the smaller of the kernel's
    MemAvailable and what its cgroup's memory limit leaves; (None, reason) when unknown."""
    avail, source = None, "unknown"
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    avail, source = int(line.split()[1]) * 1024, "MemAvailable"
    except (OSError, ValueError, IndexError):
        pass
    limit = _cgroup_room()
    if limit is not None and (avail is None or limit < avail):
        avail, source = limit, "the cgroup's memory limit"
    return avail, source


def _cgroup_room() -> int | None:
    """memory limit minus usage of this process's cgroup (v2, or v1's memory controller)."""
    try:
        with open("/proc/self/cgroup") as fh:
            lines = fh.read().splitlines()
    except OSError:
        return None
    candidates = []
    for line in lines:
        _, ctrl, path = line.split(":", 2)
        if ctrl == "":
            candidates.append((f"/sys/fs/cgroup{path}", "memory.max", "memory.current"))
        elif "memory" in ctrl.split(","):
            for root in (f"/sys/fs/cgroup/memory{path}", "/sys/fs/cgroup/memory"):
                candidates.append((root, "memory.limit_in_bytes", "memory.usage_in_bytes"))
    for root, lim, use in candidates:
        try:
            with open(os.path.join(root, lim)) as fh:
                text = fh.read().strip()
            if text == "max" or int(text) >= 2 ** 60:
                continue
            with open(os.path.join(root, use)) as fh:
                return max(0, int(text) - int(fh.read().strip()))
        except (OSError, ValueError):
            continue
    return None


def _size(b: float) -> str:
    if b >= 2 ** 30:
        return f"{b / 2 ** 30:.2f} GiB"
    return f"{b / MIB:.0f} MiB" if b >= 10 * MIB else f"{b / MIB:.2g} MiB"


def describe(est: dict) -> list[str]:
    """The estimate as lines for ``--dry-run``."""
    nx, ny, nz = est["grid"]
    steps = "unknown (no time step: nothing moves)" if est["steps"] is None else \
        f"about {est['steps']} (at the initial time step {est['dt']:.4g})"
    b = est["bytes"]
    order = ("fields", "solver", "markers", "snapshots", "output", "history", "ledger", "baseline")
    names = {"fields": "fields (state, provisional)", "solver": "solver work arrays",
             "markers": "markers", "snapshots": "snapshots", "output": "output buffers (run.h5)",
             "history": "particle histories", "ledger": "budget ledger",
             "baseline": "interpreter, libraries, kernels"}
    lines = [f"cells: {nx} x {ny} x {nz} = {est['cells']}", f"markers: {est['markers']}",
             f"steps: {steps}", f"memory: {_size(est['total'])} (peak resident, estimated)"]
    lines += [f"  {names[k]}: {_size(b[k])}" for k in order if b[k]]
    return lines


class SceneTooLarge(ValueError):
    """A scene that would not fit in the memory the machine has (exit 2 unless --force)."""


def check_fits(est: dict, where: str) -> None:
    """Raise ``SceneTooLarge`` (one line with the estimate) when the run would not fit."""
    avail, source = available()
    if avail is not None and est["total"] > avail:
        b = est["bytes"]
        big = max((k for k in b if k != "baseline"), key=b.get)
        steps = "" if est["steps"] is None else f", about {est['steps']:.3g} steps"
        raise SceneTooLarge(f"{where}: needs about {_size(est['total'])} of memory "
                           f"({est['cells']} cells{steps}; largest part: {big} {_size(b[big])}), but "
                           f"{_size(avail)} are available ({source}); use a coarser grid, or "
                           f"--force to try anyway")
