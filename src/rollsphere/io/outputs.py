"""The outputs of a finished run (README "Output files"): run.h5, the XDMF
sidecar and summary.json, assembled from a simulation's state (``dynamics.simulation``)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..dynamics.collisions import wall_lubrication_model
from .atomic import atomic_outputs, write_json
from .provenance import provenance
from .runfile import write_run
from .xdmf import run_xdmf_entries, write_xdmf


def particle_history(sim):
    if sim.particles is None:
        return None
    out = {name: np.array(v) for name, v in sim.history.items()}
    p = sim.particles
    out["attrs"] = {"diameter": p.diameter, "density": p.density, "motion": p.motion,
                    "force_particles": sim.history_particles()}  # the forces' particle columns
    return out


def ledger_output(sim):
    """The budget ledger for run.h5: whole-run totals and the last window's per-step records
    stacked along a first axis; None without budgets."""
    if sim.ledger is None:
        return None
    L = sim.ledger
    out = {f"total_{k}": v for k, v in L.totals.items()}
    for k in L.records[0]:
        out[f"step_{k}"] = np.stack([r[k] for r in L.records])
    # the last step ends, newest first (level 0 is t_end, whose u is /fields/u): for the balances
    # at one time level
    levels = list(L.levels)[::-1]
    for key in levels[0]:
        if key != "u":
            out[f"level_{key}"] = np.stack([lev[key] for lev in levels])
    out["level_time"] = out["level_time"][:, 0]
    for n, lev in enumerate(levels[1:], start=1):
        out[f"level_u_{n}"] = lev["u"]
    out["_fields3d"] = [f"level_u_{n}" for n in range(1, len(levels))]
    return {"ledger": out}


def first_contact(sim, n):
    """Time, frozen approach speed u_in and St of particle n's first contact, or None."""
    fc = None if sim.collisions is None else sim.collisions.first_contact[n]
    if fc is None or not np.isfinite(fc[0]):
        return None
    return {"time": float(fc[0]), "u_in": float(fc[1]),
            "st": float(fc[2]) if np.isfinite(fc[2]) else None}


def particle_summary(sim) -> list:
    if sim.particles is None:
        return []
    p, f = sim.particles, sim.step_forces
    rolling = sim.rolling_state()
    out = [{"position": p.x[n].tolist(), "velocity": p.u[n].tolist(),
             "angular_velocity": p.omega[n].tolist(),
             "force_hydro": f["force_hydro"][n].tolist(), "torque_hydro": f["torque_hydro"][n].tolist(),
             "force_ibm": f["force_ibm"][n].tolist(), "force_inner": f["force_inner"][n].tolist(),
             "force_collision": f["force_collision"][n].tolist(),
             "torque_collision": f["torque_collision"][n].tolist(),
             "force_collision_lubrication": f["force_collision_lubrication"][n].tolist(),
             # the fluid's force with the modelled films (normal and tangential lubrication):
             # the grid resolves a share of it that grows with resolution, the sum converges
             "force_hydro_with_film": (f["force_hydro"][n]
                                       + f["force_collision_lubrication"][n]).tolist(),
             # ... and the collision force without them: the contact (Hertz, stick/slip) alone
             "force_collision_contact": (f["force_collision"][n]
                                         - f["force_collision_lubrication"][n]).tolist(),
             "first_contact": first_contact(sim, n), "rolling": rolling[n]} for n in range(p.n)]
    if not p.free.all():  # fixed and prescribed particles: what F_lt would add (validation)
        fl, tl = wall_lubrication_model(sim.scene, p, sim.grid.dx)
        for n in np.flatnonzero(~p.free):
            out[n].update({
                "force_lubrication_model": fl[n].tolist(), "torque_lubrication_model": tl[n].tolist(),
                "force_hydro_lubricated": (f["force_hydro"][n] + fl[n]).tolist(),
                "torque_hydro_lubricated": (f["torque_hydro"][n] + tl[n]).tolist()})
    return out


def wall_shear_stress_with_film(sim, tb: float, tt: float) -> tuple[float, float]:
    """tau_w at the bottom and the top wall with the modelled films' share: the film of a particle
    on a wall pulls the wall with -F_l (mu du/dy convention: tau_bottom - F_l,x / A at the bottom,
    tau_top + F_l,x / A at the top). The films of particle pairs cancel in the sum over particles;
    each particle's films are given to the wall of its half of the channel (exact unless a pair's
    film straddles the mid-plane)."""
    if sim.particles is None:
        return tb, tt
    p, g = sim.particles, sim.grid
    f_l = sim.step_forces["force_collision_lubrication"][:, 0]
    lower = p.x[:, 1] < 0.5 * g.ly
    area = g.lx * g.lz
    return tb - float(f_l[lower].sum()) / area, tt + float(f_l[~lower].sum()) / area


def summary(sim, wall_time: float) -> dict:
    tb, tt = sim.fluid.wall_shear_stress()
    tb_film, tt_film = wall_shear_stress_with_film(sim, tb, tt)
    div, vmax, _, _ = sim.fluid.statistics()
    it = sim.cg_iterations
    return {
        "name": sim.scene["name"], "time": sim.time, "steps": sim.step_count,
        "wall_time_s": wall_time, "cells": list(sim.grid.shape), "threads": sim.threads,
        "bulk_velocity": sim.fluid.bulk_velocity(),
        "wall_shear_stress_bottom": tb, "wall_shear_stress_top": tt,
        "wall_shear_stress_bottom_with_film": tb_film, "wall_shear_stress_top_with_film": tt_film,
        "max_divergence": sim.max_divergence, "final_divergence": div, "max_velocity": vmax,
        "reference": sim.scene["reference"], "particles": particle_summary(sim),
        **({"cg_iterations_max": it[0], "cg_iterations_mean": it[1] / max(1, it[2]),
            "cg_substeps_at_iteration_limit": it[3]}
           if sim.forcing.converged else {}),
    }


def write_outputs(sim, out_dir: Path, wall_time: float, argv=None) -> dict:
    """run.h5, run.xmf and summary.json of ``sim`` in ``out_dir``; returns the summary."""
    since = sim.clock.mark()
    out_dir = Path(out_dir)
    prov = provenance(sim.scene, sim.threads, wall_time, argv)
    final = {"time": sim.time, "fields": sim.fields(), "particle_position": sim.particle_positions()}
    h5 = out_dir / "run.h5"
    summ = summary(sim, wall_time)
    if sim.ledger is not None:
        summ["momentum_balance"] = sim.ledger.global_balance()
    if sim.bed_record is not None:
        summ["bed"] = sim.bed_record  # how the bed settled (scene.bed)
    # all three or none (a full disk leaves the earlier files as they were); run.h5, the mark of
    # a finished run, last
    with atomic_outputs([out_dir / "run.xmf", out_dir / "summary.json", h5]) as (xmf, js, run):
        write_run(run, sim.grid, final, sim.snapshots, particle_history(sim), prov,
                  ledger_output(sim))
        write_xdmf(xmf, h5.name, sim.grid, run_xdmf_entries(final, sim.snapshots))
        # the output phase up to here (all but this small file)
        sim.clock.add("output", since)
        summ["timing"] = sim.clock.as_dict()
        write_json(js, summ)
    return summ
