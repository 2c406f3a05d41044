"""Geometry of spheres on the staggered grid (docs/methods.md §4, §7): the staggered offsets, the
box a sphere covers, the 8-corner volume-fraction rule of [KF12] on cells, on the x-y edges and
on the wall faces where the budgets' fluxes live, the inner integrals of a velocity field over
the spheres and the periodic minimum image.

Staggered positions: component c of the velocity at index (i, j, k) lies at
((i + o_x) h, (j + o_y) h, (k + o_z) h) with the offsets ``OFFSETS[c]``.
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

OFFSETS = np.array([[0.0, 0.5, 0.5],   # u
                    [0.5, 0.0, 0.5],   # v
                    [0.5, 0.5, 0.0]])  # w
EDGE_XY = np.array([0.0, 0.0, 0.5])  # (i dx, j dy, (k + 1/2) dz): where the u-flux through y-faces lives


@nb.njit(cache=True, inline="always")
def min_image(d, length):
    """d folded to the nearest periodic image, |d| <= length/2 (round half to even)."""
    return d - length * np.rint(d / length)


@nb.njit(cache=True)
def _corner_distances(offset, centre, radius, h, i0, j0, k0, d):
    """d = |x - x_p|/R - 1 on the corner lattice (i + o - 1/2) h of the box starting at cell
    (i0, j0, k0), d.shape = box + 1. A cell with corners of both signs has all its corners within
    its diagonal sqrt(3) h of the surface, so only corners in that band need the distance; the
    others only need its sign (+-1)."""
    bx, by, bz = d.shape
    ox, oy, oz = offset[0], offset[1], offset[2]
    band = math.sqrt(3.0) * h
    r_in2 = max(radius - band, 0.0) ** 2
    r_out2 = (radius + band) ** 2
    for a in range(bx):
        x = (i0 + a + ox - 0.5) * h - centre[0]
        for b in range(by):
            y = (j0 + b + oy - 0.5) * h - centre[1]
            for c in range(bz):
                z = (k0 + c + oz - 0.5) * h - centre[2]
                q = x * x + y * y + z * z
                if q <= r_in2:
                    d[a, b, c] = -1.0
                elif q >= r_out2:
                    d[a, b, c] = 1.0
                else:
                    d[a, b, c] = math.sqrt(q) / radius - 1.0


@nb.njit(cache=True, inline="always")
def _corner_rule(d, a, b, c):
    """alpha = sum_m max(-d_m, 0) / sum_m |d_m| over the 8 corners of cell (a, b, c) [KF12]."""
    num = 0.0
    den = 0.0
    for da in range(2):
        for db in range(2):
            for dc in range(2):
                v = d[a + da, b + db, c + dc]
                den += abs(v)
                if v < 0.0:
                    num -= v
    return num / den if den > 0.0 else 0.0


@nb.njit(cache=True)
def volume_fraction_box(offset, centre, radius, h, i0, j0, k0, out):
    """Volume fractions alpha of one sphere for the cells centred at ((i + o_x) h, (j + o_y) h,
    (k + o_z) h) in the box starting at (i0, j0, k0) with out.shape cells (indices may run outside
    [0, n) in x and z; the caller wraps): the 8-corner rule of ``_corner_rule``."""
    bx, by, bz = out.shape
    d = np.empty((bx + 1, by + 1, bz + 1))
    _corner_distances(offset, centre, radius, h, i0, j0, k0, d)
    for a in range(bx):
        for b in range(by):
            for c in range(bz):
                out[a, b, c] = _corner_rule(d, a, b, c)


@nb.njit(cache=True)
def particle_box(centre, r, h, offset):
    """(i0, j0, k0, size): the first cell and the edge, in cells, of the box that covers a sphere
    on the lattice (i + offset) h with one cell to spare on each side."""
    return (int(math.floor((centre[0] - r) / h - offset[0])) - 1,
            int(math.floor((centre[1] - r) / h - offset[1])) - 1,
            int(math.floor((centre[2] - r) / h - offset[2])) - 1,
            int(math.ceil(2.0 * r / h)) + 3)


@nb.njit(cache=True)
def inner_integrals(fields, x, radius, h, out_lin, out_ang, out_rows):
    """out_lin[p, c] = sum alpha u_c h^3 and out_ang[p] = sum alpha r x (e_c u_c) h^3 over the
    particle box of each sphere p and component c, with alpha the 8-corner volume fraction
    (``volume_fraction_box``) and r the position relative to the centre (unwrapped). A cell whose
    centre is farther than half its diagonal from the surface has all corners on one side, so
    alpha is 0 or 1 there and only the cells of that band need the 8-corner rule. With
    out_rows of shape (n_p, C, ny) (C = 0: none), out_rows[p, c, j] = the part of out_lin[p, c]
    (c < C) in cell row j, the v points of face j (and of the top wall face) counted in row j
    (the particle-phase stress of ``analysis/mixture.py``)."""
    n_rows = out_rows.shape[1]
    last_row = out_rows.shape[2] - 1
    h3 = h * h * h
    half_diag = 0.5 * math.sqrt(3.0) * h
    for p in range(x.shape[0]):
        r = radius[p]
        r_in2 = max(r - half_diag, 0.0) ** 2
        r_out2 = (r + half_diag) ** 2
        size = particle_box(x[p], r, h, OFFSETS[0])[3]
        d = np.empty((size + 1, size + 1, size + 1))
        for comp in range(3):
            field = fields[comp]
            nx, nyc, nz = field.shape
            ox, oy, oz = OFFSETS[comp, 0], OFFSETS[comp, 1], OFFSETS[comp, 2]
            i0, j0, k0, _ = particle_box(x[p], r, h, OFFSETS[comp])
            _corner_distances(OFFSETS[comp], x[p], r, h, i0, j0, k0, d)
            s = 0.0
            t0 = 0.0
            t1 = 0.0
            t2 = 0.0
            for a in range(size):
                i = (i0 + a) % nx
                rx = (i0 + a + ox) * h - x[p, 0]
                for b in range(size):
                    j = j0 + b
                    if j < 0 or j >= nyc:
                        continue
                    ry = (j + oy) * h - x[p, 1]
                    rest = r_out2 - rx * rx - ry * ry
                    if rest <= 0.0:
                        continue
                    # the cells of this row that can reach the sphere (one to spare each side)
                    half = math.sqrt(rest) / h
                    zc = x[p, 2] / h - k0 - oz
                    c_lo = max(int(math.floor(zc - half)) - 1, 0)
                    c_hi = min(int(math.ceil(zc + half)) + 2, size)
                    s_row = s
                    for c in range(c_lo, c_hi):
                        rz = (k0 + c + oz) * h - x[p, 2]
                        q = rx * rx + ry * ry + rz * rz
                        if q >= r_out2:
                            continue
                        al = 1.0 if q <= r_in2 else _corner_rule(d, a, b, c)
                        if al == 0.0:
                            continue
                        k = k0 + c
                        if k < 0 or k >= nz:
                            k %= nz
                        val = al * field[i, j, k]
                        s += val
                        if comp == 0:  # r x (e_comp val)
                            t1 += rz * val
                            t2 -= ry * val
                        elif comp == 1:
                            t0 -= rz * val
                            t2 += rx * val
                        else:
                            t0 += ry * val
                            t1 -= rx * val
                    if comp < n_rows:
                        out_rows[p, comp, min(j, last_row)] += (s - s_row) * h3
            out_lin[p, comp] += s * h3
            out_ang[p, 0] += t0 * h3
            out_ang[p, 1] += t1 * h3
            out_ang[p, 2] += t2 * h3


def volume_fraction(centre, r, h, offset):
    """(box origin (i0, j0, k0), alpha on the box) of one sphere for the cells centred at the
    lattice (i + offset) h (the box of ``particle_box``)."""
    centre = np.ascontiguousarray(centre, dtype=float)
    offset = np.ascontiguousarray(offset, dtype=float)
    i0, j0, k0, size = particle_box(centre, r, h, offset)
    lo = np.array([i0, j0, k0], dtype=np.int64)
    alpha = np.zeros((size, size, size))
    volume_fraction_box(offset, centre, r, h, lo[0], lo[1], lo[2], alpha)
    return lo, alpha


def edge_fraction(centre, r, h, ny):
    """phi of one sphere at the x-y edges (i h, j h, (k + 1/2) h) where the budgets' u-fluxes
    through the y-faces live: (box origin, phi on the box). Inside the channel it is the
    8-corner rule of docs/methods.md §4 on the edge's dual cell. On the wall rows (j = 0 and ny) that cell
    lies half outside the fluid, so there phi is the part of the wall face the sphere covers: the
    same rule on the 4 corners of the dual face in the wall plane (zero unless the sphere cuts
    the wall; for the paper's resting sphere, overlap 3e-4 D, a few small values)."""
    centre = np.ascontiguousarray(centre, dtype=float)
    i0, j0, k0, size = particle_box(centre, r, h, EDGE_XY)
    alpha = np.zeros((size, size, size))
    _edge_fraction_box(centre, r, h, ny, i0, j0, k0, alpha)
    return np.array([i0, j0, k0], dtype=np.int64), alpha


def edge_box_size(radius, h) -> int:
    """The edge of the largest box of ``edge_fraction`` over spheres of these radii."""
    return int(math.ceil(2.0 * float(np.max(radius)) / h)) + 3 if np.size(radius) else 0


@nb.njit(cache=True)
def edge_fractions(x, radius, h, ny, lo, alpha):
    """``edge_fraction`` of every sphere at once: lo[p] its box origin, alpha[p] its phi on the
    box, zero-padded to alpha.shape[1:] (``edge_box_size``)."""
    for p in range(x.shape[0]):
        i0, j0, k0, size = particle_box(x[p], radius[p], h, EDGE_XY)
        lo[p, 0], lo[p, 1], lo[p, 2] = i0, j0, k0
        alpha[p] = 0.0
        _edge_fraction_box(x[p], radius[p], h, ny, i0, j0, k0, alpha[p, :size, :size, :size])


@nb.njit(cache=True)
def _edge_fraction_box(centre, r, h, ny, i0, j0, k0, out):
    """phi of one sphere at the x-y edges of the box at (i0, j0, k0) (``edge_fraction``)."""
    volume_fraction_box(EDGE_XY, centre, r, h, i0, j0, k0, out)
    for b in range(out.shape[1]):
        j = j0 + b
        if j == 0 or j == ny:
            wall_face_fraction(centre, r, h, j * h, i0, k0, out[:, b, :])


@nb.njit(cache=True)
def wall_face_fraction(centre, r, h, y, i0, k0, out):
    """out[a, c] = sum_m max(-d_m, 0) / sum_m |d_m| over the corners ((i0 + a -/+ 1/2) h, y,
    (k0 + c + 1/2 -/+ 1/2) h) of the edge's dual face in the plane y, d = |x - x_p|/R - 1."""
    bx, bz = out.shape
    yy = y - centre[1]
    for a in range(bx):
        for c in range(bz):
            num = 0.0
            den = 0.0
            for da in range(2):
                x = (i0 + a + da - 0.5) * h - centre[0]
                for dc in range(2):
                    z = (k0 + c + dc) * h - centre[2]
                    v = math.sqrt(x * x + yy * yy + z * z) / r - 1.0
                    den += abs(v)
                    if v < 0.0:
                        num -= v
            out[a, c] = num / den if den > 0.0 else 0.0


def outer_mean_u(fields, x, radius, grid):
    """x velocity averaged over the fluid outside the spheres: the total x momentum minus the
    inner integrals, over the box volume minus the sphere volumes (the reference velocity of a
    sphere settling in a periodic box). ``fields`` u, v, w; x (n, 3); radius (n,); ``grid`` a Grid or
    the grid of a run file."""
    radius = np.asarray(radius, dtype=float)
    lin = np.zeros((len(radius), 3))
    ang = np.zeros((len(radius), 3))
    inner_integrals(fields, np.ascontiguousarray(x, dtype=float), radius, grid.dx, lin, ang,
                    np.zeros((len(radius), 0, 0)))
    volumes = 4.0 / 3.0 * math.pi * radius ** 3
    return ((fields[0].sum() * (grid.dx * grid.dy * grid.dz) - lin[:, 0].sum())
            / (grid.lx * grid.ly * grid.lz - volumes.sum()))
