"""The regularised delta kernel of Roma, Peskin & Berger [RPB99] (docs/methods.md §4): its value,
its 3-point support on a staggered lattice and its antiderivative (for coarse-graining)."""
from __future__ import annotations

import math

import numba as nb
import numpy as np

@nb.njit(cache=True, inline="always")
def roma(r):
    """The 3-point kernel phi(r) of Roma, Peskin & Berger (1999)."""
    a = abs(r)
    if a <= 0.5:
        return (1.0 + math.sqrt(1.0 - 3.0 * a * a)) / 3.0
    if a <= 1.5:
        b = 1.0 - a
        return (5.0 - 3.0 * a - math.sqrt(max(0.0, 1.0 - 3.0 * b * b))) / 6.0
    return 0.0


@nb.njit(cache=True, inline="always")
def support(xm, o, h):
    """First index of the 3-point support of coordinate xm on a lattice (i + o) h, and weights:
    roma(1 + d), roma(d), roma(1 - d) with d = s - (i0 + 1) in [-1/2, 1/2], whose three branches
    share the root sqrt(1 - 3 d^2)."""
    s = xm / h - o
    i0 = int(math.floor(s + 0.5)) - 1
    d = s - (i0 + 1)
    root = math.sqrt(max(0.0, 1.0 - 3.0 * d * d))
    return i0, (2.0 - 3.0 * d - root) / 6.0, (1.0 + root) / 3.0, (2.0 + 3.0 * d - root) / 6.0


SQRT3 = math.sqrt(3.0)


def _s(t):
    """Antiderivative of sqrt(1 - 3 t^2)."""
    return 0.5 * t * np.sqrt(np.maximum(0.0, 1.0 - 3.0 * t * t)) + np.arcsin(SQRT3 * t) / (2 * SQRT3)


def roma_cdf(r):
    """Phi(r) = int_{-3/2}^{r} phi(s) ds of the [RPB99] kernel (analytic), vectorised."""
    r = np.asarray(r, dtype=float)
    a = np.minimum(np.abs(r), 1.5)
    inner = (a + _s(np.minimum(a, 0.5))) / 3.0          # int_0^min(a, 1/2)
    g_half = (0.5 + _s(0.5)) / 3.0
    b = np.maximum(a, 0.5)
    outer = (5 * (b - 0.5) - 1.5 * (b * b - 0.25) - (_s(0.5) - _s(1.0 - b))) / 6.0
    g = np.where(a <= 0.5, inner, g_half + outer)       # int_0^a phi
    return np.where(r >= 0, 0.5 + g, 0.5 - g)

