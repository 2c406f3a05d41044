"""Second-order staggered-grid stencils (numba kernels, one ``prange`` loop over i each).

Names say where the result lives: ``*_u`` on u positions, ``*_v`` on v positions (interior faces
j = 1..ny-1; wall rows are left at zero), ``*_w`` on w positions, ``*_p`` at cell centres.
x and z are periodic; the walls at y = 0, ly carry v = 0 and a ghost value
u_ghost = 2 u_wall - u_first for u and w (``laplacian_*``).

The convective term is the divergence form div(uu) with the usual midpoint interpolations
(Morinishi et al. 1998, "Div." scheme): fluxes telescope, so it conserves momentum exactly and
kinetic energy when the velocity is discretely divergence free.
"""
from __future__ import annotations

import numba as nb
import numpy as np
from numba import prange

from .threads import threaded

_FLAGS = dict(fastmath=False, boundscheck=False)


@threaded(**_FLAGS)
def convection(u, v, w, dx, dy, dz, nu_out, nv_out, nw_out):
    """N(u) = div(u u) on every staggered grid (Eq. 1 convective term)."""
    nx, ny, nz = u.shape
    for i in prange(nx):
        im = i - 1 if i > 0 else nx - 1
        ip = i + 1 if i < nx - 1 else 0
        for j in range(ny):
            for k in range(nz):
                km = k - 1 if k > 0 else nz - 1
                kp = k + 1 if k < nz - 1 else 0
                # ---- x-momentum at u[i, j, k]
                ue = 0.5 * (u[i, j, k] + u[ip, j, k])
                uw = 0.5 * (u[im, j, k] + u[i, j, k])
                fx = (ue * ue - uw * uw) / dx
                fy = 0.0
                if j < ny - 1:
                    fy += 0.25 * (v[im, j + 1, k] + v[i, j + 1, k]) * (u[i, j, k] + u[i, j + 1, k])
                if j > 0:
                    fy -= 0.25 * (v[im, j, k] + v[i, j, k]) * (u[i, j - 1, k] + u[i, j, k])
                fz = 0.25 * ((w[im, j, kp] + w[i, j, kp]) * (u[i, j, k] + u[i, j, kp])
                             - (w[im, j, k] + w[i, j, k]) * (u[i, j, km] + u[i, j, k]))
                nu_out[i, j, k] = fx + fy / dy + fz / dz
                # ---- z-momentum at w[i, j, k]
                fx = 0.25 * ((u[ip, j, km] + u[ip, j, k]) * (w[i, j, k] + w[ip, j, k])
                             - (u[i, j, km] + u[i, j, k]) * (w[im, j, k] + w[i, j, k]))
                fy = 0.0
                if j < ny - 1:
                    fy += 0.25 * (v[i, j + 1, km] + v[i, j + 1, k]) * (w[i, j, k] + w[i, j + 1, k])
                if j > 0:
                    fy -= 0.25 * (v[i, j, km] + v[i, j, k]) * (w[i, j - 1, k] + w[i, j, k])
                wt = 0.5 * (w[i, j, k] + w[i, j, kp])
                wb = 0.5 * (w[i, j, km] + w[i, j, k])
                nw_out[i, j, k] = fx / dx + fy / dy + (wt * wt - wb * wb) / dz
                # ---- y-momentum at v[i, j, k], interior faces only
                if j > 0:
                    fx = 0.25 * ((u[ip, j - 1, k] + u[ip, j, k]) * (v[i, j, k] + v[ip, j, k])
                                 - (u[i, j - 1, k] + u[i, j, k]) * (v[im, j, k] + v[i, j, k]))
                    vn = 0.5 * (v[i, j, k] + v[i, j + 1, k])
                    vs = 0.5 * (v[i, j - 1, k] + v[i, j, k])
                    fz = 0.25 * ((w[i, j - 1, kp] + w[i, j, kp]) * (v[i, j, k] + v[i, j, kp])
                                 - (w[i, j - 1, k] + w[i, j, k]) * (v[i, j, km] + v[i, j, k]))
                    nv_out[i, j, k] = fx / dx + (vn * vn - vs * vs) / dy + fz / dz
        for k in range(nz):
            nv_out[i, 0, k] = 0.0
            nv_out[i, ny, k] = 0.0


@nb.njit(cache=True, inline="always")
def _lap_c(a, i, j, k, im, ip, km, kp, ny, g_lo, g_hi, idx2, idy2, idz2):
    """Laplacian of a y-cell-centred field with ghost values g_lo (j = -1) and g_hi (j = ny)."""
    c = a[i, j, k]
    below = a[i, j - 1, k] if j > 0 else g_lo
    above = a[i, j + 1, k] if j < ny - 1 else g_hi
    return ((a[ip, j, k] - 2.0 * c + a[im, j, k]) * idx2
            + (above - 2.0 * c + below) * idy2
            + (a[i, j, kp] - 2.0 * c + a[i, j, km]) * idz2)


