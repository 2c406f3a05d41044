"""The science of the studies the pipeline runs (METHODS 9): convergence order, Richardson
extrapolation, run time against error (Pareto front), stability classification, validation tables.

Everything here works on plain numbers, dicts and data frames (summary.json contents, tables of
runs); the workflow scripts only read and write files.

Convergence (three levels h1 > h2 > h3, values f1, f2, f3; f = f* + C h^p):

    (f1 - f2) / (f2 - f3) = (r13^p - r23^p) / (r23^p - 1),    r13 = h1/h3,  r23 = h2/h3,

solved for p with ``scipy.optimize.brentq`` (for a constant ratio r it reduces to
p = ln((f2 - f1)/(f3 - f2)) / ln r), and the Richardson-extrapolated value is

    f* = f3 + (f3 - f2) / (r23^p - 1)

(Roache 1998, "Verification and Validation in Computational Science and Engineering"; Celik et al.
2008, J. Fluids Eng. 130, 078001, for unequal refinement ratios).
"""
from __future__ import annotations

import math
import re
import time as _time
import warnings
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

# ----------------------------------------------------------------------------- quantities
# name -> (path in summary.json, label, description). Solver units; in the paper scene
# rho_f = ly = u_ref = 1, so these are also reference units (t_ref = ly/u_ref).
QUANTITIES = {
    "u_p": ("particles.0.velocity.0", r"$u_p$", "streamwise particle velocity"),
    "omega_p": ("particles.0.angular_velocity.2", r"$\omega_{p,z}$", "spanwise angular velocity"),
    "F_hx": ("particles.0.force_hydro.0", r"$F_{h,x}$", "streamwise hydrodynamic force"),
    "F_cx": ("particles.0.force_collision.0", r"$F_{c,x}$", "streamwise collision force"),
    "tau_bottom": ("wall_shear_stress_bottom", r"$\tau_{w,bottom}$", "bottom wall shear stress"),
    "tau_top": ("wall_shear_stress_top", r"$\tau_{w,top}$", "top wall shear stress"),
    "u_bulk": ("bulk_velocity", r"$u_b$", "bulk velocity"),
}
# the quantities whose convergence order the pipeline reports by default
CONVERGENCE_QUANTITIES = ("u_p", "omega_p", "F_hx", "F_cx", "tau_bottom", "tau_top", "u_bulk")


def summary_value(summary: dict, path: str):
    """The number at a dotted path of summary.json (``particles.0.velocity.1``); list items by
    index. None when the path does not exist or does not end at a number."""
    node = summary
    for part in path.strip().split("."):
        if isinstance(node, list):
            if not re.fullmatch(r"-?\d+", part):
                return None
            i = int(part)
            if not -len(node) <= i < len(node):
                return None
            node = node[i]
        elif isinstance(node, dict):
            if part not in node:
                return None
            node = node[part]
        else:
            return None
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        return None
    return float(node)


_ABS = re.compile(r"^abs\((.*)\)$")
_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")
_COMPONENT = {"x": "0", "y": "1", "z": "2"}
# where the expression of "name = expression at t_end (...)" ends
_EXPR_END = re.compile(r"\s+(?:at|if|for|in|with|when)\s|[,;]")


def measured_value(summary: dict, quantity: str):
    """Evaluate a validation quantity against a run's outcome (the convention of the validation
    table). ``quantity`` is

    * an expression: a term, or a ratio ``term / term``; a term is a name of :data:`QUANTITIES`
      (``u_p``, ``omega_p``, ``F_hx``, ...) or a path into summary.json, with list items as
      ``.0`` or ``[0]`` and vector components also as ``_x``, ``_y``, ``_z``
      (``particles.0.velocity.1`` = ``particles[0].velocity_y``), optionally in ``abs(...)`` or
      after a ``-``, or a number (but not numbers only);
    * or ``name = expression [at t_end ...]``: the name when it resolves itself, else the
      expression, read up to the first " at ", " if ", "," and the like.

    Returns None ("not measured") when nothing resolves.
    """
    text = " ".join(str(quantity).split())
    candidates = [text]
    if "=" in text:
        name, _, rhs = text.partition("=")
        candidates += [name.strip(), _EXPR_END.split(rhs.strip(), maxsplit=1)[0].strip()]
    else:
        candidates.append(_EXPR_END.split(text, maxsplit=1)[0].strip())
    for cand in candidates:
        v = _expression(summary, cand)
        if v is not None:
            return v
    return None


