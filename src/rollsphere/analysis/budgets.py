"""Stress budgets of the paper (Eqs. 10, 15, 16) from a saved run (docs/methods.md §7-8).

All terms are x-momentum fluxes through the plane at height y of the control volume that reaches
from y to the top wall, evaluated at the y-faces y_J = J dy (J = 0..ny), per unit plane area, in
units of sigma_ref.

Eq. 10 (fluid phase):      External = Fluid + Particle + Unsteady
    External = mu <du/dy>|_ly + f_b,x (ly - y)
    Fluid    = mu <gamma (du/dy + dv/dx)> - rho <gamma u v>
    Particle = -int_y^ly <f_ibm,x> dy + mu <phi (du/dy + dv/dx)> - rho <phi u v>
    Unsteady = rho int_y^ly d<u>/dt dy
Eq. 15 (particle phase):   int_y^ly <(m du_p/dt)^cg> dy = int_y^ly <(F_r + F_IBM + F_g + F_c)^cg> dy
Eq. 16 (mixture):          External = Fluid - int_y^ly <F_c,x^cg> dy  (+ unsteady terms)

Two evaluations: ``step`` integrates every term with the RK3 weights the solver applied over the
last ``window`` steps (recorded by ``ledger.py``), in which the discrete balance is exact (a
bookkeeping identity: it holds for any phi, and for any split of a term between the phases);
``instantaneous`` is the balance at one time level, the end of the run t_end: the fields and the
particle positions at t_end, the IBM, inner-fluid and collision forces of the last sub-step (which
ends at t_end), and d/dt at t_end by the three-point backward difference of the states at the
last three step ends (second order; ``ddt_at_end``). Its residual measures how far the state at
t_end is from satisfying the semi-discrete balance; ``residual_steady`` omits the unsteady term,
as the paper's Eq. 10 does.

``checks`` holds the physical checks of the terms that the identities cannot see (docs/methods.md
§8): the particle stress of Eq. 10 against the force of a control box around the particle
computed from the fields alone (``traction.py``), the fluid-phase stress against the same with
the exact sphere in place of the 8-corner phi, and the volume of the particle.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from .. import io
from ..discrete import operators as op
from ..discrete.geometry import OFFSETS, edge_fraction, volume_fraction
from . import exact, traction
from ..discrete.kernel import roma, roma_cdf
from ..discrete.operators import edge_fluxes_phi
from .tables import FLUID_TABLES, PARTICLE_TABLES, TABLES  # noqa: F401  (the tables of compute)


# ----------------------------------------------------------------------------- coarse graining


def kernel_column(y, y_p, w, ly):
    """W_y(y) = phi((y - y_p)/w)/w folded back at the walls (mirror images at -y_p and 2 ly - y_p),
    so that its integral over [0, ly] is 1 for a particle touching a wall."""
    y = np.asarray(y, dtype=float)
    f = np.vectorize(roma)
    return (f((y - y_p) / w) + f((-y - y_p) / w) + f((2 * ly - y - y_p) / w)) / w


def kernel_integral_above(y, y_p, w, ly):
    """C(y) = int_y^ly W_y(y') dy' of the folded kernel (1 at y = 0)."""
    y = np.asarray(y, dtype=float)
    return (-roma_cdf((y - y_p) / w) + roma_cdf((-y - y_p) / w)
            - roma_cdf((-ly - y_p) / w) + roma_cdf((2 * ly - y - y_p) / w))


# ----------------------------------------------------------------------------- loading
def load_run(run_dir) -> dict:
    path = Path(run_dir) / "run.h5"
    run = io.read_run(path)
    if "ledger" not in run:
        raise io.RunFileError(path, "no /ledger group: run the scene with budgets.enabled: true")
    return run


def _above(rows, dy):
    """int_{y_J}^{ly} of a row quantity (cell rows j = 0..ny-1) at every face J = 0..ny."""
    c = np.concatenate([np.cumsum(rows[::-1])[::-1], [0.0]])
    return c * dy


# ----------------------------------------------------------------------------- Eq. 10
def eq10_step(run, window=None) -> pd.DataFrame:
    """Step-integrated Eq. 10 over the last ``window`` recorded steps (default all)."""
    g, sc, L = run["grid"], run["scene"], run["ledger"]
    sl = slice(-window, None) if window else slice(None)
    tot = {k[5:]: v[sl].sum(axis=0) for k, v in L.items() if k.startswith("step_")}
    T = float(tot["duration"][0])
    u_start = L["step_u_start"][sl][0]
    u_end = L["step_u_end"][sl][-1]
    y = g.y_face
    visc, conv = tot["viscous"] / T, tot["convective"] / T
    visc_phi, conv_phi = tot["viscous_phi"] / T, tot["convective_phi"] / T
    f_b = float(tot["body"][0]) / T
    ext = visc[-1] + f_b * (g.ly - y)
    out = {
        "external": ext,
        "fluid_viscous": visc - visc_phi, "fluid_convective": conv - conv_phi,
        "particle_ibm": -_above(tot["ibm"] / T, g.dy),
        "particle_viscous": visc_phi, "particle_convective": conv_phi,
        "unsteady": _above((u_end - u_start) / T, g.dy),
    }
    return _eq10_frame(y, g.ly, out, sc)


def ddt_at_end(values, times):
    """d/dt at times[0] of values given newest first at times[0] > times[1] > ...: the three-point
    backward difference (second order, unequal steps allowed) from three levels, the two-point
    one (first order) from two. Returns (derivative, order)."""
    f = [np.asarray(a, dtype=float) for a in values]
    if len(f) >= 3:
        h1, h2 = times[0] - times[1], times[1] - times[2]
        return (f[0] * (2 * h1 + h2) / (h1 * (h1 + h2)) - f[1] * (h1 + h2) / (h1 * h2)
                + f[2] * h1 / (h2 * (h1 + h2))), 2
    if len(f) == 2:
        return (f[0] - f[1]) / (times[0] - times[1]), 1
    raise ValueError("d/dt at t_end needs the state at two step ends at least")


def value_at_end(averages, times):
    """The value at times[0] of a quantity given by its averages over the last steps (newest
    first; averages[n] over the step from times[n + 1] to times[n]): the linear extrapolation
    from the midpoints of the last two steps (second order) when three step ends are known, the
    last step's average (first order) from two. Returns (value, order)."""
    if len(times) >= 3 and np.all(np.isfinite(averages[1])):
        m0, m1 = 0.5 * (times[0] + times[1]), 0.5 * (times[1] + times[2])
        a0, a1 = np.asarray(averages[0], dtype=float), np.asarray(averages[1], dtype=float)
        return a0 + (a0 - a1) * (times[0] - m0) / (m0 - m1), 2
    if len(times) >= 2:
        return np.asarray(averages[0], dtype=float), 1
    raise ValueError("a value at t_end needs one step at least")


def levels_at_end(run):
    """The last step ends, newest first (``ledger.py``; level 0 is t_end): times, u fields, and the
    ledger's level arrays (``ibm``, ``momentum``, ``force_<name>``) with the same first axis."""
    L = run["ledger"]
    if "level_time" not in L:
        raise io.RunFileError(run.get("path", "run.h5"), "no /ledger/level_* datasets (the "
                              "balances at one time level need a run of this version): run again")
    times = [float(t) for t in L["level_time"]]
    us = [run["fields"]["u"]] + [L[f"level_u_{n}"] for n in range(1, len(times))]
    return times, us, {k[6:]: v for k, v in L.items() if k.startswith("level_") and k != "level_time"
                       and not k.startswith("level_u_")}


def eq10_instantaneous(run) -> pd.DataFrame:
    """Eq. 10 at t_end: the stresses of the fields at t_end with phi of the particles there, the
    IBM force at t_end (``value_at_end`` of the step averages) and rho d<u>/dt at t_end
    (``ddt_at_end``), both second order."""
    g, sc = run["grid"], run["scene"]
    f = run["fields"]
    u, v = f["u"], f["v"]
    rho, mu = sc["fluid"]["density"], sc["fluid"]["viscosity"]
    wb, wt = sc["walls"]["bottom_velocity"][0], sc["walls"]["top_velocity"][0]
    dudy = op.plane_mean_dudy(u, wb, wt, g.dy)
    uv = op.plane_mean_uv(u, v)
    visc_phi, conv_phi = phi_fluxes(run, u, v)
    y = g.y_face
    f_b = sc["driving"]["body_force"][0]
    times, us, lev = levels_at_end(run)
    dudt, _ = ddt_at_end([rho * op.plane_mean_u(np.ascontiguousarray(a)) for a in us], times)
    ibm, _ = value_at_end(lev["ibm"], times)
    out = {
        "external": mu * dudy[-1] + f_b * (g.ly - y),
        "fluid_viscous": mu * dudy - visc_phi, "fluid_convective": -rho * uv - conv_phi,
        "particle_ibm": -_above(ibm, g.dy),
        "particle_viscous": visc_phi, "particle_convective": conv_phi,
        "unsteady": _above(dudt, g.dy),
    }
    return _eq10_frame(y, g.ly, out, sc)


def phi_fluxes(run, u, v, edge_phi=None):
    """(mu <phi (du/dy + dv/dx)>, -rho <phi u v>) at the y-faces for the particles at t_end;
    ``edge_phi(centre, radius, h, ny)`` gives (box origin, phi on the x-y edges) (default: the
    8-corner rule, ``geometry.edge_fraction``)."""
    g, sc = run["grid"], run["scene"]
    rho, mu = sc["fluid"]["density"], sc["fluid"]["viscosity"]
    wb, wt = sc["walls"]["bottom_velocity"][0], sc["walls"]["top_velocity"][0]
    edge_phi = edge_fraction if edge_phi is None else edge_phi
    visc_phi = np.zeros(g.ny + 1)
    conv_phi = np.zeros(g.ny + 1)
    for pos, dia in _particles_now(run):
        lo, alpha = edge_phi(pos, dia / 2, g.dx, g.ny)
        edge_fluxes_phi(u, v, wb, wt, g.dx, g.dy, np.ascontiguousarray(alpha), lo[0], lo[1],
                        lo[2], visc_phi, conv_phi)
    return visc_phi * mu / (g.nx * g.nz), conv_phi * -rho / (g.nx * g.nz)


def _eq10_frame(y, ly, t, sc):
    s = sc["reference"]["sigma_ref"]
    t = {k: np.asarray(v) / s for k, v in t.items()}
    t["fluid"] = t["fluid_viscous"] + t["fluid_convective"]
    t["particle"] = t["particle_ibm"] + t["particle_viscous"] + t["particle_convective"]
    t["residual"] = t["external"] - t["fluid"] - t["particle"] - t["unsteady"]
    t["residual_steady"] = t["external"] - t["fluid"] - t["particle"]
    cols = ["external", "fluid", "fluid_viscous", "fluid_convective", "particle", "particle_ibm",
            "particle_viscous", "particle_convective", "unsteady", "residual", "residual_steady"]
    return pd.DataFrame({"y": y, "y_over_ly": y / ly, **{c: t[c] for c in cols}})


def _particles_now(run):
    """(position, diameter) of every particle at t_end (the final state of the run file; the
    history's last entry is older when output.history_every does not divide the steps)."""
    p = run.get("particles") or {}
    if "position" not in p:
        return []
    dia = np.asarray(p["attrs"]["diameter"]) if "attrs" in p else None
    pos = run.get("particle_position")
    pos = p["position"][-1] if pos is None else pos
    return list(zip(np.asarray(pos).reshape(-1, 3), dia))


# ----------------------------------------------------------------------------- Eq. 15, 16
def eq15_step(run, window=None, width=None) -> pd.DataFrame:
    """Step-integrated particle-phase balance: coarse-grained impulses of the last window, kernel
    centred at the particle positions of the analysis time (x components, units of sigma_ref)."""
    g, sc, L = run["grid"], run["scene"], run["ledger"]
    sl = slice(-window, None) if window else slice(None)
    T = float(L["step_duration"][sl].sum())
    area = g.lx * g.lz
    y = g.y_face
    width = sc["budgets"]["kernel_width"] if width is None else width
    free = np.asarray(run["particles"]["attrs"]["motion"]) == 0
    pos = L["step_position_end"][-1]
    dia = np.asarray(run["particles"]["attrs"]["diameter"])
    d_mom = L["step_momentum_end"][sl][-1] - L["step_momentum_start"][sl][0]
    terms = {"acceleration": d_mom[:, 0] / T}
    for name in ("inner", "ibm", "gravity", "collision"):
        terms[f"force_{name}"] = L[f"step_impulse_{name}"][sl].sum(axis=0)[:, 0] / T
    return _eq15_frame(terms, y, pos, free, dia, width, g, area * sc["reference"]["sigma_ref"])


def _eq15_frame(terms, y, pos, free, dia, width, g, scale) -> pd.DataFrame:
    """Eq. 15's table: each particle term (x components) coarse-grained with the folded kernel
    integrated above y (``kernel_integral_above``), summed over the free particles, over
    ``scale`` (plane area times sigma_ref); the sum of the forces and the residual."""
    cols = {}
    for name, val in terms.items():
        prof = np.zeros_like(y)
        for n in np.flatnonzero(free):
            prof += val[n] * kernel_integral_above(y, pos[n, 1], width * dia[n] / 2, g.ly)
        cols[name] = prof / scale
    df = pd.DataFrame({"y": y, "y_over_ly": y / g.ly, **cols})
    df["forces"] = df["force_inner"] + df["force_ibm"] + df["force_gravity"] + df["force_collision"]
    df["residual"] = df["acceleration"] - df["forces"]
    return df


def eq15_instantaneous(run, width=None) -> pd.DataFrame:
    """Eq. 15 at t_end: the forces at t_end (``value_at_end`` of the step averages) against
    d(m u_p)/dt at t_end (``ddt_at_end`` of the momenta at the last step ends), both second order,
    the kernel centred at the positions at t_end (x components, units of sigma_ref)."""
    g, sc = run["grid"], run["scene"]
    area = g.lx * g.lz
    y = g.y_face
    width = sc["budgets"]["kernel_width"] if width is None else width
    free = np.asarray(run["particles"]["attrs"]["motion"]) == 0
    dia = np.asarray(run["particles"]["attrs"]["diameter"])
    pos = np.asarray(run["particle_position"]).reshape(-1, 3)
    times, _, lev = levels_at_end(run)
    dmom, _ = ddt_at_end(lev["momentum"], times)
    terms = {"acceleration": dmom[:, 0]}
    for name in ("inner", "ibm", "gravity", "collision"):
        terms[f"force_{name}"] = value_at_end(lev[f"force_{name}"], times)[0][:, 0]
    return _eq15_frame(terms, y, pos, free, dia, width, g, area * sc["reference"]["sigma_ref"])


def clear_fluid_above(run, width=None) -> float:
    """The height above which no particle reaches, neither its IBM support (R_p + 1.5 h) nor its
    coarse-graining kernel (1.5 w): the clear fluid of Eq. 16."""
    g, sc, L = run["grid"], run["scene"], run["ledger"]
    width = sc["budgets"]["kernel_width"] if width is None else width
    pos = L["step_position_end"][-1]
    radius = np.asarray(run["particles"]["attrs"]["diameter"]) / 2
    reach = np.maximum(radius + 1.5 * g.dy, 1.5 * width * radius)
    return float(np.max(pos[:, 1] + reach))


def eq16(eq10: pd.DataFrame, eq15: pd.DataFrame, y_clear: float = math.inf) -> pd.DataFrame:
    """Mixture balance: External against Fluid + collision stress (- int <F_c^cg> dy) (+ at the
    wall the stress on the fluid inside particles that overlap it); the gap without and with the
    unsteady terms of both phases; the fluid-phase particle stress beside it.

    The unsteady term of the mixture is that of the fluid outside the particles plus the
    particles'. Eq. 10's unsteady term holds all the fluid, also the fluid inside the particles,
    whose momentum change is the impulse of F_r (exactly, ``particles.py``), and that is also in
    m du_p/dt; so the coarse-grained F_r is taken off once (``unsteady_inner``)."""
    df = pd.DataFrame({"y": eq10["y"], "y_over_ly": eq10["y_over_ly"],
                       "external": eq10["external"], "fluid": eq10["fluid"],
                       "collision": -eq15["force_collision"],
                       "particle_fluid_phase": eq10["particle"],
                       "unsteady_fluid": eq10["unsteady"],
                       "unsteady_particle": eq15["acceleration"],
                       "unsteady_inner": eq15["force_inner"]})
    # at the wall plane (row 0) the fluid inside a particle that overlaps the wall (a Hertzian
    # contact) carries part of the wall stress; Eq. 10 books it in the particle term (its viscous
    # and convective parts), so it is added back here: the whole wall stress crosses y = 0
    footprint = np.zeros(len(df))
    if "particle_ibm" in eq10:
        footprint[0] = float(eq10["particle"].iloc[0] - eq10["particle_ibm"].iloc[0])
    df["wall_footprint"] = footprint
    df["total"] = df["fluid"] + df["collision"] + df["wall_footprint"]
    df["gap"] = df["external"] - df["total"]
    df["gap_unsteady"] = (df["gap"] - df["unsteady_fluid"] - df["unsteady_particle"]
                          + df["unsteady_inner"])
    df["clear_fluid"] = df["y"] > y_clear
    return df


# ----------------------------------------------------------------------------- checks
def dudt_at_end(run):
    """du/dt on the u lattice at t_end (``ddt_at_end``) and its order."""
    times, us, _ = levels_at_end(run)
    return ddt_at_end(us, times)


def particle_stress_check(run, eq10_inst=None, margin=2.0) -> dict:
    """The particle stress of Eq. 10 against the control-box force (``traction.py``) at t_end:
    A [Particle_IBM(y_lo) - Particle_IBM(y_hi)] of the instantaneous Eq. 10 across the rows of a
    box that holds every IBM support of the particle (``traction.particle_box``), against the
    x-momentum the fluid field transmits into the box (fields at t_end, du/dt by ``ddt_at_end``),
    which does not use the IBM force. With more than one particle the box is the slab of the
    whole periodic plane that holds all of them (the plane's x and z faces cancel). Values in
    sigma_ref per plane area (the units of the budgets)."""
    g, sc = run["grid"], run["scene"]
    eq10_inst = eq10_instantaneous(run) if eq10_inst is None else eq10_inst
    fl, s_ref = sc["fluid"], sc["reference"]["sigma_ref"]
    walls = (sc["walls"]["bottom_velocity"][0], sc["walls"]["top_velocity"][0])
    dudt, order = dudt_at_end(run)
    boxes = [traction.particle_box(g, pos, dia / 2, margin) for pos, dia in _particles_now(run)]
    box = boxes[0] if len(boxes) == 1 else (0, g.nx, min(b[2] for b in boxes),
                                            max(b[3] for b in boxes), 0, g.nz)
    b = traction.control_box_force(run["fields"], g, fl["viscosity"], fl["density"],
                                   sc["driving"]["body_force"][0], walls, box, dudt)
    pib = eq10_inst["particle_ibm"].to_numpy()
    scale = g.lx * g.lz * s_ref
    eq10 = pib[box[2]] - pib[box[3]]
    box_f, steady = b["force"] / scale, (b["force"] + b["unsteady"]) / scale
    return {"gap": abs(box_f - eq10), "gap_steady": abs(steady - eq10), "eq10_particle": eq10,
            "box": box_f, "box_steady": steady, "box_unsteady": b["unsteady"] / scale,
            "ddt_order": order}


def fluid_stress_exact_phi(run, eq10_inst=None, samples=6) -> np.ndarray:
    """Fluid(y) of the instantaneous Eq. 10 minus the same with phi replaced by the exact sphere
    indicator averaged over each edge's dual cell (``exact.sampled_edge_fraction``), sigma_ref."""
    sc = run["scene"]
    eq10_inst = eq10_instantaneous(run) if eq10_inst is None else eq10_inst
    f = run["fields"]

    def sampled(centre, radius, h, ny):
        return exact.sampled_edge_fraction(centre, radius, h, ny, samples)

    visc, conv = phi_fluxes(run, f["u"], f["v"], sampled)
    s = sc["reference"]["sigma_ref"]
    return eq10_inst["particle_viscous"].to_numpy() + eq10_inst["particle_convective"].to_numpy() \
        - (visc + conv) / s


def volume_check(run) -> float:
    """max over the particles of |sum alpha h^3 / V_p - 1| at t_end (the 8-corner rule on the u
    lattice, the volume the inner-fluid integrals see)."""
    g = run["grid"]
    worst = 0.0
    for pos, dia in _particles_now(run):
        _, alpha = volume_fraction(pos, dia / 2, g.dx, OFFSETS[0])
        worst = max(worst, abs(alpha.sum() * g.dx ** 3 / (math.pi / 6 * dia ** 3) - 1))
    return worst


# the terms of Eq. 10 that both evaluations give (the step one from the ledger, the instantaneous
# one from the fields), compared by ``step_against_instantaneous``
EQ10_TERMS = ("fluid_viscous", "fluid_convective", "particle_ibm", "particle_viscous",
              "particle_convective", "unsteady")


def step_against_instantaneous(eq10_st, eq10_inst) -> float:
    """max over y and over ``EQ10_TERMS`` of |step - instantaneous| (sigma_ref): the ledger's record
    of each term against the same term from the fields at t_end. They differ by the change of the
    term over the last step (small in a steady state); a term the ledger drops or weights wrongly
    shows, while the step-integrated residual, a sum of the terms, cannot see a wrong split."""
    return float(max(np.abs(eq10_st[c] - eq10_inst[c]).max() for c in EQ10_TERMS))


def checks(run, eq10_inst=None, eq10_st=None) -> pd.DataFrame:
    """The physical checks of a run with particles, one row (``residual_summary`` names them
    ``checks.<column>``; docs/methods.md §8): the particle-stress gap of
    ``particle_stress_check`` (with and without the unsteady term of the box), the largest
    difference of the fluid-phase stress with the exact phi (``fluid_stress_exact_phi``), the
    ledger's terms against the fields' (``step_against_instantaneous``) and the volume error
    (``volume_check``)."""
    eq10_inst = eq10_instantaneous(run) if eq10_inst is None else eq10_inst
    eq10_st = eq10_step(run) if eq10_st is None else eq10_st
    ps = particle_stress_check(run, eq10_inst)
    row = {f"particle_stress_{k}": v for k, v in ps.items()}
    row["step_against_instantaneous"] = step_against_instantaneous(eq10_st, eq10_inst)
    row["fluid_stress_exact_phi"] = float(np.abs(fluid_stress_exact_phi(run, eq10_inst)).max())
    row["volume"] = volume_check(run)
    return pd.DataFrame([row])


# ----------------------------------------------------------------------------- driver
def compute(run_dir, window=None, run=None) -> dict:
    """All budget tables of DIR/run.h5 (``run``: the already loaded run, to read it once)."""
    run = load_run(run_dir) if run is None else run
    out = {"eq10_step": eq10_step(run, window), "eq10_instantaneous": eq10_instantaneous(run)}
    if run.get("particles") and "step_position_end" in run["ledger"]:
        y_clear = clear_fluid_above(run)
        out["eq15_step"] = eq15_step(run, window)
        out["eq16"] = eq16(out["eq10_step"], out["eq15_step"], y_clear)
        out["eq15_instantaneous"] = eq15_instantaneous(run)
        out["eq16_instantaneous"] = eq16(out["eq10_instantaneous"], out["eq15_instantaneous"],
                                         y_clear)
        out["checks"] = checks(run, out["eq10_instantaneous"], out["eq10_step"])
        from . import mixture  # (it builds on this module's helpers)

        out.update(mixture.tables(run, out, window))
    return out


def residual_summary(tables: dict) -> dict:
    """Largest |residual| of each equation (units of sigma_ref)."""
    out = {}
    for name, df in tables.items():
        if name in ("checks", "mixture_checks"):
            prefix = "checks" if name == "checks" else name
            out.update({f"{prefix}.{c}": float(df[c].iloc[0]) for c in df.columns})
            continue
        if name == "mixture_width_sweep":  # the plane cut (width 0) and each width
            out.update({f"{name}.gap_w{w:g}": float(v) for w, v in zip(df["width"], df["gap_max"])})
            continue
        for col in ("residual", "residual_steady", "gap", "gap_unsteady", "gap_last_substep"):
            if col in df:
                out[f"{name}.{col}"] = float(np.abs(df[col]).max())
    e16 = tables.get("eq16")
    if e16 is not None and "clear_fluid" in e16:
        # where Eq. 16 must close (the wall, the clear fluid) and where the layer leaves a gap
        gap, clear = np.abs(e16["gap_unsteady"].to_numpy()), e16["clear_fluid"].to_numpy(bool)
        out["eq16.gap_unsteady_wall"] = float(gap[0])
        out["eq16.gap_unsteady_clear_fluid"] = float(gap[clear].max()) if clear.any() else math.nan
        layer = ~clear
        layer[0] = False
        if layer.any():
            i = int(np.flatnonzero(layer)[np.argmax(gap[layer])])
            out["eq16.gap_unsteady_layer"] = float(gap[i])
            out["eq16.gap_unsteady_layer_y_over_ly"] = float(e16["y_over_ly"].iloc[i])
    return out