@threaded(**_FLAGS)
def predictor_uw(a, p, n_new, n_old, wall_lo, wall_hi, axis, dx, dy, dz,
                 c_visc, c_pres, c_new, c_old, force, out):
    """Explicit RK3 predictor for u (axis 0) or w (axis 2) (docs/methods.md §3, step 1):

    out = a + c_visc L a - c_pres G p - c_new N - c_old N_old + force,
    with c_visc = 2 alpha dt nu, c_pres = 2 alpha dt / rho, c_new = gamma dt, c_old = zeta dt,
    force = 2 alpha dt f_b (the component of this field). The wall ghost is 2 a_wall - a_first.
    """
    nx, ny, nz = a.shape
    idx2, idy2, idz2 = 1.0 / dx ** 2, 1.0 / dy ** 2, 1.0 / dz ** 2
    for i in prange(nx):
        im = i - 1 if i > 0 else nx - 1
        ip = i + 1 if i < nx - 1 else 0
        for j in range(ny):
            for k in range(nz):
                km = k - 1 if k > 0 else nz - 1
                kp = k + 1 if k < nz - 1 else 0
                g_lo = 2.0 * wall_lo - a[i, 0, k]
                g_hi = 2.0 * wall_hi - a[i, ny - 1, k]
                lap = _lap_c(a, i, j, k, im, ip, km, kp, ny, g_lo, g_hi, idx2, idy2, idz2)
                if axis == 0:
                    gp = (p[i, j, k] - p[im, j, k]) / dx
                else:
                    gp = (p[i, j, k] - p[i, j, km]) / dz
                out[i, j, k] = (a[i, j, k] + c_visc * lap - c_pres * gp
                                - c_new * n_new[i, j, k] - c_old * n_old[i, j, k] + force)


@threaded(**_FLAGS)
def predictor_v(v, p, n_new, n_old, dx, dy, dz, c_visc, c_pres, c_new, c_old, force, out):
    """Explicit RK3 predictor for v on the interior faces (see ``predictor_uw``)."""
    nx, nyp, nz = v.shape
    ny = nyp - 1
    idx2, idy2, idz2 = 1.0 / dx ** 2, 1.0 / dy ** 2, 1.0 / dz ** 2
    for i in prange(nx):
        im = i - 1 if i > 0 else nx - 1
        ip = i + 1 if i < nx - 1 else 0
        for k in range(nz):
            out[i, 0, k] = 0.0
            out[i, ny, k] = 0.0
        for j in range(1, ny):
            for k in range(nz):
                km = k - 1 if k > 0 else nz - 1
                kp = k + 1 if k < nz - 1 else 0
                c = v[i, j, k]
                lap = ((v[ip, j, k] - 2.0 * c + v[im, j, k]) * idx2
                       + (v[i, j + 1, k] - 2.0 * c + v[i, j - 1, k]) * idy2
                       + (v[i, j, kp] - 2.0 * c + v[i, j, km]) * idz2)
                gp = (p[i, j, k] - p[i, j - 1, k]) / dy
                out[i, j, k] = (c + c_visc * lap - c_pres * gp
                                - c_new * n_new[i, j, k] - c_old * n_old[i, j, k] + force)


@threaded(**_FLAGS)
def divergence_p(u, v, w, dx, dy, dz, scale, out):
    """out = scale * div(u) at the cell centres."""
    nx, ny, nz = u.shape
    for i in prange(nx):
        ip = i + 1 if i < nx - 1 else 0
        for j in range(ny):
            for k in range(nz):
                kp = k + 1 if k < nz - 1 else 0
                out[i, j, k] = scale * ((u[ip, j, k] - u[i, j, k]) / dx
                                        + (v[i, j + 1, k] - v[i, j, k]) / dy
                                        + (w[i, j, kp] - w[i, j, k]) / dz)


@threaded(**_FLAGS)
def project(u, v, w, p, phi, dx, dy, dz, c):
    """u -= c G phi on every staggered grid (v only on interior faces); p += phi (docs/methods.md §3, step 4)."""
    nx, ny, nz = u.shape
    for i in prange(nx):
        im = i - 1 if i > 0 else nx - 1
        for j in range(ny):
            for k in range(nz):
                km = k - 1 if k > 0 else nz - 1
                f = phi[i, j, k]
                u[i, j, k] -= c * (f - phi[im, j, k]) / dx
                w[i, j, k] -= c * (f - phi[i, j, km]) / dz
                if j > 0:
                    v[i, j, k] -= c * (f - phi[i, j - 1, k]) / dy
                p[i, j, k] += f


