"""Time integration of the particles with collisions (docs/methods.md §5): equal sub-steps of a
predictor-corrector (Heun) with the external force frozen over each RK3 span, the records merged
and the forces evaluated twice per sub-step, the springs advanced after it."""
from __future__ import annotations

import numba
import numpy as np

from ...discrete.grid import wrap
from .contact import _advance, _evaluate
from .search import _candidates, _merge, listed_candidates, pair_list

# the skin of the pair list of a span, in units of the smallest radius: the list is rebuilt when a
# particle has moved more than half of it since (Verlet); every pair within reach is in it
SKIN = 0.1


@numba.njit(cache=True)
def _heun_predict(delta, x, u, omega, F_ext, T_ext, F0, T0, inv_m, inv_i, free):
    n = x.shape[0]
    x1 = x.copy()
    u1 = u.copy()
    w1 = omega.copy()
    for i in range(n):
        if not free[i]:
            continue
        for d in range(3):
            u1[i, d] = u[i, d] + delta * inv_m[i] * (F_ext[i, d] + F0[i, d])
            w1[i, d] = omega[i, d] + delta * inv_i[i] * (T_ext[i, d] + T0[i, d])
            x1[i, d] = x[i, d] + 0.5 * delta * (u[i, d] + u1[i, d])
    return x1, u1, w1


@numba.njit(cache=True)
def _heun_correct(delta, x, u, omega, F_ext, T_ext, F0, T0, F1, T1, inv_m, inv_i, free, lx, lz,
                  acc_f, acc_t):
    """Corrector; adds delta (F0 + F1)/2 (and torques) to the accumulators, wraps x and z."""
    n = x.shape[0]
    x2 = x.copy()
    u2 = u.copy()
    w2 = omega.copy()
    for i in range(n):
        for d in range(3):
            fa = 0.5 * (F0[i, d] + F1[i, d])
            ta = 0.5 * (T0[i, d] + T1[i, d])
            acc_f[i, d] += delta * fa
            acc_t[i, d] += delta * ta
            if free[i]:
                u2[i, d] = u[i, d] + delta * inv_m[i] * (F_ext[i, d] + fa)
                w2[i, d] = omega[i, d] + delta * inv_i[i] * (T_ext[i, d] + ta)
                x2[i, d] = x[i, d] + 0.5 * delta * (u[i, d] + u2[i, d])
        if free[i]:
            x2[i, 0] = wrap(x2[i, 0], lx)
            x2[i, 2] = wrap(x2[i, 2], lz)
    return x2, u2, w2


@numba.njit(cache=True)
def _forces(t, dt, x, u, omega, radius, mass, free, u_crit, k_grav, rho, lx, ly, lz, wall_vel, prm,
            rec_f, rec_i, reach, pair_search):
    """Records merged with the candidates within reach, then the collision force and torque and
    the normal, tangential and lubrication parts and the walls' parts at (x, u, omega) and time
    t."""
    cand = _candidates(x, radius, free, lx, ly, lz, reach, pair_search)
    return _forces_of(t, dt, x, u, omega, radius, mass, free, u_crit, k_grav, rho, lx, ly, lz,
                      wall_vel, prm, rec_f, rec_i, cand)


@numba.njit(cache=True)
def _forces_of(t, dt, x, u, omega, radius, mass, free, u_crit, k_grav, rho, lx, ly, lz, wall_vel,
               prm, rec_f, rec_i, cand):
    """:func:`_forces` with the candidates given (sorted by record key)."""
    n = x.shape[0]
    rec_f, rec_i = _merge(rec_f, rec_i, cand, n)
    F = np.empty((n, 3))
    T = np.empty((n, 3))
    Fn = np.empty((n, 3))
    Ft = np.empty((n, 3))
    Fl = np.empty((n, 3))
    Fw = np.empty((n, 6))
    _evaluate(t, dt, x, u, omega, radius, mass, free, u_crit, k_grav, rho, lx, ly, lz, wall_vel,
              prm, rec_f, rec_i, F, T, Fn, Ft, Fl, Fw)
    return rec_f, rec_i, F, T, Fn, Ft, Fl, Fw


@numba.njit(cache=True)
def _moved(x, x_ref, lx, lz):
    """The largest displacement of a particle from x_ref (minimum image in x and z)."""
    most = 0.0
    for i in range(x.shape[0]):
        dx = x[i, 0] - x_ref[i, 0]
        dx -= lx * round(dx / lx)
        dy = x[i, 1] - x_ref[i, 1]
        dz = x[i, 2] - x_ref[i, 2]
        dz -= lz * round(dz / lz)
        most = max(most, dx * dx + dy * dy + dz * dz)
    return most ** 0.5


@numba.njit(cache=True)
def _listed(x, x_ref, pairs, skin, radius, free, lx, ly, lz, reach, pair_search):
    """The candidates at x from the pair list, rebuilt (and x_ref moved to x) when a particle has
    moved more than half the skin since x_ref; returns (candidates, pairs, x_ref, 1 if rebuilt
    else 0)."""
    rebuilt = 0
    if pair_search is not None and _moved(x, x_ref, lx, lz) > 0.5 * skin:
        pairs = pair_list(x, radius, free, lx, ly, lz, reach + skin)
        x_ref = x.copy()
        rebuilt = 1
    return listed_candidates(x, radius, free, ly, reach, pairs, pair_search), pairs, x_ref, rebuilt


