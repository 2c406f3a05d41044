"""A bed of mobile spheres as a scene section (docs/methods.md §12): the grains are placed at
random in a loose column above the bottom wall and settle under their buoyant weight with the
collision model, so that the bed is a function of the scene (its seed included).

    bed = build_bed(scene)           # arrays: position, diameter, density, motion; diagnostics
    specs = bed_particles(scene)     # particle dicts for ``Particles``, explicit ones first

Placement: random sequential addition (cell lists, largest grains first) into the column
``0 < y < loose_height`` at ``bed.settle.loose_fraction``. Settling: sub-steps dt/15 of ``collisions.integrate`` with
the scene's contact model (no lubrication: its viscous time near contact is shorter than the
settling's sub-steps), the buoyant weight
(rho_p - rho_f) V_p g and, in still fluid, the Stokes drag -3 pi mu_f D_p u_p and the rotational
drag -pi mu_f D_p^3 omega_p of each grain alone (a model of the still fluid, not resolved: it only
damps the settling). The step is dt = min(0.02 D_min / v, 2 tau_p, 15 T_rest / 30) with v the Stokes
settling speed (still fluid) or the free-fall speed over the column (dry), tau_p = m_p / (3 pi mu_f
D_p) and T_rest the period of a resting contact at the stiffness floor (30 sub-steps dt/15 each).
The bed is settled when every grain is slower than ``rest_speed`` sqrt(g' D) (checked every 10
steps after the time to cross the column at v); a bed that does not settle within ``max_time``
free-fall times sqrt(D / g') is refused (``BedError``).
"""
from __future__ import annotations

import json
import math
from dataclasses import replace

import numba as nb
import numpy as np

from ..dynamics.collisions.integrator import _integrate_listed
from .load import SceneError
from .resolve import loose_height

FIXED_GAP = 0.1  # fixed_bottom_layer: grains closer than 0.1 R_p to the bottom wall
_CACHE: dict[str, dict] = {}


class BedError(SceneError):
    """The bed of a scene cannot be built as asked (one line naming the key)."""


# ----------------------------------------------------------------------------- placement
@nb.njit(cache=True)
def _place(radius, lo, hi, lx, lz, cand, x, placed, cell, head, nxt, ncx, ncy, ncz):
    """Random sequential addition: grain ``placed`` onwards takes the next candidate (uniform in
    [0,1)^3, mapped to the column lo <= y <= hi - 2 R) that overlaps no grain placed before; returns
    (grains placed, candidates used). Cell lists of side >= the largest diameter."""
    n = radius.shape[0]
    used = 0
    while placed < n and used < cand.shape[0]:
        r = radius[placed]
        px = cand[used, 0] * lx
        py = lo + r + cand[used, 1] * (hi - lo - 2.0 * r)
        pz = cand[used, 2] * lz
        used += 1
        ix = min(int(px / lx * ncx), ncx - 1)
        iy = min(max(int((py - lo) / (hi - lo) * ncy), 0), ncy - 1)
        iz = min(int(pz / lz * ncz), ncz - 1)
        ok = True
        for a in range(-1, 2):
            if not ok:
                break
            jx = (ix + a) % ncx
            for b in range(-1, 2):
                jy = iy + b
                if jy < 0 or jy >= ncy or not ok:
                    continue
                for c in range(-1, 2):
                    jz = (iz + c) % ncz
                    q = head[(jx * ncy + jy) * ncz + jz]
                    while q >= 0:
                        dx = px - x[q, 0]
                        dx -= lx * round(dx / lx)
                        dz = pz - x[q, 2]
                        dz -= lz * round(dz / lz)
                        dy = py - x[q, 1]
                        lim = r + radius[q]
                        if dx * dx + dy * dy + dz * dz < lim * lim:
                            ok = False
                            break
                        q = nxt[q]
                    if not ok:
                        break
        if ok:
            x[placed, 0], x[placed, 1], x[placed, 2] = px, py, pz
            k = (ix * ncy + iy) * ncz + iz
            cell[placed] = k
            nxt[placed] = head[k]
            head[k] = placed
            placed += 1
    return placed, used