@threaded(**_FLAGS)
def flow_statistics(u, v, w, dx, dy, dz):
    """(max |div u|, max |u_i|, CFL rate max_cells sum_i max|u_i|/dx_i, all finite?) in one pass."""
    nx, ny, nz = u.shape
    part = np.zeros((nx, 4))
    for i in prange(nx):
        ip = i + 1 if i < nx - 1 else 0
        div_max = 0.0
        vel_max = 0.0
        rate_max = 0.0
        bad = 0.0
        for j in range(ny):
            for k in range(nz):
                kp = k + 1 if k < nz - 1 else 0
                a, b = u[i, j, k], u[ip, j, k]
                c, d = v[i, j, k], v[i, j + 1, k]
                e, f = w[i, j, k], w[i, j, kp]
                if not (np.isfinite(a) and np.isfinite(c) and np.isfinite(e)):
                    bad = 1.0
                div_max = max(div_max, abs((b - a) / dx + (d - c) / dy + (f - e) / dz))
                ua = max(abs(a), abs(b))
                va = max(abs(c), abs(d))
                wa = max(abs(e), abs(f))
                vel_max = max(vel_max, ua, va, wa)
                rate_max = max(rate_max, ua / dx + va / dy + wa / dz)
        part[i, 0] = div_max
        part[i, 1] = vel_max
        part[i, 2] = rate_max
        part[i, 3] = bad
    div_max = 0.0
    vel_max = 0.0
    rate_max = 0.0
    finite = True
    for i in range(nx):
        div_max = max(div_max, part[i, 0])
        vel_max = max(vel_max, part[i, 1])
        rate_max = max(rate_max, part[i, 2])
        if part[i, 3] > 0.0:
            finite = False
    return div_max, vel_max, rate_max, finite


@nb.njit(cache=True)
def plane_mean_u(a):
    """<a>(j): x-z plane average of a field of shape (nx, n, nz)."""
    nx, n, nz = a.shape
    out = np.zeros(n)
    for i in range(nx):
        for j in range(n):
            s = 0.0
            for k in range(nz):
                s += a[i, j, k]
            out[j] += s
    return out / (nx * nz)


@nb.njit(cache=True)
def plane_mean_dudy(u, wall_lo, wall_hi, dy):
    """<du/dy> at the y-faces j = 0..ny (walls through the ghost value 2 u_wall - u_first)."""
    nx, ny, nz = u.shape
    out = np.zeros(ny + 1)
    for i in range(nx):
        for k in range(nz):
            out[0] += 2.0 * (u[i, 0, k] - wall_lo) / dy
            out[ny] += 2.0 * (wall_hi - u[i, ny - 1, k]) / dy
            for j in range(1, ny):
                out[j] += (u[i, j, k] - u[i, j - 1, k]) / dy
    return out / (nx * nz)


@nb.njit(cache=True)
def plane_mean_uv(u, v):
    """<u v> at the y-faces j = 0..ny as the convective term uses it: (v interpolated to x) times
    (u interpolated to y); zero on the walls."""
    nx, ny, nz = u.shape
    out = np.zeros(ny + 1)
    for i in range(nx):
        im = i - 1 if i > 0 else nx - 1
        for j in range(1, ny):
            s = 0.0
            for k in range(nz):
                s += 0.25 * (v[im, j, k] + v[i, j, k]) * (u[i, j - 1, k] + u[i, j, k])
            out[j] += s
    return out / (nx * nz)


def kinetic_energy(u, v, w) -> float:
    """Sum of u_i^2 / 2 over all velocity unknowns (times the cell volume gives the energy)."""
    return 0.5 * (float(np.sum(u * u)) + float(np.sum(v * v)) + float(np.sum(w * w)))


@nb.njit(cache=True)
def edge_fluxes_phi(u, v, wall_lo, wall_hi, dx, dy, alpha, i0, j0, k0, visc, conv):
    """visc[j] += sum phi (du/dy + dv/dx), conv[j] += sum phi (v^x u^y) over the x-y edges of the
    box (alpha: phi on the edges, box origin (i0, j0, k0); x and z wrapped)."""
    nx, ny, nz = u.shape
    bx, by, bz = alpha.shape
    for a in range(bx):
        i = (i0 + a) % nx
        im = i - 1 if i > 0 else nx - 1
        for b in range(by):
            j = j0 + b
            if j < 0 or j > ny:
                continue
            for c in range(bz):
                ph = alpha[a, b, c]
                if ph == 0.0:
                    continue
                k = (k0 + c) % nz
                if j == 0:
                    dudy = 2.0 * (u[i, 0, k] - wall_lo) / dy
                    below = 2.0 * wall_lo - u[i, 0, k]
                    above = u[i, 0, k]
                elif j == ny:
                    dudy = 2.0 * (wall_hi - u[i, ny - 1, k]) / dy
                    below = u[i, ny - 1, k]
                    above = 2.0 * wall_hi - u[i, ny - 1, k]
                else:
                    dudy = (u[i, j, k] - u[i, j - 1, k]) / dy
                    below = u[i, j - 1, k]
                    above = u[i, j, k]
                dvdx = (v[i, j, k] - v[im, j, k]) / dx
                visc[j] += ph * (dudy + dvdx)
                conv[j] += ph * 0.25 * (v[im, j, k] + v[i, j, k]) * (below + above)


@nb.njit(cache=True)
def edge_fluxes_phi_all(u, v, wall_lo, wall_hi, dx, dy, alpha, lo, visc, conv):
    """``edge_fluxes_phi`` of every particle p (alpha[p] on the box at lo[p], zero-padded: the
    zeros are skipped, so the sums are those of one call per particle)."""
    for p in range(alpha.shape[0]):
        edge_fluxes_phi(u, v, wall_lo, wall_hi, dx, dy, alpha[p], lo[p, 0], lo[p, 1], lo[p, 2],
                        visc, conv)
