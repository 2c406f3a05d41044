"""Resolution of a validated scene to solver units (docs/methods.md §11; README "Scene files").

``resolve(raw)`` returns a JSON-serialisable dict in solver units in which every default is filled
in (from the schema, the one place defaults are written) and every paper unit converted, so that
the solver never looks at the raw file, and the ``ibm.forcing: auto`` choice is made.
"""
from __future__ import annotations

import copy
import math

import numpy as np

from .load import (SceneError, apply_override, check_plain, fill_defaults, parse_override,
                   read_scene_file, schema, validate)

MIN_CELLS_PER_DIAMETER = 6.0
MAX_CELLS = schema()["properties"]["grid"]["properties"]["cells"]["items"]["maximum"]


def _one_of(section: dict, keys, where: str, required=True):
    given = [k for k in keys if k in section]
    if len(given) > 1:
        raise SceneError(f"{where}: give only one of {', '.join(keys)} (got {', '.join(given)})")
    if required and not given:
        raise SceneError(f"{where}: give one of {', '.join(keys)}")
    return given[0] if given else None


# ----------------------------------------------------------------------------- resolution
# ibm.forcing = auto: the converged forcing needs particles heavier than the fluid. With the
# shell held at the rigid-body velocity, the inner fluid follows the particle one sub-step late, and
# the explicit F_r then feeds back with a factor up to rho_f/rho_p (marginal at 1: a neutrally buoyant
# sphere oscillates; below 1 it grows). The unconverged loops damp that feedback.
CG_MIN_DENSITY_RATIO = 1.5


def _forcing(choice: str, particles: list, rho_f: float) -> str:
    if choice != "auto":
        return choice
    free = [p["density"] / rho_f for p in particles if p["motion"] == "free"]
    return "cg" if all(r >= CG_MIN_DENSITY_RATIO for r in free) else "loops"


def _first_absolute_diameter(parts_in, bed_in):
    """The diameter that sizes the domain and the grid: the first explicit particle's, else the
    bed's; None when neither is given as an absolute diameter."""
    if parts_in:
        return float(parts_in[0]["diameter"]) if "diameter" in parts_in[0] else None
    if bed_in and "diameter" in bed_in:
        return float(bed_in["diameter"])
    return None


def _bed(b, ly, rho):
    """The bed section in solver units (``scene.bed`` builds it), or None."""
    if not b:
        return None
    dkey = _one_of(b, ("diameter", "diameter_over_height"), "bed")
    dia = float(b["diameter"]) if dkey == "diameter" else float(b[dkey]) * ly
    rkey = _one_of(b, ("density", "density_ratio"), "bed")
    dens = float(b["density"]) if rkey == "density" else float(b[rkey]) * rho
    return {"count": int(b["count"]), "diameter": dia, "diameter_spread": float(b["diameter_spread"]),
            "density": dens, "fixed_bottom_layer": bool(b["fixed_bottom_layer"]),
            "seed": int(b["seed"]), "settle": dict(b["settle"])}


def _check_bed(bed, lengths, h):
    """The bed's grains resolved, between the walls, and their loose column inside the domain."""
    lx, ly, lz = lengths
    d_min = bed["diameter"] * (1.0 - bed["diameter_spread"])
    d_max = bed["diameter"] * (1.0 + bed["diameter_spread"])
    if d_min / h < MIN_CELLS_PER_DIAMETER - 1e-9:
        key = "bed.diameter_spread" if bed["diameter_spread"] > 0 else "bed.diameter"
        raise SceneError(f"{key}: the smallest grain has {d_min / h:.3g} cells per "
                         f"diameter (allowed: >= {MIN_CELLS_PER_DIAMETER:g})")
    if d_max >= min(lx, lz) / 2:
        raise SceneError(f"bed.diameter: {d_max:g} (largest grain) is not below half the period "
                         f"min(lx, lz)/2 = {min(lx, lz) / 2:g} (allowed: below it, so that the "
                         f"minimum image is one contact)")
    height = loose_height(bed, lx, lz)
    if height > ly:
        raise SceneError(f"bed.count: {bed['count']} grains at the loose fraction "
                         f"{bed['settle']['loose_fraction']:g} fill {height:.3g} of the height ly = "
                         f"{ly:g} (allowed: a loose column below ly; fewer grains, a wider domain, or "
                         f"a larger bed.settle.loose_fraction)")


def loose_height(bed, lx, lz) -> float:
    """Height of the random loose column the bed settles from: the grains' volume at the loose
    fraction, plus one largest diameter (``scene.bed``)."""
    s = bed["diameter_spread"]
    volume = bed["count"] * math.pi / 6 * bed["diameter"] ** 3 * (1.0 + s * s)
    return volume / (bed["settle"]["loose_fraction"] * lx * lz) + bed["diameter"] * (1.0 + s)