@numba.njit(cache=True)
def _integrate(t, dt, span, n_sub, x, u, omega, F_ext, T_ext, inv_m, inv_i, moving, radius, mass,
               free, u_crit, k_grav, rho, lx, ly, lz, wall_vel, prm, rec_f, rec_i, reach,
               pair_search):
    """The sub-step loop of :func:`integrate` (Heun, springs, wrap; ``moving`` the particles it
    advances, ``free`` the model's); returns x, u, omega, the accumulated
    sum(delta (F_c0 + F_c1)/2) of the force, the torque and the normal, tangential and lubrication
    parts and the bottom and the top wall's parts, the records, and the pair searches it did
    (cell-list builds of the pair list). Its pair list is searched at entry."""
    out = _integrate_listed(t, dt, span, n_sub, x, u, omega, F_ext, T_ext, inv_m, inv_i, moving,
                            radius, mass, free, u_crit, k_grav, rho, lx, ly, lz, wall_vel, prm,
                            rec_f, rec_i, reach, pair_search, np.zeros((0, 2), dtype=np.int64), x,
                            True)
    return out[:13]


@numba.njit(cache=True)
def _integrate_listed(t, dt, span, n_sub, x, u, omega, F_ext, T_ext, inv_m, inv_i, moving, radius,
                      mass, free, u_crit, k_grav, rho, lx, ly, lz, wall_vel, prm, rec_f, rec_i,
                      reach, pair_search, pairs, x_ref, fresh):
    """:func:`_integrate` with the pair list (``pairs`` within reach + skin of the positions
    ``x_ref``) handed in and returned after the results (pairs, x_ref), so that a caller that
    integrates span after span keeps one list (``fresh``: search it at entry). The forces are
    those of a fresh list (every pair within reach is listed either way)."""
    n = x.shape[0]
    delta = span / n_sub
    acc_f = np.zeros((n, 3))
    acc_t = np.zeros((n, 3))
    acc_n = np.zeros((n, 3))
    acc_s = np.zeros((n, 3))
    acc_l = np.zeros((n, 3))
    acc_b = np.zeros((n, 3))
    acc_w = np.zeros((n, 3))
    # the pairs within reach + skin, searched once and again only when a particle has moved more
    # than half the skin: every pair within reach is listed, so the forces are those of a search
    # at every evaluation (the extra pairs' records carry no force and are dropped by _advance)
    skin = SKIN * radius.min()
    searches = 0
    if pair_search is not None and fresh:
        pairs = pair_list(x, radius, free, lx, ly, lz, reach + skin)
        x_ref = x.copy()
        searches = 1
    for i in range(n_sub):
        ti = t + i * delta
        cand, pairs, x_ref, rebuilt = _listed(x, x_ref, pairs, skin, radius, free, lx, ly, lz,
                                              reach, pair_search)
        searches += rebuilt
        rec_f, rec_i, F0, T0, n0, s0, l0, fw0 = _forces_of(ti, dt, x, u, omega, radius, mass, free,
                                                      u_crit, k_grav, rho, lx, ly, lz, wall_vel,
                                                      prm, rec_f, rec_i, cand)
        x1, u1, w1 = _heun_predict(delta, x, u, omega, F_ext, T_ext, F0, T0, inv_m, inv_i, moving)
        cand, pairs, x_ref, rebuilt = _listed(x1, x_ref, pairs, skin, radius, free, lx, ly, lz,
                                              reach, pair_search)
        searches += rebuilt
        rec_f, rec_i, F1, T1, n1, s1, l1, fw1 = _forces_of(ti + delta, dt, x1, u1, w1, radius, mass,
                                                      free, u_crit, k_grav, rho, lx, ly, lz,
                                                      wall_vel, prm, rec_f, rec_i, cand)
        x, u, omega = _heun_correct(delta, x, u, omega, F_ext, T_ext, F0, T0, F1, T1, inv_m, inv_i,
                                    moving, lx, lz, acc_f, acc_t)
        half = 0.5 * delta
        for a in range(n):
            for d in range(3):
                acc_n[a, d] += half * (n0[a, d] + n1[a, d])
                acc_s[a, d] += half * (s0[a, d] + s1[a, d])
                acc_l[a, d] += half * (l0[a, d] + l1[a, d])
                acc_b[a, d] += half * (fw0[a, d] + fw1[a, d])
                acc_w[a, d] += half * (fw0[a, d + 3] + fw1[a, d + 3])
        rec_f, rec_i = _advance(delta, x, u, omega, radius, lx, ly, lz, wall_vel, prm, rec_f, rec_i,
                                reach)
    return (x, u, omega, acc_f, acc_t, acc_n, acc_s, acc_l, acc_b, acc_w, rec_f, rec_i, searches,
            pairs, x_ref)