def loose_column(radius, lo, hi, lx, lz, rng, where="bed.count") -> np.ndarray:
    """Positions (n, 3) of non-overlapping spheres of the given radii (placed in the given order)
    at random in lo < y < hi, periodic in x and z."""
    n = radius.size
    side = 2.0 * float(radius.max())
    ncx, ncy, ncz = max(1, int(lx // side)), max(1, int((hi - lo) // side)), max(1, int(lz // side))
    x = np.zeros((n, 3))
    head = -np.ones(ncx * ncy * ncz, dtype=np.int64)
    nxt = -np.ones(n, dtype=np.int64)
    cell = np.zeros(n, dtype=np.int64)
    placed = 0
    budget = 2000 * n + 10000  # candidates before giving up
    while placed < n and budget > 0:
        batch = min(budget, max(4 * (n - placed), 1024))
        cand = rng.random((batch, 3))
        placed, used = _place(radius, lo, hi, lx, lz, cand, x, placed, cell, head, nxt, ncx, ncy, ncz)
        budget -= used
    if placed < n:
        raise BedError(f"{where}: only {placed} of {n} grains fit at random into the loose column "
                       f"(allowed: fewer grains, or a smaller bed.settle.loose_fraction)")
    return x


# ----------------------------------------------------------------------------- settling
def _key(scene: dict) -> str:
    keep = ("bed", "domain", "grid", "fluid", "gravity", "collisions", "walls")
    return json.dumps({k: scene[k] for k in keep}, sort_keys=True)


def build_bed(scene: dict) -> dict:
    """The settled bed of a resolved scene (memoised per process: a function of the scene).

    Returns ``position`` (n, 3), ``diameter``, ``density``, ``motion`` ('free' / 'fixed' per
    grain) and the settling record: ``settle_time`` (solver units), ``settle_steps``,
    ``max_speed`` (sqrt(g' D) units, g' = (1 - rho_f/rho_p)|g|), ``max_overlap`` (of the smaller
    radius), ``bed_height`` (the top of the highest grain) and ``solid_fraction``
    (``solid_fraction``: the slab 2 R_max < y < 0.8 of the top)."""
    key = _key(scene)
    if key not in _CACHE:
        _CACHE[key] = _build(scene)
    return {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in _CACHE[key].items()}


def _build(scene: dict) -> dict:
    from ..dynamics.collisions.model import CollisionModel, _params, _wall_velocities

    bed, dom, fl = scene["bed"], scene["domain"], scene["fluid"]
    lx, ly, lz = dom["lx"], dom["ly"], dom["lz"]
    h = lx / scene["grid"]["nx"]
    rng = np.random.default_rng(bed["seed"])
    n, s = bed["count"], bed["diameter_spread"]
    dia = bed["diameter"] * (1.0 + s * rng.uniform(-1.0, 1.0, n)) if s > 0 else np.full(n, bed["diameter"])
    dia = np.sort(dia)[::-1].copy()  # largest first: the random addition packs them better
    radius = dia / 2
    x = loose_column(radius, 0.0, min(loose_height(bed, lx, lz), ly), lx, lz, rng)

    rho_f, mu = fl["density"], fl["viscosity"]
    rho_p = np.full(n, bed["density"])
    vol = math.pi / 6 * dia ** 3
    mass = rho_p * vol
    inertia = 0.4 * mass * radius ** 2
    g = np.asarray(scene["gravity"], dtype=float)
    g_red = abs(1.0 - rho_f / bed["density"]) * float(np.linalg.norm(g))  # g'
    d_mean = bed["diameter"]
    v_g = math.sqrt(g_red * d_mean)
    t_g = math.sqrt(d_mean / g_red)
    still = bed["settle"]["medium"] == "still_fluid" and mu > 0
    height = float(x[:, 1].max() + radius.max())
    if still:
        v = (bed["density"] - rho_f) * float(np.linalg.norm(g)) * d_mean ** 2 / (18 * mu)
        v = min(abs(v), math.sqrt(2 * g_red * height))
        tau = float((mass / (3 * math.pi * mu * dia)).min())
    else:
        v, tau = math.sqrt(2 * g_red * height), math.inf
    # the resting contact's period under a grain's weight at the stiffness floor k_grav (overlap
    # rest_overlap R at rest, linearised Hertz stiffness 1.5 m |g| / overlap): 30 sub-steps per period
    params = replace(_params(scene, h), lubrication=False)
    n_sub = sum(params.substeps)
    g_abs = float(np.linalg.norm(g))
    t_rest = 2 * math.pi * math.sqrt(params.rest_overlap * float(radius.min()) / (1.5 * g_abs))
    dt = min(0.02 * float(dia.min()) / v, 2.0 * tau, n_sub * t_rest / 30)
    # (no lubrication while settling: with explicit sub-steps its viscous time m_eff zeta /
    # (6 pi mu R_eff^2) near zeta_min is shorter than a sub-step; the drag damps instead)
    model = CollisionModel(params, radius, mass, inertia, np.ones(n, dtype=np.bool_), lx, ly, lz,
                           wall_velocity=_wall_velocities(scene))
    weight = ((rho_p - rho_f) * vol)[:, None] * g[None, :]
    u = np.zeros((n, 3))
    omega = np.zeros((n, 3))
    t, steps = 0.0, 0
    t_max = bed["settle"]["max_time"] * t_g
    t_min = height / v
    rest = bed["settle"]["rest_speed"] * v_g
    speed = math.inf
    c_lin = 3 * math.pi * mu * dia if still else np.zeros(n)
    c_rot = math.pi * mu * dia ** 3 if still else np.zeros(n)
    inv_m, inv_i = 1.0 / mass, 1.0 / inertia
    args = model._kernel_args()
    rec_f, rec_i = model.rec_f, model.rec_i
    while True:
        x, u, omega, rec_f, rec_i, t, done, speed = _settle(
            200, 10, t, dt, n_sub, t_min, rest, x, u, omega, weight, c_lin, c_rot, inv_m, inv_i,
            rec_f, rec_i, *args[:11], args[13], args[14])
        steps += done
        if speed < rest:
            break
        if t >= t_max:
            raise BedError(f"bed.settle.max_time: the grains still move at {speed / v_g:.3g} "
                           f"sqrt(g' D) after {t / t_g:.4g} free-fall times (allowed: raise "
                           f"bed.settle.max_time, or bed.settle.rest_speed)")
    model.rec_f, model.rec_i = rec_f, rec_i
    motion = np.array(["free"] * n, dtype=object)
    if bed["fixed_bottom_layer"]:
        motion[x[:, 1] - radius < FIXED_GAP * radius] = "fixed"
    return {"position": x, "diameter": dia, "density": rho_p, "motion": motion,
            "settle_time": t, "settle_steps": steps, "settle_dt": dt, "max_speed": speed / v_g,
            "max_overlap": _max_overlap(model, x), "bed_height": float((x[:, 1] + radius).max()),
            "solid_fraction": solid_fraction(x, radius, lx, lz)}


@nb.njit(cache=True)
def _settle(steps, check, t, dt, n_sub, t_min, rest, x, u, omega, weight, c_lin, c_rot, inv_m, inv_i,
            rec_f, rec_i, radius, mass, free, u_crit, k_grav, rho, lx, ly, lz, wall_vel, prm, reach,
            pair_search):
    """Up to ``steps`` settling steps of n_sub sub-steps dt/n_sub each: the buoyant weight and the
    linear drags -c_lin u, -c_rot omega (updated every sub-step: frozen over dt they lag a
    contact's oscillation by more than a quarter period and feed it) with the contact model;
    every ``check`` steps after t_min, stop when the fastest grain is slower than ``rest``.
    Returns the state, the records, the time, the steps done and the fastest speed (inf if not
    checked)."""
    n = x.shape[0]
    delta = dt / n_sub
    f_ext = np.empty((n, 3))
    t_ext = np.empty((n, 3))
    speed = np.inf
    # one pair list for all the sub-steps, searched again only when a grain has moved half its
    # skin (the forces are those of a search per sub-step: collisions.integrator)
    pairs = np.zeros((0, 2), dtype=np.int64)
    x_ref = x
    fresh = True
    for s in range(steps):
        for _ in range(n_sub):
            for a in range(n):
                for d in range(3):
                    f_ext[a, d] = weight[a, d] - c_lin[a] * u[a, d]
                    t_ext[a, d] = -c_rot[a] * omega[a, d]
            res = _integrate_listed(t, dt, delta, 1, x, u, omega, f_ext, t_ext, inv_m, inv_i, free,
                                    radius, mass, free, u_crit, k_grav, rho, lx, ly, lz, wall_vel,
                                    prm, rec_f, rec_i, reach, pair_search, pairs, x_ref, fresh)
            x, u, omega, rec_f, rec_i = res[0], res[1], res[2], res[10], res[11]
            pairs, x_ref, fresh = res[13], res[14], False
            t += delta
        if (s + 1) % check == 0 and t >= t_min:
            speed = 0.0
            for a in range(n):
                speed = max(speed, math.sqrt(u[a, 0] ** 2 + u[a, 1] ** 2 + u[a, 2] ** 2))
            if speed < rest:
                return x, u, omega, rec_f, rec_i, t, s + 1, speed
    return x, u, omega, rec_f, rec_i, t, steps, speed


def _max_overlap(model, x) -> float:
    """Largest overlap of a pair or with a wall, in units of the smaller radius (0: none)."""
    r = model.radius
    worst = float(np.max(np.maximum(r - x[:, 1], 0.0) / r))
    worst = max(worst, float(np.max(np.maximum(x[:, 1] + r - model.ly, 0.0) / r)))
    pairs = model.pair_search(x)
    if pairs.shape[0]:
        p, q = pairs[:, 0], pairs[:, 1]
        d = x[q] - x[p]
        d[:, 0] -= model.lx * np.round(d[:, 0] / model.lx)
        d[:, 2] -= model.lz * np.round(d[:, 2] / model.lz)
        gap = np.sqrt((d * d).sum(axis=1)) - r[p] - r[q]
        worst = max(worst, float(np.max(np.maximum(-gap, 0.0) / np.minimum(r[p], r[q]))))
    return worst


def solid_fraction(x, radius, lx, lz) -> float:
    """Solid volume fraction of the slab 2 R_max < y < 0.8 y_top (away from the wall's layering
    and from the loose top): the exact slab volume of every sphere over the slab's volume."""
    y_top = float((x[:, 1] + radius).max())
    lo, hi = 2.0 * float(radius.max()), 0.8 * y_top
    if hi <= lo:
        return float("nan")
    a = np.clip(lo - x[:, 1], -radius, radius)
    b = np.clip(hi - x[:, 1], -radius, radius)
    # volume of a sphere between heights a < b relative to its centre: pi (R^2 z - z^3/3)
    vol = math.pi * ((radius ** 2 * b - b ** 3 / 3) - (radius ** 2 * a - a ** 3 / 3))
    return float(vol.sum() / (lx * lz * (hi - lo)))


def bed_particles(scene: dict) -> list:
    """The scene's particle dicts: the explicit ones, then the bed's grains (at rest)."""
    specs = list(scene["particles"])
    if not scene.get("bed"):
        return specs
    bed = build_bed(scene)
    for pos, d, rho, motion in zip(bed["position"], bed["diameter"], bed["density"], bed["motion"]):
        specs.append({"diameter": float(d), "density": float(rho), "position": pos.tolist(),
                      "velocity": [0.0, 0.0, 0.0], "angular_velocity": [0.0, 0.0, 0.0],
                      "motion": str(motion)})
    return specs


def bed_record(scene: dict) -> dict | None:
    """The settling record of the scene's bed (summary.json ``bed``), or None without a bed."""
    if not scene.get("bed"):
        return None
    bed = build_bed(scene)
    out = {k: float(v) for k, v in bed.items() if not isinstance(v, np.ndarray)}
    out["settle_steps"] = int(bed["settle_steps"])
    out["grains"] = int(bed["position"].shape[0])
    out["fixed"] = int(np.sum(bed["motion"] == "fixed"))
    return out