def _expression(summary, text):
    parts = [p.strip() for p in text.split("/")]
    if len(parts) > 2 or not all(parts):
        return None
    if all(_NUMBER.match(p.lstrip("-").strip()) for p in parts):
        return None  # a number alone is not a measurement
    vals = [_term(summary, p) for p in parts]
    if any(v is None for v in vals):
        return None
    if len(vals) == 2:
        return vals[0] / vals[1] if vals[1] != 0 else None
    return vals[0]


def _term(summary, text):
    text = text.strip()
    sign = 1.0
    if text.startswith("-"):
        sign, text = -1.0, text[1:].strip()
    m = _ABS.match(text)
    if m:
        v = _term(summary, m.group(1))
        return None if v is None else sign * abs(v)
    if _NUMBER.match(text):
        return sign * float(text)
    exact = summary.get(text)  # a top-level name that holds a dot itself ("e_0.1D")
    if isinstance(exact, (int, float)) and not isinstance(exact, bool):
        return sign * float(exact)
    if text in QUANTITIES:
        text = QUANTITIES[text][0]
    path = re.sub(r"\[\s*(-?\d+)\s*\]", r".\1", text)
    v = summary_value(summary, path)
    if v is None:  # vector components as _x, _y, _z
        parts = [re.sub(r"^(.+)_([xyz])$", lambda mm: f"{mm.group(1)}.{_COMPONENT[mm.group(2)]}", q)
                 for q in path.split(".")]
        v = summary_value(summary, ".".join(parts))
    return None if v is None else sign * v


def run_quantities(summary: dict, names=None) -> dict:
    """The study quantities of one run (NaN for a missing one)."""
    out = {}
    for name in names or QUANTITIES:
        v = summary_value(summary, QUANTITIES[name][0])
        out[name] = math.nan if v is None else v
    return out


# ----------------------------------------------------------------------------- convergence
def _ratio_model(p, a, b):
    """(a^p - b^p) / (b^p - 1) for a > b > 1, continuous at p = 0 (limit ln(a/b)/ln b)."""
    la, lb = math.log(a), math.log(b)
    if abs(p) < 1e-10:
        return (la - lb) / lb
    return (math.expm1(p * la) - math.expm1(p * lb)) / math.expm1(p * lb)


def _sorted_levels(h, f):
    h = np.asarray(h, dtype=float)
    f = np.asarray(f, dtype=float)
    if h.shape != f.shape or h.ndim != 1:
        raise ValueError("h and f: one value of f per level h")
    order = np.argsort(-h)  # coarse to fine
    h, f = h[order], f[order]
    if np.any(h <= 0) or np.any(np.diff(h) >= 0):
        raise ValueError(f"h: the level sizes must be positive and distinct (got {h.tolist()})")
    return h, f


P_BRACKET = (-20.0, 20.0)


def observed_order(h, f) -> float:
    """Observed order of convergence p from three levels (any refinement ratios), assuming
    f = f* + C h^p. NaN when the differences change sign (oscillatory convergence) or vanish.
    A negative p means the differences grow under refinement (divergence). The root is sought in
    ``P_BRACKET`` = [-20, 20]; a ratio of differences beyond it returns the bound."""
    h, f = _sorted_levels(h, f)
    if h.size != 3:
        raise ValueError(f"observed_order: three levels needed (got {h.size})")
    d21, d32 = f[0] - f[1], f[1] - f[2]
    if not (np.isfinite(d21) and np.isfinite(d32)) or d21 == 0 or d32 == 0:
        return math.nan
    ratio = d21 / d32
    if ratio <= 0:
        return math.nan
    a, b = h[0] / h[2], h[1] / h[2]
    if math.isclose(a, b * b, rel_tol=1e-12):  # constant ratio: closed form
        return math.log(ratio) / math.log(b)
    lo, hi = P_BRACKET
    g = lambda p: math.log(_ratio_model(p, a, b)) - math.log(ratio)  # noqa: E731
    if g(lo) > 0:
        return lo
    if g(hi) < 0:
        return hi
    from scipy.optimize import brentq

    return float(brentq(g, lo, hi, xtol=1e-13, rtol=1e-12))