def _sphere_average_laminar(yc, r, ly, mu, f, wall_lo, wall_hi):
    """Volume averages over a sphere (centre height yc, radius r) of the laminar profile and of its
    y-derivative: <y> = yc, <y^2> = yc^2 + r^2/5."""
    mean = wall_lo + (wall_hi - wall_lo) * yc / ly + f / (2 * mu) * (yc * ly - yc ** 2 - r ** 2 / 5)
    slope = (wall_hi - wall_lo) / ly + f / (2 * mu) * (ly - 2 * yc)
    return mean, slope


def resolve(raw: dict) -> dict:
    """The resolved scene of a raw one (validated against the schema, defaults from the schema).

    Every number of the raw scene is finite and of a magnitude the solver computes with
    (``load.check_plain``, before the schema); so is every number of the resolved one, checked
    here after the conversion (a product or a quotient of such numbers may still leave that
    range: the message then names the resolved key)."""
    validate(raw)
    try:
        out = _resolve(raw)
    except (ZeroDivisionError, OverflowError) as exc:  # a backstop: the magnitude checks catch these
        raise SceneError(f"the scene's numbers are out of the range the solver computes with "
                         f"({exc}); check the magnitudes of sizes, viscosity, densities and speeds") from None
    check_plain({k: v for k, v in out.items() if k not in ("input", "validation")},
                context="in solver units")
    _check_initial_speeds(out)
    return out


def _laminar_extremes(ly, ny, mu, f, lo, hi):
    """Largest |u| of the initial laminar profile (the exact steady one) at the cell centres."""
    y = (np.arange(ny) + 0.5) * (ly / ny)
    u = lo + (hi - lo) * y / ly + f / (2 * mu) * y * (ly - y)
    return float(np.max(np.abs(u)))


def _check_initial_speeds(out):
    """A scene whose initial state is already beyond limits.max_velocity would stop at its first
    step as a "blow-up" blaming the time step: refused here as bad input, naming the key."""
    bound = out["limits"]["max_velocity"]
    ratio = f"{bound / out['reference']['u_ref']:g} u_ref"
    for side in ("bottom", "top"):
        speed = max(map(abs, out["walls"][f"{side}_velocity"]))
        if speed > bound:
            raise SceneError(f"walls.{side}_velocity: |u| = {speed:.3g} is above limits.max_velocity "
                             f"= {ratio} = {bound:.3g} (allowed: at most that; raise limits.max_velocity)")
    if out["initial"]["flow"] == "laminar":
        d, f, w = out["domain"], out["driving"]["body_force"], out["walls"]
        for comp, i in ((0, 0), (2, 1)):
            speed = _laminar_extremes(d["ly"], out["grid"]["ny"], out["fluid"]["viscosity"], f[comp],
                                      w["bottom_velocity"][i], w["top_velocity"][i])
            if speed > bound:
                raise SceneError(f"initial.flow: the laminar profile reaches |u| = {speed:.3g}, above "
                                 f"limits.max_velocity = {ratio} = {bound:.3g} (allowed: at most "
                                 f"that; raise limits.max_velocity, or initial.flow: rest)")
    for n, p in enumerate(out["particles"]):
        speed = max(map(abs, p["velocity"]))
        if speed > bound:
            raise SceneError(f"particles[{n}].velocity: |u| = {speed:.3g} is above "
                             f"limits.max_velocity = {ratio} = {bound:.3g} (allowed: at most that; "
                             f"raise limits.max_velocity)")
        # the fluid at the surface follows the sphere: its fastest point moves at up to this
        surface = speed + math.sqrt(sum(w * w for w in p["angular_velocity"])) * p["diameter"] / 2
        if surface > bound:
            raise SceneError(f"particles[{n}].angular_velocity: the surface speed |u| + |omega| R = "
                             f"{surface:.3g} is above limits.max_velocity = {ratio} = {bound:.3g} "
                             f"(allowed: at most that; raise limits.max_velocity)")


