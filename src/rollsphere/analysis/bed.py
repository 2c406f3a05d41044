"""What a bed does (issue 17): the measures of Aussillous et al. (2013) and Kidanemariam & Uhlmann
(2014) from a run's particle history (docs/methods.md §12).

* solid fraction phi_s(y): the plane mean of the grains' exact slices, by cell rows;
* the bed's surface y_i: the lowest height above which phi_s stays below ``PHI_INTERFACE`` = 0.05
  of the plane (the fluid-bed interface of [B17] §6.1); the clear fluid's height h_f = ly - y_i;
* the particle flow rate per unit width q_p = sum_p V_p u_p,x / (lx lz), and the fluid's,
  q_f = <u> ly - q_p (<u> the domain mean of u, the fluid inside the grains included, which moves
  with them);
* the Shields number of the bed theta = tau_i / ((rho_p - rho_f) |g| D) with the laminar stress of
  the clear fluid, tau_i = 6 mu_f q_f / h_f^2 (the Poiseuille flow of rate q_f between the bed
  and the top wall, as [B17] Eq. 32 and Aussillous et al.);
* the particle flow rate in the viscous scaling, q_v = q_p mu_f / ((rho_p - rho_f) |g| D^3) (the
  Stokes settling scale (rho_p - rho_f) g D^2 / mu_f times D, the scale of laminar bedload in
  Charru, Mouilleron & Eiff 2004 and Ouriemi, Aussillous & Guazzelli 2009 as I recall them, not
  checked against the papers here), and the Einstein number q_p / sqrt(g' D^3): at one Galileo
  number the two differ by a constant, so their exponents against theta agree;
* the mean particle velocity profile u_p(y) (slice-weighted) and the mobile layer's thickness h_m:
  from the lowest height where u_p(y) reaches ``MOBILE_FRACTION`` = 1 % of its value at y_i, up to
  y_i.

Time averages are over the history records inside the window [t0, t_end].

References: [B17] Biegert, Vowinckel & Meiburg, J. Comput. Phys. 340 (2017) §6; Aussillous,
Chauchat, Pailha, Medale & Guazzelli, J. Fluid Mech. 736 (2013); Kidanemariam & Uhlmann, Int. J.
Multiphase Flow 67 (2014).
"""
from __future__ import annotations

import math

import numpy as np

from ..dynamics.ledger import sphere_rows

PHI_INTERFACE = 0.05
MOBILE_FRACTION = 0.01


def solid_fraction_profile(y_p, radius, lx, lz, dy, ny) -> np.ndarray:
    """phi_s by cell rows (ny,): the grains' slice volumes over the rows' volumes."""
    vol, _ = sphere_rows(y_p, radius, dy, ny)
    return vol.sum(axis=0) / (lx * lz * dy)


def interface_height(phi, dy) -> float:
    """y_i: the top of the highest row with phi_s >= PHI_INTERFACE, interpolated linearly to the
    height where phi_s crosses it (0 if no row reaches it)."""
    above = np.flatnonzero(phi >= PHI_INTERFACE)
    if not above.size:
        return 0.0
    j = int(above[-1])
    yc = (np.arange(phi.size) + 0.5) * dy
    if j + 1 >= phi.size:
        return float((j + 1) * dy)
    a, b = phi[j], phi[j + 1]
    return float(yc[j] + (a - PHI_INTERFACE) / (a - b) * dy)


def particle_velocity_profile(y_p, radius, u_x, dy, ny) -> np.ndarray:
    """Slice-weighted mean u_p,x by rows (NaN where no grain is)."""
    vol, _ = sphere_rows(y_p, radius, dy, ny)
    w = vol.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(w > 0, (vol * u_x[:, None]).sum(axis=0) / np.where(w > 0, w, 1.0), np.nan)