@dataclass
class Richardson:
    order: float          # observed order p (NaN: not monotone)
    extrapolated: float   # f* (NaN when p <= 0 or not monotone)
    kind: str             # monotone | oscillatory | divergent | exact | degenerate
    reference: float      # f* when available, else the finest level's value
    gci_fine: float       # grid convergence index of the finest level, 1.25 |f3 - f2| / (r23^p - 1) / |f3|

    def as_dict(self):
        return asdict(self)


def richardson(h, f) -> Richardson:
    """Richardson extrapolation from the three finest levels of ``(h, f)`` (any ratios)."""
    h, f = _sorted_levels(h, f)
    if h.size < 3:
        raise ValueError(f"richardson: at least three levels needed (got {h.size})")
    h, f = h[-3:], f[-3:]
    d21, d32 = f[0] - f[1], f[1] - f[2]
    finest = float(f[2])
    nan = math.nan
    if not np.all(np.isfinite(f)):
        return Richardson(nan, nan, "degenerate", nan, nan)
    if d21 == 0 and d32 == 0:
        return Richardson(nan, finest, "exact", finest, 0.0)
    if d21 == 0 or d32 == 0:
        return Richardson(nan, nan, "degenerate", finest, nan)
    if d21 / d32 < 0:
        return Richardson(nan, nan, "oscillatory", finest, nan)
    p = observed_order(h, f)
    if not p > 0:
        return Richardson(p, nan, "divergent", finest, nan)
    denom = math.expm1(p * math.log(h[1] / h[2]))
    ext = finest + (f[2] - f[1]) / denom
    gci = 1.25 * abs(f[2] - f[1]) / denom / abs(finest) if finest != 0 else nan
    return Richardson(p, float(ext), "monotone", float(ext), gci)