def _resolve(raw: dict) -> dict:
    s = fill_defaults(raw, schema())
    out = {"name": s["name"], "description": s["description"], "validation": s["validation"],
           "input": copy.deepcopy(raw)}

    # ---- fluid and driving (need ly, which may need the first particle's diameter)
    parts_in = s["particles"]
    dom = s["domain"]
    key = _one_of(dom, ("size", "size_in_diameters"), "domain")
    d0 = None
    if key == "size_in_diameters":
        d0 = _first_absolute_diameter(parts_in, s.get("bed"))
        if d0 is None:
            raise SceneError("domain.size_in_diameters: needs particles[0].diameter or bed.diameter "
                             "(absolute)")
        lx, ly, lz = (float(a) * d0 for a in dom[key])
    else:
        lx, ly, lz = (float(a) for a in dom[key])
    out["domain"] = {"lx": lx, "ly": ly, "lz": lz}

    rho = float(s["fluid"]["density"])
    drv = s["driving"]
    if "re_ref" in drv and "body_force" in drv:
        raise SceneError("driving: give only one of re_ref, body_force")
    mu = s["fluid"].get("viscosity")
    if "re_ref" in drv:
        re_ref = float(drv["re_ref"])
        if mu is None:
            mu = rho * 1.0 * ly / re_ref  # u_ref = 1
        u_ref = re_ref * mu / (rho * ly)
        body = [12.0 * mu * u_ref / ly ** 2, 0.0, 0.0]
    else:
        if mu is None:
            raise SceneError("fluid.viscosity: missing (allowed: > 0, or give driving.re_ref)")
        body = [float(a) for a in drv.get("body_force", [0.0, 0.0, 0.0])]
    mu = float(mu)
    out["fluid"] = {"density": rho, "viscosity": mu}
    out["driving"] = {"body_force": body, "hold_bulk_velocity": bool(drv["hold_bulk_velocity"])}
    wb = [float(a) for a in s["walls"]["bottom_velocity"]]
    wt = [float(a) for a in s["walls"]["top_velocity"]]
    out["walls"] = {"bottom_velocity": wb, "top_velocity": wt}

    # ---- reference scales (paper: u_ref bulk velocity of Poiseuille flow, sigma_ref its wall stress)
    if body[0] > 0:
        u_ref = body[0] * ly ** 2 / (12.0 * mu)
        ref = {"kind": "poiseuille", "u_ref": u_ref, "sigma_ref": body[0] * ly / 2.0}
    elif max(map(abs, wb + wt)) > 0:
        u_ref = max(map(abs, wb + wt))
        ref = {"kind": "couette", "u_ref": u_ref, "sigma_ref": mu * u_ref / ly}
    else:
        ref = {"kind": "none", "u_ref": 1.0, "sigma_ref": 1.0}
    ref["t_ref"] = ly / ref["u_ref"]
    ref["re_ref"] = rho * ref["u_ref"] * ly / mu
    out["reference"] = ref

    # ---- particles
    particles = []
    for n, p in enumerate(parts_in):
        where = f"particles[{n}]"
        dkey = _one_of(p, ("diameter", "diameter_over_height"), where)
        dia = float(p["diameter"]) if dkey == "diameter" else float(p[dkey]) * ly
        rkey = _one_of(p, ("density", "density_ratio"), where)
        dens = float(p["density"]) if rkey == "density" else float(p[rkey]) * rho
        pkey = _one_of(p, ("position", "position_in_diameters"), where)
        pos = [float(a) * (dia if pkey == "position_in_diameters" else 1.0) for a in p[pkey]]
        particles.append({"diameter": dia, "density": dens, "position": pos,
                          "velocity": p["velocity"], "angular_velocity": p["angular_velocity"],
                          "motion": p["motion"]})
    bed = _bed(s.get("bed"), ly, rho)
    d_first = particles[0]["diameter"] if particles else (bed["diameter"] if bed else None)

    # ---- grid
    g = s["grid"]
    gkey = _one_of(g, ("cells", "cells_per_diameter"), "grid")
    if gkey == "cells":
        cells = [int(c) for c in g["cells"]]
    else:
        if d_first is None:
            raise SceneError("grid.cells_per_diameter: needs at least one particle (or use grid.cells)")
        h = d_first / float(g["cells_per_diameter"])
        cells = []
        for length, name in ((lx, "lx"), (ly, "ly"), (lz, "lz")):
            c = length / h
            if not c <= MAX_CELLS:  # the bound of grid.cells (also catches an overflow to inf)
                raise SceneError(f"grid.cells_per_diameter: gives {c:.3g} cells along "
                                 f"domain.{name} (allowed: at most {MAX_CELLS})")
            if abs(c - round(c)) > 1e-6 * c:
                raise SceneError(f"grid.cells_per_diameter: domain.{name} = {length:g} is not a whole "
                                 f"number of cells of size D_p/{g['cells_per_diameter']:g}")
            cells.append(int(round(c)))
        if min(cells) < 4:
            raise SceneError("grid.cells_per_diameter: gives fewer than 4 cells in a direction")
    out["grid"] = {"nx": cells[0], "ny": cells[1], "nz": cells[2]}
    hx, hy, hz = lx / cells[0], ly / cells[1], lz / cells[2]

    # ---- particle checks (inside the domain, no overlap, resolution, cubic cells)
    if particles or bed:
        if max(hx, hy, hz) - min(hx, hy, hz) > 1e-9 * hx:
            raise SceneError(f"grid: particles need equal spacing in x, y, z (got {hx:g}, {hy:g}, {hz:g})")
    lengths = (lx, ly, lz)
    for n, p in enumerate(particles):
        r = p["diameter"] / 2
        where = f"particles[{n}]"
        if p["diameter"] / hx < MIN_CELLS_PER_DIAMETER - 1e-9:
            raise SceneError(f"{where}.diameter: {p['diameter'] / hx:.3g} cells per diameter "
                             f"(allowed: >= {MIN_CELLS_PER_DIAMETER:g})")
        if 2 * r >= ly:
            raise SceneError(f"{where}.diameter: {p['diameter']:g} does not fit between the walls "
                             f"(allowed: < ly = {ly:g})")
        x, y, z = p["position"]
        for c, length, name in ((x, lx, "x"), (z, lz, "z")):
            if not 0.0 <= c < length:
                raise SceneError(f"{where}.position: {name} = {c:g} is outside the domain "
                                 f"(allowed: 0 <= {name} < {length:g})")
        tol = 1e-9 * r
        if not r - tol <= y <= ly - r + tol:
            raise SceneError(f"{where}.position: y = {y:g} puts the sphere outside or into a wall "
                             f"(allowed: {r:g} <= y <= {ly - r:g})")
        for m in range(n):
            q = particles[m]
            d = np.array(p["position"]) - np.array(q["position"])
            for ax in (0, 2):
                d[ax] -= lengths[ax] * round(d[ax] / lengths[ax])
            if np.linalg.norm(d) < r + q["diameter"] / 2 - tol:
                raise SceneError(f"{where}.position: overlaps particles[{m}] (allowed: centre "
                                 f"distance >= {r + q['diameter'] / 2:g})")
        if p["motion"] == "prescribed" and (p["velocity"] == "fluid" or p["angular_velocity"] == "fluid"):
            raise SceneError(f"{where}.velocity: a prescribed particle needs explicit velocity and "
                             f"angular_velocity lists")

    if bed:
        if particles:
            raise SceneError("bed: give either particles or a bed (allowed: one of them; the bed's "
                             "random placement does not avoid explicit particles)")
        _check_bed(bed, (lx, ly, lz), hx)

    # ---- gravity
    grav = s["gravity"]
    gk = _one_of(grav, ("vector", "shields"), "gravity", required=False)
    if gk == "vector":
        gvec = [float(a) for a in grav["vector"]]
    elif gk == "shields":
        if d_first is None or ref["kind"] != "poiseuille":
            raise SceneError("gravity.shields: needs a particle and an x body force (or re_ref)")
        first_density = particles[0]["density"] if particles else bed["density"]
        ratio = grav.get("reference_density_ratio", first_density / rho)
        if ratio <= 1:
            raise SceneError(f"gravity.shields: reference density ratio {ratio:g} (allowed: > 1)")
        g_mag = ref["sigma_ref"] / ((ratio - 1.0) * rho * d_first * float(grav["shields"]))
        gvec = [0.0, -g_mag, 0.0]
    else:
        gvec = [0.0, 0.0, 0.0]
    out["gravity"] = gvec
    # the clear channel's Shields number of this gravity (what gravity.shields gives), if any
    if d_first is not None and ref["kind"] == "poiseuille" and gvec[1] != 0.0:
        first_density = particles[0]["density"] if particles else bed["density"]
        ratio = grav.get("reference_density_ratio", first_density / rho)
        if ratio > 1:
            ref["shields"] = ref["sigma_ref"] / ((ratio - 1.0) * rho * d_first * abs(gvec[1]))
    if bed and not gvec[1] < 0:
        raise SceneError("bed: the grains settle onto the bottom wall under gravity (allowed: "
                         "gravity.shields, or a gravity.vector with g_y < 0)")
    if bed and not bed["density"] > rho:
        raise SceneError(f"bed.density_ratio: {bed['density'] / rho:g} (allowed: > 1, grains that "
                         f"settle)")
    if grav["compensate"] and bed:
        raise SceneError("gravity.compensate: true with a bed (allowed: false; the bed's diameters "
                         "are drawn at the start of the run, and the wall carries its weight)")
    if grav["compensate"]:
        weight = sum((p["density"] - rho) * math.pi / 6 * p["diameter"] ** 3 for p in particles)
        body = [b - weight * gc / (lx * ly * lz) for b, gc in zip(body, gvec)]
        out["driving"]["body_force"] = body

    # ---- initial state (particle velocities from the initial flow)
    out["initial"] = {"flow": s["initial"]["flow"]}
    laminar = s["initial"]["flow"] == "laminar"
    for p in particles:
        r, yc = p["diameter"] / 2, p["position"][1]
        (um, dudy), (wm, dwdy) = (
            _sphere_average_laminar(yc, r, ly, mu, body[c], wb[i], wt[i]) if laminar else (0.0, 0.0)
            for c, i in ((0, 0), (2, 1)))
        if p["velocity"] == "fluid":
            p["velocity"] = [um, 0.0, wm]
        if p["angular_velocity"] == "fluid":
            # omega = curl(u)/2 averaged: omega_x = dw/dy / 2, omega_z = -du/dy / 2
            p["angular_velocity"] = [0.5 * dwdy, 0.0, -0.5 * dudy]
        p["velocity"] = [float(a) for a in p["velocity"]]
        p["angular_velocity"] = [float(a) for a in p["angular_velocity"]]
    out["particles"] = particles
    if bed:
        out["bed"] = bed

    # ---- time
    t = s["time"]
    if t["unit"] == "t_ref" and ref["kind"] == "none":
        raise SceneError("time.unit: t_ref needs a reference velocity (driving or moving walls)")
    tscale = ref["t_ref"] if t["unit"] == "t_ref" else 1.0
    tkey = _one_of(raw.get("time") or {}, ("cfl", "dt"), "time", required=False) or "cfl"
    out["time"] = {
        "t_end": float(t["t_end"]) * tscale,
        "cfl": float(t["cfl"]) if tkey == "cfl" else None,
        "dt": float(t["dt"]) * tscale if tkey == "dt" else None,
        "dt_max": float(t["dt_max"]) * tscale if "dt_max" in t else None,
        "startup": float(t["startup"]) * tscale,
        "unit": t["unit"], "t_scale": tscale,
    }
    snaps = sorted(float(a) * tscale for a in s["output"]["snapshots"])
    if snaps and snaps[-1] > out["time"]["t_end"] * (1 + 1e-12):
        raise SceneError(f"output.snapshots: {snaps[-1] / tscale:g} is after time.t_end "
                         f"(allowed: <= {t['t_end']:g})")
    out["output"] = dict(s["output"], snapshots=snaps)
    n_grains = len(particles) + (bed["count"] if bed else 0)
    listed = s["output"]["history_particles"]
    if listed != "all":
        if listed and max(listed) >= n_grains:
            allowed = f"0 to {n_grains - 1}, the scene's particles" if n_grains else "none: no particles"
            raise SceneError(f"output.history_particles: index {max(listed)} (allowed: {allowed})")
        out["output"]["history_particles"] = sorted(int(i) for i in listed)
    grains = particles + ([{"density": bed["density"], "motion": "free"}] if bed else [])
    out["ibm"] = dict(s["ibm"], forcing=_forcing(s["ibm"]["forcing"], grains, rho))
    col = s["collisions"]
    if col["mu_k"] > col["mu_s"]:
        raise SceneError(f"collisions.mu_k: {col['mu_k']!r} is above mu_s = {col['mu_s']!r} "
                         f"(allowed: 0 <= mu_k <= mu_s)")
    out["collisions"] = col
    out["budgets"] = dict(s["budgets"])
    if "average_from" in s["budgets"]:
        out["budgets"]["average_from"] = float(s["budgets"]["average_from"]) * tscale
        if not out["budgets"]["average_from"] < out["time"]["t_end"]:
            raise SceneError(f"budgets.average_from: {s['budgets']['average_from']:g} is not before "
                             f"time.t_end = {t['t_end']:g} (allowed: below it)")
    if out["driving"]["hold_bulk_velocity"] and out["budgets"]["enabled"]:
        raise SceneError("driving.hold_bulk_velocity: true needs budgets.enabled: false (the held "
                         "mean is an external force the budgets do not count)")
    out["limits"] = {"max_velocity": float(s["limits"]["max_velocity"]) * ref["u_ref"]}
    out["numerics"] = s["numerics"]
    return out


def load_scene(path, overrides=()) -> dict:
    """Read, override (``key.path=value`` strings), validate and resolve a scene file."""
    raw = read_scene_file(path)
    for item in overrides:
        apply_override(raw, *parse_override(item))
    try:
        return resolve(raw)
    except SceneError as exc:
        raise SceneError(f"scene {path}: {exc}") from None