def mobile_layer(up, y_i, dy) -> float:
    """h_m: y_i less the lowest row centre from which up(y) >= MOBILE_FRACTION up(y_i) holds up to
    y_i (0 when the grains at the surface are at rest)."""
    yc = (np.arange(up.size) + 0.5) * dy
    below = yc <= y_i
    if not below.any():
        return 0.0
    ref = np.interp(y_i, yc[np.isfinite(up)], up[np.isfinite(up)])
    if not ref > 0:
        return 0.0
    ok = np.where(below, np.nan_to_num(up, nan=0.0) >= MOBILE_FRACTION * ref, False)
    j_top = int(np.flatnonzero(below)[-1])
    j = j_top
    while j >= 0 and ok[j]:
        j -= 1
    return float(max(y_i - yc[j + 1], 0.0)) if j < j_top else 0.0


def bed_series(run) -> dict:
    """Per history record: time, y_i, h_f, q_p, q_f, theta, h_m (solver units)."""
    sc, p = run["scene"], run["particles"]
    d = sc["domain"]
    lx, ly, lz = d["lx"], d["ly"], d["lz"]
    ny = sc["grid"]["ny"]
    dy = ly / ny
    rho_f, mu = sc["fluid"]["density"], sc["fluid"]["viscosity"]
    radius = np.asarray(p["attrs"]["diameter"], dtype=float) / 2
    rho_p = np.asarray(p["attrs"]["density"], dtype=float)
    vol = 4.0 / 3.0 * math.pi * radius ** 3
    d_mean = float(np.mean(2 * radius))
    g = float(np.linalg.norm(sc["gravity"]))
    drho = float(np.mean(rho_p)) - rho_f
    t = np.asarray(p["time"])
    pos, vel = np.asarray(p["position"]), np.asarray(p["velocity"])
    bulk = np.asarray(p.get("bulk_velocity", np.full(t.size, np.nan)), dtype=float)
    out = {k: np.empty(t.size) for k in ("y_i", "h_f", "q_p", "q_f", "theta", "h_m")}
    for n in range(t.size):
        y = pos[n, :, 1]
        phi = solid_fraction_profile(y, radius, lx, lz, dy, ny)
        y_i = interface_height(phi, dy)
        q_p = float((vol * vel[n, :, 0]).sum() / (lx * lz))
        q_f = bulk[n] * ly - q_p
        h_f = ly - y_i
        up = particle_velocity_profile(y, radius, vel[n, :, 0], dy, ny)
        out["y_i"][n], out["h_f"][n], out["q_p"][n], out["q_f"][n] = y_i, h_f, q_p, q_f
        out["theta"][n] = 6 * mu * q_f / h_f ** 2 / (drho * g * d_mean)
        out["h_m"][n] = mobile_layer(up, y_i, dy)
    out["time"] = t
    out["diameter"] = d_mean
    out["viscosity"] = mu
    out["buoyant_weight"] = drho * g  # (rho_p - rho_f) |g|, per unit volume
    return out


def bed_measures(run, t0: float) -> dict:
    """Time averages over the records with t >= t0 of the series, with the standard deviations,
    the trends of q_p, theta and h_f (mean of the window's second half less that of its first,
    over the mean: 0 in a statistically steady window), and the normalised flow rates q_p / q_f and q_p / (nu) (the Einstein-like number of Aussillous
    et al., with nu = mu_f / rho_f), the Galileo number and the record count."""
    s = bed_series(run)
    sel = s["time"] >= t0 - 1e-12
    if not sel.any():
        raise ValueError(f"bed window: no history record at t >= {t0:g} (the run ends at "
                         f"{s['time'][-1]:g})")
    out = {"records": int(sel.sum()), "t0": float(t0), "t_end": float(s["time"][-1])}
    for k in ("y_i", "h_f", "q_p", "q_f", "theta", "h_m"):
        out[k] = float(np.mean(s[k][sel]))
        out[f"{k}_std"] = float(np.std(s[k][sel]))
    # steadiness: the window's second half against its first, relative to the window's mean
    first, second = np.array_split(np.flatnonzero(sel), 2)
    for k in ("q_p", "theta", "h_f"):
        out[f"{k}_trend"] = (float(np.mean(s[k][second]) - np.mean(s[k][first])) / abs(out[k])
                             if first.size and second.size and out[k] else float("nan"))
    rho_f, d3 = run["scene"]["fluid"]["density"], s["diameter"] ** 3
    nu = s["viscosity"] / rho_f
    g_red = s["buoyant_weight"] / rho_f  # g' = (rho_p / rho_f - 1) |g|
    out["galileo"] = math.sqrt(g_red * d3) / nu
    out["q_p_over_q_f"] = out["q_p"] / out["q_f"] if out["q_f"] else float("nan")
    out["q_p_over_nu"] = out["q_p"] / nu
    out["q_viscous"] = out["q_p"] * s["viscosity"] / (s["buoyant_weight"] * d3)
    out["einstein"] = out["q_p"] / math.sqrt(g_red * d3)
    out["re_bulk"] = out["q_f"] / nu  # Re_b = q_f / nu ([B17] Eq. 31)
    out["h_f_over_d"] = out["h_f"] / s["diameter"]
    out["h_m_over_d"] = out["h_m"] / s["diameter"]
    return out


