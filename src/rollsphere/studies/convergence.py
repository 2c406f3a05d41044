"""Convergence studies (docs/methods.md §9): observed order, Richardson extrapolation, the
combined space-time reference and the run-time-against-error (Pareto) front.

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
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd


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
# below this observed order the extrapolation multiplies the last difference by more than
# 1/(1.5^0.5 - 1) = 4.4 (at a ratio of 1.5): no order of the method is that low, so the levels are
# not in the asymptotic range and f* is not a reference for the errors (the finest level is)
P_MIN_REFERENCE = 0.5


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
    reference: float      # f* when available and p >= P_MIN_REFERENCE, else the finest level's value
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
    ref = float(ext) if p >= P_MIN_REFERENCE else finest
    return Richardson(p, float(ext), "monotone", ref, gci)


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


# the kinds of :func:`richardson` that are not a monotone convergence (no order, no f*)
NON_MONOTONE = ("oscillatory", "divergent", "degenerate")


def non_monotone_text(sweep: str, orders: pd.DataFrame, finest: str | None = None) -> str:
    """One sentence naming the quantities of a convergence table (``orders`` of
    :func:`convergence`) that do not converge monotonically over its three finest levels, with
    their kind: "Sweep space: 2 of 9 quantities do not converge monotonically over the three
    finest levels (D_p/h = 24, 32, 48): omega_p (oscillatory), tau_bottom (divergent)."
    ``finest`` describes those levels (default: the table's ``levels`` column, the level sizes)."""
    bad = orders[orders["kind"].isin(NON_MONOTONE)]
    if finest is None and len(orders):
        finest = f"h = {orders['levels'].iloc[0]}"
    where = f" over the three finest levels ({finest})" if finest else ""
    if not len(bad):
        return f"Sweep {sweep}: every quantity converges monotonically{where}."
    names = ", ".join(f"{q} ({k})" for q, k in zip(bad["quantity"], bad["kind"]))
    return (f"Sweep {sweep}: {len(bad)} of {len(orders)} quantities do not converge monotonically"
            f"{where}: {names}.")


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


# ----------------------------------------------------------------------------- validation


