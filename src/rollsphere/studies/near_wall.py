"""Near-wall validation (issue 13): a sphere translating parallel to the bottom wall, or rotating
about an axis parallel to it, in fluid at rest, against the exact creeping-flow resistances of
Chaoui & Feuillebois (2003) [CF03] (``analysis.exact.sphere_wall_resistance``).

The sphere (D = 1, a = 0.5, mu = rho = 1) is held fixed and the walls move at -U (translation), or
it is prescribed to rotate at omega_z = -W (rotation; the sense of rolling in +x); U = W a / 1 =
0.01, so the Reynolds number U a / nu = 0.005 (creeping flow). The x-z period L and the channel
height are finite: ``driving.hold_bulk_velocity`` keeps the net flux of the periodic box at that
of an unbounded channel (zero in the walls' frame), and the box error left (the periodic images
and the top wall) is measured by a box-size sweep (docs/validation_near_wall.md).

Coefficients, with the signs of [CF03] (positive for a resisting force and torque):

* translation at U:  F_x = -6 pi mu a U f_t,  T_z = -8 pi mu a^2 U c_t (the torque turns it
  towards rolling);
* rotation at omega_z = -W:  T_z = 8 pi mu a^3 W c_r,  F_x = 6 pi mu a^2 W f_r (the force pushes
  it the way it would roll).

``resolved`` is the force of the fluid on the sphere (IBM and inner fluid), ``lubricated`` adds the
tangential lubrication F_lt that the collision model would apply at that gap
(``force_hydro_lubricated`` in summary.json, docs/methods.md §6).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..analysis.exact import sphere_wall_resistance
from ..io import read_run

SPEED = 0.01       # U (translation) and W a (rotation)
RADIUS = 0.5
MOTIONS = ("translation", "rotation")


def scene(motion: str, gap: float, cells_per_diameter: float, box=(4.0, 4.0, 4.0),
          wall_clearance: float = 1.5, marker_retraction: float = 0.3, t_end: float = 4.0,
          dt: float = 0.02) -> dict:
    """The raw scene (before ``scene.resolve``) of one near-wall case; gap = delta / a. Markers
    retracted by 0.3 h by default (as in the paper scene), wall clearance 1.5 h."""
    if motion not in MOTIONS:
        raise ValueError(f"motion = {motion!r} must be one of {', '.join(MOTIONS)}")
    if not gap > 0:
        raise ValueError(f"gap = {gap!r} must be > 0 (delta / a)")
    lx, ly, lz = (float(b) for b in box)
    y = (1.0 + gap) * RADIUS
    if motion == "translation":
        walls = {"bottom_velocity": [-SPEED, 0.0], "top_velocity": [-SPEED, 0.0]}
        part = {"velocity": [0.0, 0.0, 0.0], "angular_velocity": [0.0, 0.0, 0.0],
                "motion": "fixed"}
    else:
        walls = {"bottom_velocity": [0.0, 0.0], "top_velocity": [0.0, 0.0]}
        part = {"velocity": [0.0, 0.0, 0.0], "angular_velocity": [0.0, 0.0, -SPEED / RADIUS],
                "motion": "prescribed"}
    return {
        "name": f"near_wall_{motion}_{gap:g}",
        "domain": {"size_in_diameters": [lx, ly, lz]},
        "grid": {"cells_per_diameter": cells_per_diameter},
        "fluid": {"density": 1.0, "viscosity": 1.0},
        "walls": walls,
        "driving": {"hold_bulk_velocity": True},
        "initial": {"flow": "laminar"},
        "particles": [{"diameter": 2 * RADIUS, "density_ratio": 1.0,
                       "position_in_diameters": [lx / 2, y, lz / 2], **part}],
        "ibm": {"wall_clearance": wall_clearance, "marker_retraction": marker_retraction},
        "time": {"t_end": t_end, "dt": dt},
        "output": {"history_every": 10},
    }


def steady_value(t, f, spacing: float = 1.0) -> float:
    """The steady limit of a history f(t) that decays geometrically (the slowest viscous mode):
    Aitken's delta-squared extrapolation of the samples at t_end - 2 spacing, t_end - spacing and
    t_end; the last value when the differences do not shrink. On the translating sphere at 12 cells
    per diameter in a 4 x 8 x 4 D box (slowest time about 6.5 a^2/nu) it gives at t = 4 the value
    at t = 12 to 7e-4, at t = 6 to 1e-6 (docs/validation_near_wall.md)."""
    t, f = np.asarray(t, float), np.asarray(f, float)
    i = [int(np.argmin(np.abs(t - (t[-1] - k * spacing)))) for k in (2, 1, 0)]
    a, b, c = f[i[0]], f[i[1]], f[i[2]]
    d1, d2 = b - a, c - b
    if d1 == d2 or abs(d2) >= abs(d1) or d1 * d2 <= 0:
        return float(c)
    return float(c - d2 * d2 / (d2 - d1))


def steady_summary(summary: dict, history: dict) -> dict:
    """summary.json of a near-wall run with the first particle's resolved force and torque (and
    the lubricated ones) replaced by their steady limits from the history (``steady_value``)."""
    out = {**summary, "particles": [dict(p) for p in summary["particles"]]}
    p = out["particles"][0]
    t = history["time"]
    listed = list(history.get("attrs", {}).get("force_particles", range(len(summary["particles"]))))
    if 0 not in listed:
        raise ValueError("output.history_particles: the near-wall coefficients need particle 0's "
                         "forces (allowed: all, or a list with 0)")
    c = listed.index(0)  # particle 0's column of the force histories
    fh = [steady_value(t, history["force_hydro"][:, c, d]) for d in range(3)]
    th = [steady_value(t, history["torque_hydro"][:, c, d]) for d in range(3)]
    fl, tl = p.get("force_lubrication_model", [0.0] * 3), p.get("torque_lubrication_model", [0.0] * 3)
    p.update({"force_hydro": fh, "torque_hydro": th,
              "force_hydro_lubricated": [a + b for a, b in zip(fh, fl)],
              "torque_hydro_lubricated": [a + b for a, b in zip(th, tl)]})
    return out


def coefficients(summary: dict) -> dict:
    """The coefficients of one near-wall run (its summary.json, or ``steady_summary``) against
    [CF03]: for each of the two coefficients of the motion, resolved, lubricated, exact and their
    relative errors. The cross coefficient (c_t, f_r) is small; its error is also given relative
    to the diagonal one (``..._error_of_diagonal``), the size that matters in the resistance."""
    p = summary["particles"][0]
    a, s = RADIUS, SPEED
    gap = p["position"][1] / a - 1.0
    exact = sphere_wall_resistance(gap)
    rotating = abs(p["angular_velocity"][2]) > 0.0
    out = {"motion": "rotation" if rotating else "translation", "gap": gap}
    for kind, fkey, tkey in (("resolved", "force_hydro", "torque_hydro"),
                             ("lubricated", "force_hydro_lubricated", "torque_hydro_lubricated")):
        f, t = p[fkey][0], p[tkey][2]
        if rotating:  # omega_z = -W, W a = SPEED
            vals = {"f_r": f / (6 * math.pi * a * s), "c_r": t / (8 * math.pi * a * a * s)}
        else:
            vals = {"f_t": -f / (6 * math.pi * a * s), "c_t": -t / (8 * math.pi * a * a * s)}
        for name, v in vals.items():
            out[f"{name}_{kind}"] = v
            out[f"{name}_{kind}_error"] = v / exact[name] - 1.0
    diag, cross = ("c_r", "f_r") if rotating else ("f_t", "c_t")
    for name in (diag, cross):
        out[f"{name}_exact"] = exact[name]
    for kind in ("resolved", "lubricated"):
        out[f"{cross}_{kind}_error_of_diagonal"] = \
            (out[f"{cross}_{kind}"] - exact[cross]) / exact[diag]
    return out


def table(run_dirs) -> list[dict]:
    """One row per near-wall run folder: box, cells per diameter, clearance, steps and the
    coefficients of its steady limit."""
    rows = []
    for d in run_dirs:
        d = Path(d)
        summ = json.loads((d / "summary.json").read_text())
        run = read_run(d / "run.h5")
        sc = run["scene"]
        row = {"run": d.name, "cells_per_diameter": 2 * RADIUS / (sc["domain"]["lx"] / sc["grid"]["nx"]),
               "box": [sc["domain"][k] / (2 * RADIUS) for k in ("lx", "ly", "lz")],
               # runs older than the key had the default clearance
               "wall_clearance": sc["ibm"].get("wall_clearance", 1.5),
               "marker_retraction": sc["ibm"]["marker_retraction"], "t_end": summ["time"]}
        row.update(coefficients(steady_summary(summ, run["particles"])))
        rows.append(row)
    return rows