def convergence(levels: pd.DataFrame, h_column: str, quantities) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Convergence study of a table of runs (one row per level).

    Returns ``(errors, orders)``: ``errors`` is ``levels`` with, per quantity q, the columns
    ``q_error`` (f - reference) and ``q_rel_error`` (|f - reference| / |reference|); ``orders`` has
    one row per quantity: observed order, extrapolated value, kind, the reference used for the
    errors (the extrapolated value, or the finest level when the extrapolation is not defined),
    the finest-level GCI and the levels used.
    """
    df = levels.sort_values(h_column, ascending=False).reset_index(drop=True)
    h = df[h_column].to_numpy(float)
    rows = []
    for q in quantities:
        f = df[q].to_numpy(float)
        r = richardson(h, f)
        df[f"{q}_error"] = f - r.reference
        df[f"{q}_rel_error"] = np.abs(f - r.reference) / abs(r.reference) if r.reference else np.nan
        rows.append({"quantity": q, **r.as_dict(), "finest": float(f[-1]),
                     "levels": ", ".join(f"{x:.6g}" for x in h[-3:])})
    return df, pd.DataFrame(rows)


def combined_reference(space_ref: float, time_ref: float, shared: float) -> float:
    """Estimate of the value at h -> 0 and dt -> 0 from a spatial extrapolation (at the CFL of the
    space sweep), a temporal one (at the resolution of the time sweep) and the run both sweeps share
    (that resolution at that CFL), assuming additive errors:
    f(0, 0) = f*_space - (f_shared - f*_time). Falls back to f*_space without a shared run."""
    if not np.isfinite(shared) or not np.isfinite(time_ref):
        return space_ref
    return space_ref - (shared - time_ref)


def pareto_front(cost, error) -> np.ndarray:
    """Mask of the non-dominated points (no other point is at most as costly and at most as wrong,
    and strictly better in one). Points with a non-finite cost or error are never on the front."""
    c = np.asarray(cost, dtype=float)
    e = np.asarray(error, dtype=float)
    ok = np.isfinite(c) & np.isfinite(e)
    front = ok.copy()
    for i in np.flatnonzero(ok):
        better = ok & (c <= c[i]) & (e <= e[i]) & ((c < c[i]) | (e < e[i]))
        if better.any():
            front[i] = False
    return front


# ----------------------------------------------------------------------------- stability
STABLE, UNSTABLE, FAILED = "stable", "unstable", "failed"


def stability_overrides(cells_per_diameter, cfl, density_ratio, inner_fluid,
                        position_in_diameters=(1.0, 1.0, 1.0), gravity=False) -> list[str]:
    """Scene overrides of one stability case: the sphere away from the walls (by default at the
    channel centre of the paper's box) and, by default, no gravity: density ratios <= 1 would
    otherwise make the Shields-number gravity undefined or float the sphere. t_end is long (1000 in
    the scene's time unit): :func:`stability_case` stops after a number of steps."""
    pos = ", ".join(f"{x:g}" for x in position_in_diameters)
    sets = [f"grid.cells_per_diameter={cells_per_diameter:g}", f"time.cfl={cfl:g}",
            f"particles.0.density_ratio={density_ratio:g}", f"ibm.inner_fluid={inner_fluid}",
            f"particles.0.position_in_diameters=[{pos}]",
            "budgets.enabled=false", "output.checkpoint_every=0", "output.snapshots=[]",
            "time.t_end=1000"]
    if not gravity:
        sets.append("gravity={}")
    return sets


def classify(blew_up: bool, velocity, angular_velocity, bound: float, failed: bool = False) -> str:
    """``unstable`` when the run blew up (the solver's check: a non-finite fluid velocity or one
    above limits.max_velocity), when a particle velocity or angular velocity became non-finite, or
    when a particle velocity component exceeds the same bound; ``failed`` for any other error."""
    if failed:
        return FAILED
    u = np.asarray(velocity, dtype=float)
    om = np.asarray(angular_velocity, dtype=float)
    if blew_up or not (np.all(np.isfinite(u)) and np.all(np.isfinite(om))):
        return UNSTABLE
    if u.size and np.max(np.abs(u)) > bound:
        return UNSTABLE
    return STABLE


def stability_case(scene: dict, steps: int, threads: int = 1) -> dict:
    """Run a resolved scene for ``steps`` steps (or to t_end if sooner) and classify it.

    Returns status (stable | unstable | failed), steps and time reached, the largest fluid and
    particle speeds at the end, the message of the blow-up or error, and the wall time."""
    from .simulation import BlowUpError, Simulation

    t0 = _time.perf_counter()
    sim = Simulation(scene, threads=threads)  # bad input propagates: it is not a stability result
    blew_up = failed = False
    message = ""
    t_end = scene["time"]["t_end"]
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            while sim.step_count < steps and sim.time < t_end * (1 - 1e-14):
                sim.step(sim.next_dt())
                p = sim.particles
                if p is not None and not (np.all(np.isfinite(p.u)) and np.all(np.isfinite(p.omega))):
                    break
        except BlowUpError as exc:
            blew_up, message = True, str(exc)
        except (ArithmeticError, ValueError) as exc:
            failed, message = True, f"{type(exc).__name__}: {exc}"
        vmax = float(sim.fluid.statistics()[1])
        p = sim.particles
        u = p.u.copy() if p is not None else np.zeros((0, 3))
        om = p.omega.copy() if p is not None else np.zeros((0, 3))
    bound = float(scene["limits"]["max_velocity"])
    status = classify(blew_up, u, om, bound, failed)
    if status == UNSTABLE and not message:
        finite = np.all(np.isfinite(u)) and np.all(np.isfinite(om))
        message = (f"non-finite particle state at step {sim.step_count}" if not finite
                   else f"particle velocity above limits.max_velocity = {bound:g}")
    speed = float(np.max(np.abs(u))) if u.size else 0.0
    return {"status": status, "steps": sim.step_count, "time": sim.time, "max_velocity": vmax,
            "particle_speed": speed, "message": message,
            "wall_time_s": _time.perf_counter() - t0}


# ----------------------------------------------------------------------------- validation
NOT_MEASURED, PASS, FAIL, NO_TOLERANCE = "not measured", "pass", "fail", "measured"


def validation_rows(scene_name: str, entries: list, summary: dict) -> list[dict]:
    """Measured against published values of one validation scene (its ``validation:`` list)."""
    rows = []
    for e in entries:
        value = float(e["value"])
        tol = e.get("tolerance")
        relative = e.get("relative", True)
        m = measured_value(summary, str(e["quantity"]))
        row = {"scene": scene_name, "quantity": e["quantity"], "published": value,
               "measured": m if m is not None else math.nan, "tolerance": tol,
               "relative": relative, "source": e.get("source", ""), "note": e.get("note", "")}
        if m is None:
            row.update(deviation=math.nan, status=NOT_MEASURED)
        else:
            dev = abs(m - value) / abs(value) if relative and value != 0 else abs(m - value)
            row["deviation"] = dev
            row["status"] = NO_TOLERANCE if tol is None else (PASS if dev <= tol else FAIL)
        rows.append(row)
    return rows