# ----------------------------------------------------------------------------- the study
# Aussillous et al. (2013) laminar bedload cases as tabulated by [B17] Tables 4-5 (Shields number,
# q_p/q_f of the experiment with its range). Read second-hand in session 9 (a helper's reading
# of [B17]'s text, not checked against the printed tables): a guide for the plot, not a test value.
AUSSILLOUS_B17 = (
    # case, Shields, q_p/q_f, low, high
    ("A1", 0.24, 1.2e-2, 5e-3, 1.9e-2),
    ("A2", 0.24, 1.1e-2, 5e-3, 1.6e-2),
    ("A9", 0.37, 8.2e-3, 4.87e-3, 1.15e-2),
    ("A10", 0.35, 7.04e-3, 5.17e-3, 8.91e-3),
)
MOBILE_Q = 1e-4  # q_p / q_f above which a run is taken as above the threshold (for the fits)
# The reference exponents (the papers' abstracts): the flow rate grows with the third power of the
# Shields number above the threshold (Aussillous et al. 2013; Kidanemariam & Uhlmann 2014, their
# normalisation not read here); the Einstein number like (theta - theta_c)^(1.75 +- 0.25), theta
# with the bed height offset by half a grain (Lobkovsky, Orpe, Molloy, Kudrolli & Rothman 2008,
# J. Fluid Mech. 605, 47-58): a law no fit here measures directly (the cubic fixes the power 3).


def flow_rate_fits(theta, q, mobile=None) -> dict:
    """The fits of a particle flow rate q against the bed's Shields number over the mobile runs
    (``mobile``, default q > MOBILE_Q, meant for q = q_p / q_f): the power law q = a theta^n (least
    squares in logs) and the cubic law with a threshold q = A (theta - theta_c)^3 (least squares
    of q^(1/3) against theta). NaN where fewer than two runs are mobile."""
    theta, q = np.asarray(theta, dtype=float), np.asarray(q, dtype=float)
    sel = q > MOBILE_Q if mobile is None else np.asarray(mobile, dtype=bool)
    out = {"mobile_runs": int(sel.sum()), "exponent": np.nan, "prefactor": np.nan,
           "threshold": np.nan, "cubic_prefactor": np.nan}
    if sel.sum() < 2:
        return out
    n, log_a = np.polyfit(np.log(theta[sel]), np.log(q[sel]), 1)
    slope, icpt = np.polyfit(theta[sel], np.cbrt(q[sel]), 1)
    out.update(exponent=float(n), prefactor=float(np.exp(log_a)),
               threshold=float(-icpt / slope) if slope else np.nan,
               cubic_prefactor=float(slope ** 3))
    return out


def study_row(run, t0: float, budget_tables: dict | None = None) -> dict:
    """One row of the bed study: the window's bed measures and, with the run's budget tables, the
    largest gaps in sigma_ref of the paper-form mixture balance (Eq. 16, the steady form) and of
    the locally closed one (plane cut, step-integrated over the window, and with the IBM force on
    the sharp surface)."""
    row = bed_measures(run, t0)
    if budget_tables:
        for key, table, col in (("gap_eq16", "eq16", "gap"),
                                ("gap_closed", "mixture_local", "gap"),
                                ("gap_closed_surface", "mixture_local_surface", "gap")):
            if table in budget_tables:
                # the budget tables are in units of sigma_ref already (analysis.budgets)
                row[key] = float(np.max(np.abs(budget_tables[table][col])))
    return row
