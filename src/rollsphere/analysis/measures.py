"""Quantities measured from a finished run (its run.h5), for the validation table: the impact of
particle 0 on the bottom wall (docs/validation_wet_impact.md) and the slip velocity of a sphere
settling along x in a periodic box (docs/validation_ibm.md, case 2).

Wall impact, from the particle history (``output.history_every: 1`` resolves it), with the gap
y_p - R_p to the bottom wall, t_ref = sqrt(D_p/|g|) and t_c the time the gap first closes:

* ``e_0.1D``: the upward speed where the gap rises through 0.1 D_p over the nominal approach speed,
  the downward speed where the gap fell through 0.5 D_p, before the wall is felt (0 when it does not
  rise through 0.1 D_p; not measured when the run starts below 0.5 D_p): the definition of the
  experiments (Gondret et al. 2002: rebound speed read at 0.1 D_p over the approach speed u_in);
* ``e_0.1D_local``: the same rebound speed over the downward speed where the gap fell through
  0.1 D_p (the definition used before issue 13; it is larger by u_app/u_0.1D, about 8 % at St = 27);
* ``rebound_height_over_D``: the largest gap after t_c up to the first rebound peak, / D_p;
  ``peak_time_over_tref``: (time of that peak - t_c) / t_ref (NaN without a peak);
* ``gap_over_D_at_0.5tref``, ``gap_over_D_at_1tref``: the gap at t_c + 0.5 and 1 t_ref, / D_p.

* ``e_contact`` = u_out / u_in: u_in the approach speed the contact record froze at the first
  contact (summary.json ``particles[0].first_contact``), u_out the largest upward speed after it.

The tests (tests/test_validation_wet_impact.py) measure the same on every step of a run that stops
after the peak (t_c there is the step at which the contact record starts, so peak times differ by
up to a step).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..discrete.geometry import outer_mean_u
from ..io import read_run


def crossing(t, gap, v, level, rising):
    """(time, |v|) where ``gap`` first crosses ``level`` (upwards if ``rising``), linearly
    interpolated; (None, None) if it does not."""
    for i in range(1, len(gap)):
        a, b = gap[i - 1], gap[i]
        if (rising and a < level <= b) or (not rising and a > level >= b):
            w = (a - level) / (a - b)
            return t[i - 1] + w * (t[i] - t[i - 1]), abs(v[i - 1] + w * (v[i] - v[i - 1]))
    return None, None


def wall_impact(t, gap, v, diameter, t_ref) -> dict:
    """The impact measures of the module docstring from the time series of the gap to the wall
    and the wall-normal velocity; {} when the gap never closes."""
    t, gap, v = (np.asarray(a, dtype=float) for a in (t, gap, v))
    t_c, _ = crossing(t, gap, v, 0.0, rising=False)
    if t_c is None:
        return {}
    after = t >= t_c
    ta, ga, va = t[after], gap[after], v[after]
    peak = None  # the first sample after which the rebounding sphere turns back down, off the wall
    for i in range(1, len(ta)):
        if va[i - 1] > 0.0 >= va[i] and ga[i] > 0.0:
            peak = i if ga[i] >= ga[i - 1] else i - 1
            break
    upto = slice(0, peak + 1) if peak is not None else slice(None)
    _, u_app = crossing(t, gap, v, 0.5 * diameter, rising=False)
    _, u_01_in = crossing(t, gap, v, 0.1 * diameter, rising=False)
    _, u_01_out = crossing(ta, ga, va, 0.1 * diameter, rising=True)
    out = {
        "e_0.1D": (float(u_01_out / u_app) if u_01_out is not None else 0.0) if u_app else math.nan,
        "e_0.1D_local": float(u_01_out / u_01_in) if u_01_out is not None and u_01_in else 0.0,
        "rebound_height_over_D": max(float(ga[upto].max()), 0.0) / diameter,
        "peak_time_over_tref": float((ta[peak] - t_c) / t_ref) if peak is not None else math.nan,
    }
    for frac in (0.5, 1.0):
        tt = t_c + frac * t_ref
        out[f"gap_over_D_at_{frac:g}tref"] = (float(np.interp(tt, ta, ga)) / diameter
                                              if tt <= ta[-1] else math.nan)
    return out


def slip_velocity(run: dict) -> float:
    """<u_f> - u_p at the end of a run (``io.read_run``): the x velocity averaged over the fluid
    outside the particles minus that of particle 0."""
    grid = run["grid"]
    fields = tuple(np.ascontiguousarray(run["fields"][name], dtype=float) for name in ("u", "v", "w"))
    p = run["particles"]
    x = np.asarray(p["position"][-1], dtype=float)
    radius = np.asarray(p["attrs"]["diameter"], dtype=float) / 2
    return float(outer_mean_u(fields, x, radius, grid) - p["velocity"][-1][0, 0])


def run_measures(run_dir) -> dict:
    """The measures of a finished run with particles (run.h5 and summary.json in ``run_dir``):
    ``slip_velocity``, and the wall-impact measures of particle 0 when it reached the bottom wall
    under gravity; those that do not exist for the run (NaN) are left out."""
    run = read_run(Path(run_dir) / "run.h5")
    p = run.get("particles")
    if not p or "position" not in p:
        return {}
    out = {"slip_velocity": slip_velocity(run)}
    d = float(np.asarray(p["attrs"]["diameter"])[0])
    g = float(np.linalg.norm(run["scene"].get("gravity", [0.0, 0.0, 0.0])))
    if g > 0.0:
        pos = np.asarray(p["position"], dtype=float)
        vel = np.asarray(p["velocity"], dtype=float)
        out.update(wall_impact(p["time"], pos[:, 0, 1] - d / 2, vel[:, 0, 1], d, math.sqrt(d / g)))
    summary_path = Path(run_dir) / "summary.json"
    if summary_path.exists():
        first = (json.loads(summary_path.read_text())["particles"] or [{}])[0].get("first_contact")
        if first and first["u_in"] > 0.0:
            after = np.asarray(p["time"]) >= first["time"] - 1e-12
            u_out = float(np.asarray(p["velocity"], dtype=float)[after, 0, 1].max())
            out["e_contact"] = max(u_out, 0.0) / first["u_in"]
    return {k: v for k, v in out.items() if math.isfinite(v)}  # NaN: not measured


def settling_slip(run: dict) -> dict:
    """The slip of a sphere settling along x (docs/validation_ibm.md, case 2) at the end of a run
    (``io.read_run``) against the Schiller-Naumann terminal velocity U_SN of the scene's gravity,
    C_D = 24/Re (1 + 0.15 Re^0.687) [SN33]: ``slip_over_sn`` = (<u_f> - u_p)/U_SN
    (:func:`slip_velocity`), ``settling_over_sn`` = -u_p/U_SN (the walls' frame), ``u_sn``."""
    from .exact import schiller_naumann_velocity

    sc = run["scene"]
    p = run["particles"]
    u_p = float(p["velocity"][-1][0, 0])
    d = float(p["attrs"]["diameter"][0])
    rho_f = sc["fluid"]["density"]
    slip = slip_velocity(run)
    ratio = float(p["attrs"]["density"][0]) / rho_f
    u_sn = schiller_naumann_velocity(float(np.linalg.norm(sc["gravity"])), ratio, d,
                                     sc["fluid"]["viscosity"] / rho_f)
    return {"slip_over_sn": slip / u_sn, "settling_over_sn": -u_p / u_sn, "u_sn": u_sn}
