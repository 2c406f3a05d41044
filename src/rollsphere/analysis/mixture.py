"""The mixture balance closed inside the particle layer (issue 15; docs/methods.md §8b).

The paper's Eq. 16 books every particle's net force at its centre (the coarse-grained collision
force), so inside the layer it leaves a gap. Here each force on a particle acts where it is
applied, and the stress the solid carries across a plane from where the forces act to the rest of
the particle is kept, as Weinhart et al. (2012) and Goldhirsch (2010) do for contact forces along
the branch vectors. For the x-z plane means of the x momentum this is a sum over the cell rows:

    particle_stress(y) = sum over the particles and the rows above y of
        markers + inner + gravity (+ constraint)  -  solid          (+ top-wall contacts)

where ``markers`` is the IBM force on the particle at the markers of the row (-rho_f F_l dV_l,
Eq. 6 at the point of application), ``inner`` the inner-fluid term F_r of Eq. 2 in the row's part
of the particle (rho_f d/dt of the row's inner integral, or rho_f times the rigid acceleration of
the row's slice), ``gravity`` the buoyant weight of the slice, ``solid`` the slice's momentum
change rho_p V_row (du_p/dt + dw_p/dt x r + w x (w x r)) (Eqs. 2-3 on the slice), and
``constraint`` the force that holds a fixed or prescribed particle, at its centre. This is minus
the force that the part of the particles below y exerts on the part above (the solid's internal
stress, per plane area). Contacts between particles act on both partners at the same point, so in
the sum over the particles they cancel at every plane (their stress along the branch vectors is in
``particle_stress`` of each particle, not in the sum); contacts with the bottom wall act below
every plane, those with the top wall above every plane. The locally closed balance is

    external + gravity + constraint + top-wall contacts
        = fluid (gamma-weighted, Eq. 16) + particle_stress + unsteady_fluid + unsteady_particle

with unsteady_fluid the fluid outside the particles (Eq. 10's unsteady term minus ``inner``) and
unsteady_particle = ``solid``; ``particle_stress`` also holds the stress of the IBM's inner fluid
(Eq. 10's phi-weighted parts: that fluid belongs to the particle through F_r). With the IBM force
where the forcing applies it (``ibm_at='support'``) the gap is Eq. 10's residual (each row term
enters as a force and as a momentum change and cancels); with the IBM force on the sharp surface
(``ibm_at='surface'``) it is Eq. 10's residual plus the difference between the spread IBM force and
the marker forces at their surface patches: how far from its marker the forcing acts.

``local_mixture(width=None)`` is the plane cut (no kernel in y); with a width it puts each row's
terms at the row centre through the folded kernel of Eq. 15 integrated above y (width w R_p), so
that w -> 0 gives the plane cut. ``paper_gap_parts`` splits the gap of the paper's Eq. 16 into
what makes it; ``particle_load`` and ``wall_normal_mixture`` are the wall-normal balance.

While a particle's fluid forces are off (a wet contact with St > St_crit, [B17] Eq. 22) its
F_IBM and F_r are recorded (in Eq. 15's impulses and in the rows) but not applied: Eq. 15, the
row checks at the wall and the gap's parts then hold a force the particle did not feel.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from .. import io
from ..dynamics.ledger import ROW_SHIFT
from .budgets import _above, kernel_integral_above, levels_at_end, value_at_end

ROW_TERMS = ("ibm", "ibm_surface", "inner", "gravity", "solid")
IBM_AT = {"support": "ibm", "surface": "ibm_surface"}


def _rows_step(run, window=None, comp=0):
    """Averages over the last ``window`` steps of the row terms (n_p, ny), the walls' contact
    forces, the particle forces and the momentum change (n_p,); component ``comp`` (0: x, 1: y)."""
    L = run["ledger"]
    if "step_rows_ibm" not in L:
        raise io.RunFileError(run.get("path", "run.h5"), "no /ledger/step_rows_* datasets (the "
                              "locally closed mixture balance needs a run of this version): run again")
    sl = slice(-window, None) if window else slice(None)
    T = float(L["step_duration"][sl].sum())
    rows = {n: L[f"step_rows_{n}"][sl].sum(axis=0)[comp] / T for n in ROW_TERMS}
    walls = {n: L[f"step_{n}"][sl].sum(axis=0)[:, comp] / T for n in ("wall_bottom", "wall_top")}
    forces = {n: L[f"step_impulse_{n}"][sl].sum(axis=0)[:, comp] / T
              for n in ("ibm", "inner", "gravity", "collision")}
    forces["solid"] = (L["step_momentum_end"][sl][-1]
                       - L["step_momentum_start"][sl][0])[:, comp] / T
    return rows, walls, forces, L["step_position_end"][-1]


def _rows_instantaneous(run, comp=0):
    """The same at t_end: each step average extrapolated to t_end (``value_at_end``)."""
    times, _, lev = levels_at_end(run)
    if "rows_ibm" not in lev:
        raise io.RunFileError(run.get("path", "run.h5"), "no /ledger/level_rows_* datasets: run again")
    rows = {n: value_at_end(lev[f"rows_{n}"], times)[0][comp] for n in ROW_TERMS}
    walls = {n: value_at_end(lev[n], times)[0][:, comp] for n in ("wall_bottom", "wall_top")}
    forces = {n: value_at_end(lev[f"force_{n}"], times)[0][:, comp]
              for n in ("ibm", "inner", "gravity", "collision")}
    forces["solid"] = rows["solid"].sum(axis=1)
    return rows, walls, forces, np.asarray(run["particle_position"]).reshape(-1, 3)


def _placement(g, width, radius):
    """(n_p, ny) -> (ny + 1,) profile: the sum over the rows above each face (plane cut,
    ``width`` None) or the rows' values at their centres through the folded kernel integrated
    above y (width w R_p, ``budgets.kernel_integral_above``)."""
    centres = (np.arange(g.ny) + 0.5) * g.dy
    # one matrix (faces x rows) of the kernel integral per particle radius, made once
    kernels = {} if width is None else {
        rad: kernel_integral_above(g.y_face[:, None], centres[None, :], width * rad, g.ly)
        for rad in np.unique(radius)}

    def place(rows):
        if width is None:
            return _above(rows.sum(axis=0), 1.0)
        return sum(k @ rows[radius == rad].sum(axis=0) for rad, k in kernels.items())

    return place


def _constraint(run, rows, forces, pos, g, comp=0):
    """(n_p, ny): the force that holds a fixed or prescribed particle (the rest of its balance),
    at its centre's row (the rows of component ``comp``, ``ledger.ROW_SHIFT``); zero for the free
    ones."""
    free = np.asarray(run["particles"]["attrs"]["motion"]) == 0
    out = np.zeros_like(rows["ibm"])
    for n in np.flatnonzero(~free):
        j = min(max(int(math.floor(pos[n, 1] / g.dy + ROW_SHIFT[comp])), 0), g.ny - 1)
        out[n, j] = forces["solid"][n] - sum(forces[k][n] for k in
                                             ("ibm", "inner", "gravity", "collision"))
    return out


def local_mixture(run, eq10: pd.DataFrame, kind="step", width=None, window=None,
                  ibm_at="support") -> pd.DataFrame:
    """The locally closed mixture balance (module docstring) beside ``eq10`` (the same kind:
    ``eq10_step`` with the same window, or ``eq10_instantaneous``), x momentum, sigma_ref.
    ``width`` None: plane cut; else the kernel version of width ``width`` R_p. ``ibm_at``: the
    IBM force where the forcing applies it (``support``) or on the sharp surface (``surface``)."""
    if ibm_at not in IBM_AT:
        raise ValueError(f"ibm_at: {ibm_at!r} is not one of {', '.join(IBM_AT)}")
    g, sc = run["grid"], run["scene"]
    rows, walls, forces, pos = _rows_step(run, window) if kind == "step" else _rows_instantaneous(run)
    radius = np.asarray(run["particles"]["attrs"]["diameter"]) / 2
    scale = g.lx * g.lz * sc["reference"]["sigma_ref"]
    place = _placement(g, width, radius)
    t = {name: place(rows[name]) / scale for name in ROW_TERMS}
    t["constraint"] = place(_constraint(run, rows, forces, pos, g)) / scale
    top = float(walls["wall_top"].sum()) / scale * np.ones_like(g.y_face)
    df = pd.DataFrame({"y": eq10["y"], "y_over_ly": eq10["y_over_ly"]})
    df["external"] = eq10["external"]
    df["external_particles"] = t["gravity"] + t["constraint"] + top
    df["external_mixture"] = df["external"] + df["external_particles"]
    df["fluid"] = eq10["fluid"]
    df["particle_hydro"] = t[IBM_AT[ibm_at]]
    df["particle_inner"] = t["inner"]
    df["particle_gravity"] = t["gravity"] + t["constraint"]
    df["collision_top_wall"] = top
    df["particle_solid"] = t["solid"]
    # the solid's internal stress, and the stress the inner fluid of the IBM carries (the
    # phi-weighted fluid stress of Eq. 10: that fluid belongs to the particle through F_r, Eq. 2)
    df["particle_stress_solid"] = (df["particle_hydro"] + t["inner"] + t["gravity"]
                                   + t["constraint"] + top - t["solid"])
    df["particle_stress_inner_fluid"] = eq10["particle_viscous"] + eq10["particle_convective"]
    df["particle_stress"] = df["particle_stress_solid"] + df["particle_stress_inner_fluid"]
    df["unsteady_fluid"] = eq10["unsteady"] - t["inner"]
    df["unsteady_particle"] = t["solid"]
    df["total"] = df["fluid"] + df["particle_stress"] + df["unsteady_fluid"] + df["unsteady_particle"]
    df["unsteady"] = df["unsteady_fluid"] + df["unsteady_particle"]
    df["gap"] = df["external_mixture"] - df["total"]
    return df


def wall_normal_planes(g) -> np.ndarray:
    """The planes of the wall-normal balance, between the v cells of the ledger's y rows: the
    bottom wall, the cell centres (j + 1/2) h for j = 0 .. ny - 2, and the top wall."""
    return np.concatenate([[0.0], (np.arange(1, g.ny) - 0.5) * g.dy, [g.ly]])


def particle_load(run, kind="step", window=None, ibm_at="support") -> pd.DataFrame:
    """The wall-normal (y) balance of the particle phase at ``wall_normal_planes`` (sigma_ref): ``load`` =
    sum_n T_n,y / A, the force the parts of the particles below y exert on the parts above (the
    particle-phase normal stress, positive in compression), from each particle's slices (``solid``
    the slices' momentum change, ``hydro`` the IBM and inner-fluid forces above y, ``weight_above``
    minus the buoyant weight of the slices above y, ``collision_top_wall``, ``constraint`` what
    holds a fixed or prescribed particle, at its centre); contacts between
    particles cancel in the sum, the bottom wall's lie below every plane. For grains at rest in
    still fluid, load = weight_above (``residual``): the grains above each height rest on it."""
    if ibm_at not in IBM_AT:
        raise ValueError(f"ibm_at: {ibm_at!r} is not one of {', '.join(IBM_AT)}")
    g, sc = run["grid"], run["scene"]
    rows, walls, forces, pos = (_rows_step(run, window, 1) if kind == "step"
                                else _rows_instantaneous(run, 1))
    radius = np.asarray(run["particles"]["attrs"]["diameter"]) / 2
    scale = g.lx * g.lz * sc["reference"]["sigma_ref"]
    place = _placement(g, None, radius)
    y = wall_normal_planes(g)
    df = pd.DataFrame({"y": y, "y_over_ly": y / g.ly})
    df["weight_above"] = -place(rows["gravity"]) / scale
    df["hydro"] = (place(rows[IBM_AT[ibm_at]]) + place(rows["inner"])) / scale
    df["solid"] = place(rows["solid"]) / scale
    df["collision_top_wall"] = float(walls["wall_top"].sum()) / scale
    df["constraint"] = place(_constraint(run, rows, forces, pos, g, 1)) / scale
    df["load"] = (df["solid"] - df["hydro"] + df["weight_above"] - df["collision_top_wall"]
                  - df["constraint"])
    df["residual"] = df["load"] - df["weight_above"]
    return df


def wall_normal_mixture(run) -> pd.DataFrame:
    """The wall-normal (y) mixture balance at t_end at ``wall_normal_planes`` (sigma_ref): what
    the content below each plane exerts on the content above, the fluid's share Pi_gamma =
    <gamma (p + rho v v - 2 mu dv/dy)> at the cell centres (the solver's v v: the square of the
    mean of the two faces) and the particles' share ``particle_stress`` = their load
    (``particle_load``) plus the inner fluid's Pi_phi, against what holds it from outside and
    moves it: Pi_top (the top row's <p + rho v v>), the buoyant weight and the top-wall contacts
    above (pushing down), plus the momentum change of the particles and of the fluid outside them
    above (<v> = 0 at every plane, so the fluid's total does not change: the fluid outside
    changes by minus the inner fluid's change). Its gap is the plane-mean y-momentum equation of
    the fluid at t_end (the pressure balances the last sub-step's convective terms and IBM force;
    fields at t_end, forces extrapolated); ``gap_last_substep`` takes the IBM force of the last
    sub-step instead."""
    from ..discrete.geometry import volume_fraction

    g, sc = run["grid"], run["scene"]
    f = run["fields"]
    rho, mu = sc["fluid"]["density"], sc["fluid"]["viscosity"]
    s_ref, area = sc["reference"]["sigma_ref"], g.lx * g.lz
    v = f["v"]
    vc = 0.5 * (v[:, :-1, :] + v[:, 1:, :])
    flux = f["p"] + rho * vc * vc - 2.0 * mu * (v[:, 1:, :] - v[:, :-1, :]) / g.dy
    alpha = np.zeros(flux.shape)
    for pos, dia in zip(np.asarray(run["particle_position"]).reshape(-1, 3),
                        np.asarray(run["particles"]["attrs"]["diameter"])):
        (i0, j0, k0), a = volume_fraction(pos, dia / 2, g.dx, np.array([0.5, 0.5, 0.5]))
        ii, jj, kk = (np.arange(n) + o for n, o in zip(a.shape, (i0, j0, k0)))
        keep = (jj >= 0) & (jj < g.ny)
        ia, ja, ka = np.meshgrid(ii % g.nx, jj[keep], kk % g.nz, indexing="ij")
        np.add.at(alpha, (ia, ja, ka), a[:, keep, :])  # (a box wider than the period wraps)
    mean = lambda q: q.mean(axis=(0, 2))  # noqa: E731
    pi_phi = mean(alpha * flux) / s_ref
    pi_gamma = mean((1.0 - alpha) * flux) / s_ref
    load = particle_load(run, "instantaneous")
    rows, _, _, _ = _rows_instantaneous(run, 1)
    inner = _above(rows["inner"].sum(axis=0), 1.0) / (area * s_ref)
    df = load[["y", "y_over_ly"]].copy()
    # the planes between the v cells are the cell centres j = J - 1 (J = 1 .. ny - 1); at the walls
    # the particles' part only (the fluid's is the wall's pressure, not on the grid)
    cut = np.full(g.ny + 1, np.nan)
    df["fluid"], df["particle_stress_inner_fluid"] = cut.copy(), cut.copy()
    df.loc[1:g.ny - 1, "fluid"] = pi_gamma[:-1]
    df.loc[1:g.ny - 1, "particle_stress_inner_fluid"] = pi_phi[:-1]
    df["particle_load"] = load["load"]
    df["particle_stress"] = df["particle_load"] + df["particle_stress_inner_fluid"]
    df["external"] = mean(flux)[-1] / s_ref + load["weight_above"] - load["collision_top_wall"]
    df["unsteady"] = load["solid"] - inner
    df["gap"] = df["fluid"] + df["particle_stress"] - df["external"] - df["unsteady"]
    # the pressure at t_end balances the forcing of the step's last sub-step, an RK stage value
    # (a few per cent off the value at t_end): the gap with that force in the particles' load
    times, _, lev = levels_at_end(run)
    stage = _above(lev["last_substep_ibm_y"][0].sum(axis=0), 1.0) / (area * s_ref)
    at_end = _above(rows["ibm"].sum(axis=0), 1.0) / (area * s_ref)
    df["gap_last_substep"] = df["gap"] - (stage - at_end)
    return df


def paper_gap_parts(run, eq10: pd.DataFrame, eq16: pd.DataFrame, kind="step", window=None,
                    width=None) -> pd.DataFrame:
    """The gap of the paper's Eq. 16 (``eq16['gap']``, forces at the centres through the kernel
    of width ``width`` R_p, default the scene's) split into what makes it (x, sigma_ref):
    ``hydro_at_surface`` the IBM force at the markers against the same at the centre,
    ``inner_fluid`` F_r over the particle's rows against at the centre, ``unsteady_fluid`` the
    fluid outside the particles (the steady form omits it), ``inertia_weight`` (m du_p/dt - F_g) at
    the centre, ``inner_fluid_stress`` the stress the IBM's inner fluid carries (Eq. 10's phi
    parts, minus Eq. 16's wall footprint, which is the same at the wall), ``held_particles`` the
    hydrodynamic forces on fixed and prescribed particles over their rows (Eq. 16 has no term for
    them) and ``local`` the gap of the plane-cut balance with the IBM force on the sharp surface.
    The parts add up to the gap (the particles' Eq. 2 closes F_c = m du/dt - F_IBM - F_r - F_g)."""
    g, sc = run["grid"], run["scene"]
    rows, _, forces, pos = _rows_step(run, window) if kind == "step" else _rows_instantaneous(run)
    free = np.asarray(run["particles"]["attrs"]["motion"]) == 0
    radius = np.asarray(run["particles"]["attrs"]["diameter"]) / 2
    width = sc["budgets"]["kernel_width"] if width is None else width
    scale = g.lx * g.lz * sc["reference"]["sigma_ref"]
    y = g.y_face
    cut = _placement(g, None, radius)
    cg = {k: np.zeros_like(y) for k in ("ibm", "inner", "solid", "gravity")}
    for n in np.flatnonzero(free):
        c = kernel_integral_above(y, pos[n, 1], width * radius[n], g.ly)
        for k in cg:
            cg[k] += forces[k][n] * c
    local = local_mixture(run, eq10, kind, None, window, "surface")
    out = pd.DataFrame({"y": eq10["y"], "y_over_ly": eq10["y_over_ly"], "gap": eq16["gap"]})
    out["hydro_at_surface"] = (cut(rows["ibm_surface"][free]) - cg["ibm"]) / scale
    out["inner_fluid"] = (cut(rows["inner"][free]) - cg["inner"]) / scale
    out["unsteady_fluid"] = local["unsteady_fluid"]
    out["inertia_weight"] = (cg["solid"] - cg["gravity"]) / scale
    out["inner_fluid_stress"] = local["particle_stress_inner_fluid"] - eq16["wall_footprint"]
    # fixed and prescribed particles: Eq. 16 has no term for them (Eq. 15 is of the free ones),
    # so their hydrodynamic forces over their rows are part of its gap
    out["held_particles"] = (cut(rows["ibm_surface"][~free]) + cut(rows["inner"][~free])) / scale \
        if (~free).any() else 0.0
    out["local"] = local["gap"]
    out["sum"] = out[["hydro_at_surface", "inner_fluid", "unsteady_fluid", "inertia_weight",
                      "inner_fluid_stress", "held_particles", "local"]].sum(axis=1)
    return out


def width_sweep(run, eq10: pd.DataFrame, widths, kind="step", window=None,
                ibm_at="support") -> pd.DataFrame:
    """max_y |gap| of the kernel version for each width (w R_p), and the plane cut (width 0)."""
    out = []
    for w in [None] + [float(w) for w in widths]:
        gap = local_mixture(run, eq10, kind, w, window, ibm_at)["gap"]
        out.append({"width": 0.0 if w is None else w, "gap_max": float(np.abs(gap).max())})
    return pd.DataFrame(out)


# the widths (R_p) of the kernel version's sweep in ``tables`` (the plane cut is width 0)
SWEEP_WIDTHS = (2.0, 1.0, 0.5, 0.25, 0.125, 0.0625)


def row_checks(run, local: pd.DataFrame, window=None) -> pd.DataFrame:
    """Checks of the row terms that the balance cannot see (each row term enters it twice, as a
    force on the particles and as their momentum change, and cancels), one row:

    - ``row_sums``: max over the particles and the terms of |sum over the rows - the particle's
      total| (the step's IBM, inner-fluid and gravity impulses and its momentum change; the rows
      come from other code: the kernel weights and the markers' patches by owner, the inner
      integral by rows, the slices of ``ledger.sphere_rows``), relative to the largest total;
    - ``stress_at_wall``: |solid's internal stress at y = 0 + the bottom wall's contact force|
      (a particle on the wall carries its contact force across every plane beneath its centre
      down to the wall), relative to it or to the largest force, whichever is larger;
    - ``stress_above``: the largest |internal stress| above every particle's reach (nothing of
      the particles is above)."""
    g, sc = run["grid"], run["scene"]
    rows, walls, forces, pos = _rows_step(run, window)
    radius = np.asarray(run["particles"]["attrs"]["diameter"]) / 2
    worst, big = 0.0, 0.0
    for name, total in (("ibm", "ibm"), ("ibm_surface", "ibm"), ("inner", "inner"),
                        ("gravity", "gravity"), ("solid", "solid")):
        worst = max(worst, float(np.abs(rows[name].sum(axis=1) - forces[total]).max()))
        big = max(big, float(np.abs(forces[total]).max()))
    scale = g.lx * g.lz * sc["reference"]["sigma_ref"]
    wall = -walls["wall_bottom"].sum() / scale
    # relative to the contact force, or to the largest force if that is larger
    ref = max(abs(wall), big / scale, 1e-300)
    at_wall = abs(float(local["particle_stress_solid"].iloc[0]) - wall) / ref
    reach = float(np.max(pos[:, 1] + radius + 2.0 * g.dy))
    above = local["y"].to_numpy() > reach
    return pd.DataFrame([{
        "row_sums": worst / max(big, 1e-300), "stress_at_wall": at_wall,
        "stress_above": float(np.abs(local["particle_stress_solid"][above]).max()) if above.any()
        else 0.0}])


def tables(run, budget_tables: dict, window=None) -> dict:
    """The tables of ``budgets.compute`` for the locally closed balance, from its Eq. 10 and 16
    tables: plane cut step-integrated and at t_end, the IBM force on the sharp surface, the paper
    gap's parts and the width sweep (step-integrated), the particles' wall-normal load
    (``particle_load``) and the wall-normal mixture balance at t_end."""
    e10, e10_inst = budget_tables["eq10_step"], budget_tables["eq10_instantaneous"]
    local = local_mixture(run, e10, "step", None, window)
    return {"mixture_local": local, "mixture_checks": row_checks(run, local, window),
            "mixture_local_instantaneous": local_mixture(run, e10_inst, "instantaneous"),
            "mixture_local_surface": local_mixture(run, e10, "step", None, window, "surface"),
            "paper_gap_parts": paper_gap_parts(run, e10, budget_tables["eq16"], "step", window),
            "mixture_width_sweep": width_sweep(run, e10, SWEEP_WIDTHS, "step", window),
            "particle_load_y": particle_load(run, "step", window),
            "mixture_wall_normal": wall_normal_mixture(run)}
