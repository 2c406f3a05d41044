"""Particle-wall and particle-particle collisions of [B17] (METHODS 5 and 6).

Model (all forces act on particle p; particle q receives the opposite force):

* gap ``zeta_n = |x_q - x_p| - R_p - R_q`` (minimum image in the periodic x and z), or the
  distance to the wall minus R_p; ``n`` the unit vector from p towards q (or towards the wall);
  ``g_cp = u_p - u_q + R_p omega_p x n + R_q omega_q x n`` (wall: ``u_q`` the wall velocity, no
  ``omega_q`` term), ``g_n = (g_cp . n) n``, ``g_t = g_cp - g_n``.
* lubrication, ``0 < zeta_n <= lubrication_range h``:
  ``F_l = -6 pi mu_f R_eff^2 g_n / max(zeta_n, zeta_min)`` with ``zeta_min = zeta_min R_mean``.
* normal contact, ``zeta_n <= 0`` (adaptive collision time [KF12b] with the explicit fit of [R15]):
  ``F_n = -k_n |zeta_n|^{3/2} n - d_n g_n``, k_n and d_n frozen at the start of the contact
  (see :func:`actm_coefficients`), contact time ``T_c = contact_steps dt``.
* tangential contact: ``F_t = -k_t xi_t - d_t g_t`` capped at ``mu |F_n|`` (``mu_s`` while sticking,
  ``mu_k`` once sliding), ``k_t = kappa m_eff pi^2 / T_c^2``, ``kappa = 2 (1 - nu_P) / (2 - nu_P)``,
  ``d_t = 2 sqrt(m_eff k_t) (-ln e) / sqrt(pi^2 + ln^2 e)``; torque on p ``R_p n x F_t`` and on q
  ``R_q n x F_t``.

References: [B17] Biegert, Vowinckel & Meiburg, J. Comput. Phys. 340:105 (2017); [KF12b] Kempe &
Froehlich, J. Fluid Mech. 709:445 (2012); [R15] Ray, Kempe & Froehlich, Int. J. Multiphase Flow
(2015).

Contact records
---------------
One record per interacting pair (p, q): q >= 0 another particle (q > p), q = -1 the bottom wall
(y = 0), q = -2 the top wall (y = ly). A record exists while the pair is within lubrication range
(``touching = 0``) or in a contact that has started (``touching = 1``). Records are kept sorted by
the key ``p (n + 2) + q + 2`` so that every operation on them is deterministic (bitwise restarts).
Float columns (``rec_f``): start time, u_in, k_n, d_n, k_t, d_t, xi_t (3), St of p, St of q.
Integer columns (``rec_i``): p, q, touching, sliding.

Time integration
----------------
:func:`integrate` advances the particles over a span in equal sub-steps with a predictor-corrector
(Heun) and the external force frozen; :func:`dry_step` applies the three spans (8/15, 2/15, 5/15) dt
of one fluid RK3 step with (8, 2, 5) sub-steps each ([B17], METHODS 5), so that every particle
sub-step is dt/15.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from .fluid import ALPHA
from .grid import wrap

__all__ = [
    "CollisionParams",
    "CollisionModel",
    "actm_coefficients",
    "integrate",
    "dry_step",
    "WALL_BOTTOM",
    "WALL_TOP",
    "RK3_SPANS",
]

WALL_BOTTOM = -1
WALL_TOP = -2
# fraction of the fluid step spanned by RK3 sub-step k: 2 alpha_k (METHODS 3)
RK3_SPANS = tuple(2.0 * a for a in ALPHA)

# explicit fit of [R15] for the adaptive collision time model
_FIT_A, _FIT_B, _FIT_C, _FIT_ALPHA, _FIT_TAU = 0.716, 0.830, 0.744, 1.111, 3.218

# record columns
F_T0, F_UIN, F_KN, F_DN, F_KT, F_DT, F_XI, F_STP, F_STQ = 0, 1, 2, 3, 4, 5, 6, 9, 10
N_F = 11
I_P, I_Q, I_TOUCH, I_SLIDE = 0, 1, 2, 3
N_I = 4
FLOAT_COLUMNS = ("t_start", "u_in", "k_n", "d_n", "k_t", "d_t", "xi_x", "xi_y", "xi_z", "st_p",
                 "st_q")
INT_COLUMNS = ("p", "q", "touching", "sliding")

# packed model constants handed to the kernels
(P_LAMBDA, P_TSTAR, P_KAPPA, P_DTFAC, P_MUS, P_MUK, P_ZMIN, P_LUB, P_MUF, P_NSTEPS, P_STCRIT,
 P_LUBON) = range(12)
N_P = 12


# ----------------------------------------------------------------------------- parameters
@dataclass(frozen=True)
class CollisionParams:
    """Collision-model parameters (METHODS 6; silicate defaults of [B17]).

    ``zeta_min`` is a fraction of the particle radius (of the mean radius for a pair),
    ``lubrication_range`` is in grid spacings ``h``, ``contact_steps`` sets
    ``T_c = contact_steps dt`` with dt the fluid time step. ``gravity`` is |g| (only used for the
    resting-contact stiffness floor ``m_p |g| (rest_overlap R_p)^{-3/2}``). ``lubrication=False``
    switches the lubrication force off (dry tests); so does ``mu_f = 0``.
    """

    mu_f: float
    rho_f: float
    h: float
    gravity: float = 0.0
    e_dry: float = 0.97
    poisson_ratio: float = 0.22
    mu_s: float = 0.8
    mu_k: float = 0.15
    zeta_min: float = 3e-3
    lubrication_range: float = 2.0
    contact_steps: float = 10.0
    st_crit: float = 5.0
    substeps: tuple = (8, 2, 5)
    rest_overlap: float = 1e-3
    lubrication: bool = True

    def __post_init__(self):
        def check(ok, key, allowed):
            if not ok:
                raise ValueError(f"collisions.{key} = {getattr(self, key)!r} must be {allowed}")

        def num(key):
            v = getattr(self, key)
            return (isinstance(v, (int, float, np.integer, np.floating))
                    and not isinstance(v, bool) and math.isfinite(v))

        for key in ("mu_f", "rho_f", "h", "gravity", "e_dry", "poisson_ratio", "mu_s", "mu_k",
                    "zeta_min", "lubrication_range", "contact_steps", "st_crit", "rest_overlap"):
            check(num(key), key, "a finite number")
        check(self.mu_f >= 0.0, "mu_f", ">= 0")
        check(self.rho_f > 0.0, "rho_f", "> 0")
        check(self.h > 0.0, "h", "> 0")
        check(self.gravity >= 0.0, "gravity", ">= 0 (the magnitude |g|)")
        check(0.0 < self.e_dry <= 1.0, "e_dry", "in (0, 1]")
        check(-1.0 < self.poisson_ratio <= 0.5, "poisson_ratio", "in (-1, 0.5]")
        check(self.mu_s >= 0.0, "mu_s", ">= 0")
        check(0.0 <= self.mu_k <= self.mu_s, "mu_k", "in [0, mu_s]")
        check(0.0 < self.zeta_min < 1.0, "zeta_min", "in (0, 1) (fraction of R_p)")
        check(self.lubrication_range >= 0.0, "lubrication_range", ">= 0 (grid spacings)")
        check(self.contact_steps > 0.0, "contact_steps", "> 0 (T_c in fluid time steps)")
        check(self.st_crit >= 0.0, "st_crit", ">= 0")
        check(0.0 < self.rest_overlap < 1.0, "rest_overlap", "in (0, 1) (fraction of R_p)")
        check(isinstance(self.lubrication, (bool, np.bool_)), "lubrication", "a bool")
        sub = self.substeps
        check(isinstance(sub, (tuple, list)) and len(sub) == 3
              and all(isinstance(s, (int, np.integer)) and not isinstance(s, bool) and s >= 1
                      for s in sub), "substeps", "three integers >= 1")
        object.__setattr__(self, "substeps", tuple(int(s) for s in sub))

    # derived constants ------------------------------------------------------
    @property
    def fit_lambda(self) -> float:
        """lambda of the [R15] fit, from eta = (ln e_dry)^2."""
        return _fit_lambda(self.e_dry)

    @property
    def kappa(self) -> float:
        """Tangential/normal stiffness ratio 2 (1 - nu_P) / (2 - nu_P)."""
        return 2.0 * (1.0 - self.poisson_ratio) / (2.0 - self.poisson_ratio)

    def packed(self) -> np.ndarray:
        """The constants the kernels need, as one float64 array."""
        lam = self.fit_lambda
        le = math.log(self.e_dry)
        p = np.zeros(N_P)
        p[P_LAMBDA] = lam
        # t* = P_TSTAR * T_c
        p[P_TSTAR] = math.sqrt(1.0 - _FIT_A * lam - _FIT_B * lam * lam) / _FIT_TAU
        p[P_KAPPA] = self.kappa
        # d_t = P_DTFAC * 2 sqrt(m_eff k_t)
        p[P_DTFAC] = -le / math.sqrt(math.pi ** 2 + le * le)
        p[P_MUS] = self.mu_s
        p[P_MUK] = self.mu_k
        p[P_ZMIN] = self.zeta_min
        p[P_LUB] = self.lubrication_range * self.h
        p[P_MUF] = self.mu_f
        p[P_NSTEPS] = self.contact_steps
        p[P_STCRIT] = self.st_crit
        lub_on = self.lubrication and self.mu_f > 0.0 and self.lubrication_range > 0.0
        p[P_LUBON] = 1.0 if lub_on else 0.0
        return p


def _fit_lambda(e_dry: float) -> float:
    eta = math.log(e_dry) ** 2
    a2t2 = (_FIT_ALPHA * _FIT_TAU) ** 2
    return (-0.5 * _FIT_C * eta + math.sqrt(0.25 * _FIT_C ** 2 * eta ** 2 + a2t2 * eta)) / a2t2


def actm_coefficients(e_dry: float, m_eff: float, u_in: float, t_c: float):
    """(k_n, d_n) of the adaptive collision time model with the [R15] fit (METHODS 6):

    lambda = [-C eta/2 + sqrt(C^2 eta^2/4 + a^2 tau^2 eta)] / (a^2 tau^2), eta = (ln e_dry)^2,
    t* = (T_c/tau) sqrt(1 - A lambda - B lambda^2), d_n = 2 lambda m_eff / t*,
    k_n = m_eff / (sqrt(u_in) t*^{5/2}), with A, B, C, a, tau = 0.716, 0.830, 0.744, 1.111, 3.218.
    No floors are applied here (see :meth:`CollisionModel.contact_coefficients`).
    """
    lam = _fit_lambda(e_dry)
    ts = t_c / _FIT_TAU * math.sqrt(1.0 - _FIT_A * lam - _FIT_B * lam * lam)
    return m_eff / (math.sqrt(u_in) * ts ** 2.5), 2.0 * lam * m_eff / ts


# ----------------------------------------------------------------------------- kernels
@numba.njit(cache=True, inline="always")
def _min_image(p, q, x, lx, lz):
    """x_q - x_p with the minimum-image convention in the periodic x and z."""
    d0 = x[q, 0] - x[p, 0]
    d0 -= lx * np.rint(d0 / lx)
    d2 = x[q, 2] - x[p, 2]
    d2 -= lz * np.rint(d2 / lz)
    return d0, x[q, 1] - x[p, 1], d2


@numba.njit(cache=True, inline="always")
def _add_pair(acc, p, q, f0, f1, f2):
    """acc[p] += f and, for a particle partner (q >= 0), acc[q] -= f (action and reaction)."""
    acc[p, 0] += f0
    acc[p, 1] += f1
    acc[p, 2] += f2
    if q >= 0:
        acc[q, 0] -= f0
        acc[q, 1] -= f1
        acc[q, 2] -= f2


@numba.njit(cache=True)
def _geometry(p, q, x, u, omega, radius, lx, ly, lz, wall_vel):
    """Gap, normal n (p -> q) and contact-point relative velocity g_cp of pair/wall (p, q)."""
    rp = radius[p]
    if q >= 0:
        d0, d1, d2 = _min_image(p, q, x, lx, lz)
        dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        gap = dist - rp - radius[q]
        if dist > 0.0:
            n0, n1, n2 = d0 / dist, d1 / dist, d2 / dist
        else:
            n0, n1, n2 = 0.0, 1.0, 0.0
        rq = radius[q]
        # omega_p R_p + omega_q R_q, crossed with n
        w0 = rp * omega[p, 0] + rq * omega[q, 0]
        w1 = rp * omega[p, 1] + rq * omega[q, 1]
        w2 = rp * omega[p, 2] + rq * omega[q, 2]
        v0 = u[p, 0] - u[q, 0]
        v1 = u[p, 1] - u[q, 1]
        v2 = u[p, 2] - u[q, 2]
    else:
        if q == WALL_BOTTOM:
            gap = x[p, 1] - rp
            n0, n1, n2 = 0.0, -1.0, 0.0
            iw = 0
        else:
            gap = ly - x[p, 1] - rp
            n0, n1, n2 = 0.0, 1.0, 0.0
            iw = 1
        w0 = rp * omega[p, 0]
        w1 = rp * omega[p, 1]
        w2 = rp * omega[p, 2]
        v0 = u[p, 0] - wall_vel[iw, 0]
        v1 = u[p, 1] - wall_vel[iw, 1]
        v2 = u[p, 2] - wall_vel[iw, 2]
    g0 = v0 + (w1 * n2 - w2 * n1)
    g1 = v1 + (w2 * n0 - w0 * n2)
    g2 = v2 + (w0 * n1 - w1 * n0)
    return gap, n0, n1, n2, g0, g1, g2


@numba.njit(cache=True)
def _rotate_onto_plane(xi0, xi1, xi2, n0, n1, n2):
    """Project xi onto the plane normal to n and restore its length."""
    length = math.sqrt(xi0 * xi0 + xi1 * xi1 + xi2 * xi2)
    if length == 0.0:
        return 0.0, 0.0, 0.0
    s = xi0 * n0 + xi1 * n1 + xi2 * n2
    a0, a1, a2 = xi0 - s * n0, xi1 - s * n1, xi2 - s * n2
    la = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    if la <= 1e-14 * length:
        return 0.0, 0.0, 0.0
    f = length / la
    return a0 * f, a1 * f, a2 * f


@numba.njit(cache=True)
def _wall_candidates(x, radius, free, ly, reach, out, count):
    n = x.shape[0]
    for i in range(n):
        if not free[i]:
            continue
        if x[i, 1] - radius[i] <= reach:
            out[count, 0] = i
            out[count, 1] = WALL_BOTTOM
            count += 1
        if ly - x[i, 1] - radius[i] <= reach:
            out[count, 0] = i
            out[count, 1] = WALL_TOP
            count += 1
    return count


@numba.njit(cache=True)
def _periodic_neighbours(c, nc, out):
    """The distinct cells c-1, c, c+1 of a periodic row of nc cells into out; returns their count."""
    if nc >= 3:
        for a in range(3):
            out[a] = (c + a - 1) % nc
        return 3
    for a in range(nc):
        out[a] = a
    return nc


@numba.njit(cache=True)
def _pair_candidates(x, radius, free, lx, ly, lz, reach):
    """All pairs (i < j, not both non-free) with gap <= reach, by cell lists (cost linear in n)."""
    n = x.shape[0]
    cs = 2.0 * radius.max() + reach
    if cs <= 0.0:
        cs = 1.0
    ncx = max(1, int(lx // cs))
    ncy = max(1, int(ly // cs))
    ncz = max(1, int(lz // cs))
    while ncx * ncy * ncz > 8 * n + 64:  # keep the cell count linear in n
        if ncx >= ncy and ncx >= ncz:
            ncx = max(1, ncx // 2)
        elif ncy >= ncz:
            ncy = max(1, ncy // 2)
        else:
            ncz = max(1, ncz // 2)
    head = -np.ones(ncx * ncy * ncz, dtype=np.int64)
    nxt = -np.ones(n, dtype=np.int64)
    cx = np.empty(n, dtype=np.int64)
    cy = np.empty(n, dtype=np.int64)
    cz = np.empty(n, dtype=np.int64)
    for i in range(n):
        ix = int(wrap(x[i, 0], lx) / lx * ncx)
        iz = int(wrap(x[i, 2], lz) / lz * ncz)
        iy = int(math.floor(x[i, 1] / ly * ncy))
        ix = min(max(ix, 0), ncx - 1)
        iy = min(max(iy, 0), ncy - 1)
        iz = min(max(iz, 0), ncz - 1)
        cx[i], cy[i], cz[i] = ix, iy, iz
        c = (ix * ncy + iy) * ncz + iz
        nxt[i] = head[c]
        head[c] = i
    cap = 4 * n + 16
    out = np.empty((cap, 2), dtype=np.int64)
    count = 0
    offx = np.empty(3, dtype=np.int64)
    offz = np.empty(3, dtype=np.int64)
    for i in range(n):
        # distinct neighbour cells in each direction (periodic in x and z)
        nox = _periodic_neighbours(cx[i], ncx, offx)
        noz = _periodic_neighbours(cz[i], ncz, offz)
        ylo = max(cy[i] - 1, 0)
        yhi = min(cy[i] + 1, ncy - 1)
        for a in range(nox):
            for jy in range(ylo, yhi + 1):
                for b in range(noz):
                    j = head[(offx[a] * ncy + jy) * ncz + offz[b]]
                    while j >= 0:
                        if j > i and (free[i] or free[j]):
                            d0, d1, d2 = _min_image(i, j, x, lx, lz)
                            lim = radius[i] + radius[j] + reach
                            if d0 * d0 + d1 * d1 + d2 * d2 <= lim * lim:
                                if count == out.shape[0]:
                                    grown = np.empty((2 * out.shape[0], 2), dtype=np.int64)
                                    grown[:count] = out[:count]
                                    out = grown
                                out[count, 0] = i
                                out[count, 1] = j
                                count += 1
                        j = nxt[j]
    return out[:count]


@numba.njit(cache=True)
def _sort_by_key(pairs, n):
    keys = pairs[:, 0] * (n + 2) + pairs[:, 1] + 2
    order = np.argsort(keys, kind="mergesort")
    out = np.empty_like(pairs)
    for a in range(pairs.shape[0]):
        out[a, 0] = pairs[order[a], 0]
        out[a, 1] = pairs[order[a], 1]
    return out


@numba.njit(cache=True)
def _walls_only(x, radius, free, ly, reach):
    out = np.empty((2 * x.shape[0], 2), dtype=np.int64)
    count = _wall_candidates(x, radius, free, ly, reach, out, 0)
    return out[:count].copy()


@numba.njit(cache=True)
def _merge(rec_f, rec_i, cand, n):
    """Union of the sorted records and the sorted candidates (new ones not touching)."""
    nr = rec_i.shape[0]
    nc = cand.shape[0]
    out_f = np.zeros((nr + nc, N_F))
    out_i = np.zeros((nr + nc, N_I), dtype=np.int64)
    a = 0
    b = 0
    m = 0
    while a < nr or b < nc:
        ka = rec_i[a, I_P] * (n + 2) + rec_i[a, I_Q] + 2 if a < nr else -1
        kb = cand[b, 0] * (n + 2) + cand[b, 1] + 2 if b < nc else -1
        if b >= nc or (a < nr and ka <= kb):
            out_f[m] = rec_f[a]
            out_i[m] = rec_i[a]
            if b < nc and ka == kb:
                b += 1
            a += 1
        else:
            out_i[m, I_P] = cand[b, 0]
            out_i[m, I_Q] = cand[b, 1]
            b += 1
        m += 1
    return out_f[:m].copy(), out_i[:m].copy()


@numba.njit(cache=True)
def _start_contact(rf, p, q, u_in, t, dt, radius, mass, free, u_crit, k_grav, rho, prm):
    """Fill the frozen coefficients of a contact that starts now (METHODS 6)."""
    t_c = prm[P_NSTEPS] * dt
    q_free = q >= 0 and free[q]
    if q_free and free[p]:
        m_eff = mass[p] * mass[q] / (mass[p] + mass[q])
    elif free[p]:
        m_eff = mass[p]
    else:
        m_eff = mass[q]
    uc = 0.0
    kg = 0.0
    if free[p]:
        uc = u_crit[p]
        kg = k_grav[p]
    if q_free:
        uc = max(uc, u_crit[q])
        kg = max(kg, k_grav[q])
    # guard for mu_f = 0 and a contact that starts at rest: a speed that crosses the resting
    # overlap in one contact time (only reached when u_crit is smaller)
    rmin = radius[p] if q < 0 else min(radius[p], radius[q])
    u_min = 1e-3 * rmin / t_c
    slow = u_in < max(uc, u_min)
    u_eff = max(u_in, uc, u_min)
    lam = prm[P_LAMBDA]
    ts = prm[P_TSTAR] * t_c
    kn = m_eff / (math.sqrt(u_eff) * ts ** 2.5)
    if slow:
        kn = max(kn, kg)
    kt = prm[P_KAPPA] * m_eff * math.pi ** 2 / (t_c * t_c)
    rf[F_T0] = t
    rf[F_UIN] = u_in
    rf[F_KN] = kn
    rf[F_DN] = 2.0 * lam * m_eff / ts
    rf[F_KT] = kt
    rf[F_DT] = 2.0 * math.sqrt(m_eff * kt) * prm[P_DTFAC]
    rf[F_XI] = 0.0
    rf[F_XI + 1] = 0.0
    rf[F_XI + 2] = 0.0
    muf = prm[P_MUF]
    st_p = rho[p] * u_in * 2.0 * radius[p] / (9.0 * muf) if muf > 0.0 else np.inf
    st_q = st_p
    if q >= 0:
        st_q = rho[q] * u_in * 2.0 * radius[q] / (9.0 * muf) if muf > 0.0 else np.inf
    rf[F_STP] = st_p
    rf[F_STQ] = st_q


@numba.njit(cache=True)
def _evaluate(t, dt, x, u, omega, radius, mass, free, u_crit, k_grav, rho, lx, ly, lz, wall_vel,
              prm, rec_f, rec_i, F, T, Fn, Ft, Fl):
    """Collision forces with the current records; starts records of contacts that begin now."""
    F[:] = 0.0
    T[:] = 0.0
    Fn[:] = 0.0
    Ft[:] = 0.0
    Fl[:] = 0.0
    lub_on = prm[P_LUBON] > 0.0
    lub_range = prm[P_LUB]
    for r in range(rec_i.shape[0]):
        p = rec_i[r, I_P]
        q = rec_i[r, I_Q]
        gap, n0, n1, n2, g0, g1, g2 = _geometry(p, q, x, u, omega, radius, lx, ly, lz, wall_vel)
        gdn = g0 * n0 + g1 * n1 + g2 * n2
        f0 = 0.0
        f1 = 0.0
        f2 = 0.0
        if gap <= 0.0:
            if rec_i[r, I_TOUCH] == 0:
                if gdn < 0.0:
                    continue  # overlapping but separating: no contact is started
                _start_contact(rec_f[r], p, q, gdn, t, dt, radius, mass, free, u_crit, k_grav,
                               rho, prm)
                rec_i[r, I_TOUCH] = 1
                rec_i[r, I_SLIDE] = 0
            kn = rec_f[r, F_KN]
            dn = rec_f[r, F_DN]
            # normal force F_n = -k_n |zeta|^1.5 n - d_n g_n  (a scalar along n)
            fns = -kn * (-gap) ** 1.5 - dn * gdn
            a0, a1, a2 = fns * n0, fns * n1, fns * n2
            fn_mag = abs(fns)
            # tangential: trial force of the spring rotated onto the current tangent plane
            gt0, gt1, gt2 = g0 - gdn * n0, g1 - gdn * n1, g2 - gdn * n2
            xi0, xi1, xi2 = _rotate_onto_plane(rec_f[r, F_XI], rec_f[r, F_XI + 1],
                                               rec_f[r, F_XI + 2], n0, n1, n2)
            kt = rec_f[r, F_KT]
            dtt = rec_f[r, F_DT]
            b0 = -kt * xi0 - dtt * gt0
            b1 = -kt * xi1 - dtt * gt1
            b2 = -kt * xi2 - dtt * gt2
            sliding = rec_i[r, I_SLIDE] != 0
            mu = prm[P_MUK] if sliding else prm[P_MUS]
            bt = math.sqrt(b0 * b0 + b1 * b1 + b2 * b2)
            cap = mu * fn_mag
            # sticking: the spring force up to the cap; sliding: kinetic friction mu_k |F_n| along
            # the trial force (the spring was reset to it at the end of the previous sub-step)
            if bt > cap or (sliding and bt > 0.0):
                s = cap / bt
                b0 *= s
                b1 *= s
                b2 *= s
            _add_pair(Fn, p, q, a0, a1, a2)
            _add_pair(Ft, p, q, b0, b1, b2)
            # torque R n x F_t on p and on q
            c0 = n1 * b2 - n2 * b1
            c1 = n2 * b0 - n0 * b2
            c2 = n0 * b1 - n1 * b0
            rp = radius[p]
            T[p, 0] += rp * c0
            T[p, 1] += rp * c1
            T[p, 2] += rp * c2
            f0 = a0 + b0
            f1 = a1 + b1
            f2 = a2 + b2
            if q >= 0:
                rq = radius[q]
                T[q, 0] += rq * c0
                T[q, 1] += rq * c1
                T[q, 2] += rq * c2
        elif lub_on and gap <= lub_range:
            if q >= 0:
                reff = radius[p] * radius[q] / (radius[p] + radius[q])
                zmin = prm[P_ZMIN] * 0.5 * (radius[p] + radius[q])
            else:
                reff = radius[p]
                zmin = prm[P_ZMIN] * radius[p]
            c = -6.0 * math.pi * prm[P_MUF] * reff * reff * gdn / max(gap, zmin)
            f0, f1, f2 = c * n0, c * n1, c * n2
            _add_pair(Fl, p, q, f0, f1, f2)
        else:
            continue
        _add_pair(F, p, q, f0, f1, f2)


@numba.njit(cache=True)
def _advance(delta, x, u, omega, radius, lx, ly, lz, wall_vel, prm, rec_f, rec_i, reach):
    """Spring update over a sub-step of length delta; returns the records that remain."""
    nr = rec_i.shape[0]
    keep = np.zeros(nr, dtype=np.bool_)
    for r in range(nr):
        p = rec_i[r, I_P]
        q = rec_i[r, I_Q]
        gap, n0, n1, n2, g0, g1, g2 = _geometry(p, q, x, u, omega, radius, lx, ly, lz, wall_vel)
        if gap > reach:
            continue  # out of range: dropped
        keep[r] = True
        if rec_i[r, I_TOUCH] == 0:
            continue
        if gap > 0.0:
            # the contact has ended: back to a lubrication-range record
            rec_i[r, I_TOUCH] = 0
            rec_i[r, I_SLIDE] = 0
            rec_f[r, :] = 0.0
            continue
        gdn = g0 * n0 + g1 * n1 + g2 * n2
        gt0, gt1, gt2 = g0 - gdn * n0, g1 - gdn * n1, g2 - gdn * n2
        xi0, xi1, xi2 = _rotate_onto_plane(rec_f[r, F_XI], rec_f[r, F_XI + 1], rec_f[r, F_XI + 2],
                                           n0, n1, n2)
        xi0 += delta * gt0
        xi1 += delta * gt1
        xi2 += delta * gt2
        kt = rec_f[r, F_KT]
        dtt = rec_f[r, F_DT]
        b0 = -kt * xi0 - dtt * gt0
        b1 = -kt * xi1 - dtt * gt1
        b2 = -kt * xi2 - dtt * gt2
        fn_mag = abs(-rec_f[r, F_KN] * (-gap) ** 1.5 - rec_f[r, F_DN] * gdn)
        mu = prm[P_MUK] if rec_i[r, I_SLIDE] else prm[P_MUS]
        bt = math.sqrt(b0 * b0 + b1 * b1 + b2 * b2)
        cap = mu * fn_mag
        if bt > cap:
            # slip: reset the spring so that it carries exactly the Coulomb force
            rec_i[r, I_SLIDE] = 1
            s = cap / bt
            xi0 = -(s * b0 + dtt * gt0) / kt
            xi1 = -(s * b1 + dtt * gt1) / kt
            xi2 = -(s * b2 + dtt * gt2) / kt
        else:
            rec_i[r, I_SLIDE] = 0
        rec_f[r, F_XI] = xi0
        rec_f[r, F_XI + 1] = xi1
        rec_f[r, F_XI + 2] = xi2
    m = 0
    for r in range(nr):
        if keep[r]:
            m += 1
    out_f = np.empty((m, N_F))
    out_i = np.empty((m, N_I), dtype=np.int64)
    m = 0
    for r in range(nr):
        if keep[r]:
            out_f[m] = rec_f[r]
            out_i[m] = rec_i[r]
            m += 1
    return out_f, out_i


@numba.njit(cache=True)
def _fluid_off(x, radius, lx, ly, lz, prm, rec_f, rec_i, n):
    off = np.zeros(n, dtype=np.bool_)
    st_crit = prm[P_STCRIT]
    for r in range(rec_i.shape[0]):
        if rec_i[r, I_TOUCH] == 0:
            continue
        p = rec_i[r, I_P]
        q = rec_i[r, I_Q]
        rp = radius[p]
        if q >= 0:
            d0, d1, d2 = _min_image(p, q, x, lx, lz)
            gap = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) - rp - radius[q]
        elif q == WALL_BOTTOM:
            gap = x[p, 1] - rp
        else:
            gap = ly - x[p, 1] - rp
        if gap > 0.0:
            continue
        if rec_f[r, F_STP] > st_crit:
            off[p] = True
        if q >= 0 and rec_f[r, F_STQ] > st_crit:
            off[q] = True
    return off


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
def _candidates(x, radius, free, lx, ly, lz, reach):
    """Walls within reach and (only when there is more than one particle) pairs within reach,
    sorted by record key."""
    cand = _walls_only(x, radius, free, ly, reach)
    if x.shape[0] > 1:
        pairs = _pair_candidates(x, radius, free, lx, ly, lz, reach)
        if pairs.shape[0]:
            cand = np.concatenate((cand, pairs))
    return _sort_by_key(cand, x.shape[0])


@numba.njit(cache=True)
def _forces(t, dt, x, u, omega, radius, mass, free, u_crit, k_grav, rho, lx, ly, lz, wall_vel, prm,
            rec_f, rec_i, reach):
    """Records merged with the candidates within reach, then the collision force and torque and
    the normal, tangential and lubrication parts at (x, u, omega) and time t."""
    n = x.shape[0]
    rec_f, rec_i = _merge(rec_f, rec_i, _candidates(x, radius, free, lx, ly, lz, reach), n)
    F = np.empty((n, 3))
    T = np.empty((n, 3))
    Fn = np.empty((n, 3))
    Ft = np.empty((n, 3))
    Fl = np.empty((n, 3))
    _evaluate(t, dt, x, u, omega, radius, mass, free, u_crit, k_grav, rho, lx, ly, lz, wall_vel,
              prm, rec_f, rec_i, F, T, Fn, Ft, Fl)
    return rec_f, rec_i, F, T, Fn, Ft, Fl


@numba.njit(cache=True)
def _integrate(t, dt, span, n_sub, x, u, omega, F_ext, T_ext, inv_m, inv_i, moving, radius, mass,
               free, u_crit, k_grav, rho, lx, ly, lz, wall_vel, prm, rec_f, rec_i, reach):
    """The sub-step loop of :func:`integrate` (Heun, springs, wrap; ``moving`` the particles it
    advances, ``free`` the model's); returns x, u, omega, the accumulated
    sum(delta (F_c0 + F_c1)/2) of the force, the torque and the normal, tangential and lubrication
    parts, and the records."""
    n = x.shape[0]
    delta = span / n_sub
    acc_f = np.zeros((n, 3))
    acc_t = np.zeros((n, 3))
    acc_n = np.zeros((n, 3))
    acc_s = np.zeros((n, 3))
    acc_l = np.zeros((n, 3))
    for i in range(n_sub):
        ti = t + i * delta
        rec_f, rec_i, F0, T0, n0, s0, l0 = _forces(ti, dt, x, u, omega, radius, mass, free, u_crit,
                                                   k_grav, rho, lx, ly, lz, wall_vel, prm, rec_f,
                                                   rec_i, reach)
        x1, u1, w1 = _heun_predict(delta, x, u, omega, F_ext, T_ext, F0, T0, inv_m, inv_i, moving)
        rec_f, rec_i, F1, T1, n1, s1, l1 = _forces(ti + delta, dt, x1, u1, w1, radius, mass, free,
                                                   u_crit, k_grav, rho, lx, ly, lz, wall_vel, prm,
                                                   rec_f, rec_i, reach)
        x, u, omega = _heun_correct(delta, x, u, omega, F_ext, T_ext, F0, T0, F1, T1, inv_m, inv_i,
                                    moving, lx, lz, acc_f, acc_t)
        half = 0.5 * delta
        for a in range(n):
            for d in range(3):
                acc_n[a, d] += half * (n0[a, d] + n1[a, d])
                acc_s[a, d] += half * (s0[a, d] + s1[a, d])
                acc_l[a, d] += half * (l0[a, d] + l1[a, d])
        rec_f, rec_i = _advance(delta, x, u, omega, radius, lx, ly, lz, wall_vel, prm, rec_f, rec_i,
                                reach)
    return x, u, omega, acc_f, acc_t, acc_n, acc_s, acc_l, rec_f, rec_i


# ----------------------------------------------------------------------------- model
class CollisionModel:
    """Collision forces and contact records of a particle scene.

    Parameters
    ----------
    params : CollisionParams
    radius, mass, inertia : (n,) float arrays (inertia = 2/5 m R^2 for the solid sphere)
    free : (n,) bool; non-free (fixed or prescribed) particles are not integrated, free particles
        still collide with them; a pair of two non-free particles is skipped, and so are the walls
        for a non-free particle.
    lx, ly, lz : domain; x and z periodic, walls at y = 0 and y = ly.
    wall_velocity : optional (2, 3) velocities of the bottom and the top wall (default at rest).
    """

    def __init__(self, params: CollisionParams, radius, mass, inertia, free, lx, ly, lz,
                 wall_velocity=None):
        if not isinstance(params, CollisionParams):
            raise TypeError("params must be a CollisionParams")
        self.params = params
        self.radius = np.ascontiguousarray(radius, dtype=np.float64).reshape(-1)
        n = self.radius.size
        self.n = n
        self.mass = np.ascontiguousarray(mass, dtype=np.float64).reshape(-1)
        self.inertia = np.ascontiguousarray(inertia, dtype=np.float64).reshape(-1)
        self.free = np.ascontiguousarray(free, dtype=np.bool_).reshape(-1)
        for name, arr in (("mass", self.mass), ("inertia", self.inertia), ("free", self.free)):
            if arr.size != n:
                raise ValueError(f"collisions: {name} has {arr.size} entries, radius has {n}")
        if n == 0:
            raise ValueError("collisions: the scene has no particles")
        if np.any(~(self.radius > 0.0)):
            raise ValueError("collisions: radius must be > 0")
        fm = self.free
        if np.any(~(self.mass[fm] > 0.0)) or np.any(~np.isfinite(self.mass[fm])):
            raise ValueError("collisions: mass of a free particle must be finite and > 0")
        self.lx, self.ly, self.lz = float(lx), float(ly), float(lz)
        if not (self.lx > 0 and self.ly > 0 and self.lz > 0):
            raise ValueError("collisions: lx, ly, lz must be > 0")
        wv = np.zeros((2, 3)) if wall_velocity is None else np.array(wall_velocity, dtype=float)
        if wv.shape != (2, 3):
            raise ValueError("collisions: wall_velocity must have shape (2, 3)")
        self.wall_velocity = wv
        self._prm = params.packed()
        vol = 4.0 / 3.0 * math.pi * self.radius ** 3
        safe_m = np.where(fm, self.mass, 1.0)
        # per-particle constants; zero for non-free particles (they never set a contact's scales)
        self._rho = np.where(fm, safe_m / vol, 0.0)
        # u_crit = 9 St_crit mu_f / (rho_p D_p) (METHODS 6)
        self._u_crit = np.where(fm, 9.0 * params.st_crit * params.mu_f
                                / (np.where(fm, self._rho, 1.0) * 2.0 * self.radius), 0.0)
        self._k_grav = np.where(fm, safe_m * params.gravity
                                * (params.rest_overlap * self.radius) ** -1.5, 0.0)
        self._reach = params.lubrication_range * params.h if self._prm[P_LUBON] > 0 else 0.0
        self.rec_f = np.zeros((0, N_F))
        self.rec_i = np.zeros((0, N_I), dtype=np.int64)
        self.n_pair_searches = 0
        # per particle: time, frozen approach speed u_in and St of its first contact (NaN: none)
        self.first_contact = np.full((n, 3), np.nan)

    # ---------------------------------------------------------------- search
    def pair_search(self, x) -> np.ndarray:
        """Pairs (p, q), p < q, with gap <= reach (cell lists, minimum image in x and z)."""
        self.n_pair_searches += 1
        return _pair_candidates(np.ascontiguousarray(x, dtype=np.float64), self.radius, self.free,
                                self.lx, self.ly, self.lz, self._reach)

    # ---------------------------------------------------------------- forces
    def forces(self, t, dt, x, u, omega):
        """Collision force F (n,3) and torque T (n,3) at state (x, u, omega) and time t.

        Uses the current records, adds records for pairs/walls that came within reach, and starts
        a record (k_n, d_n, k_t, d_t, u_in, St frozen) for a contact that begins now (gap <= 0,
        not separating). dt is the fluid time step (T_c = contact_steps dt). ``parts`` holds the
        per-particle normal-contact, tangential and lubrication forces (n,3).
        """
        x = np.ascontiguousarray(x, dtype=np.float64)
        u = np.ascontiguousarray(u, dtype=np.float64)
        omega = np.ascontiguousarray(omega, dtype=np.float64)
        if not dt > 0:
            raise ValueError(f"collisions: dt = {dt!r} must be > 0")
        self.n_pair_searches += self.n > 1
        self.rec_f, self.rec_i, F, T, Fn, Ft, Fl = _forces(
            float(t), float(dt), x, u, omega, *self._kernel_args())
        return F, T, {"normal": Fn, "tangential": Ft, "lubrication": Fl}

    def _kernel_args(self):
        """The model's constants and records, in ``_forces``'s order after t, dt, x, u, omega."""
        return (self.radius, self.mass, self.free, self._u_crit, self._k_grav, self._rho, self.lx,
                self.ly, self.lz, self.wall_velocity, self._prm, self.rec_f, self.rec_i,
                self._reach)

    def fluid_forces_off(self, x) -> np.ndarray:
        """bool (n): particles in a contact with gap <= 0 whose impact Stokes number
        St = rho_p u_in D_p / (9 mu_f) exceeds st_crit ([B17] Eqs. 21-22)."""
        x = np.ascontiguousarray(x, dtype=np.float64)
        return _fluid_off(x, self.radius, self.lx, self.ly, self.lz, self._prm, self.rec_f,
                          self.rec_i, self.n)

    def contact_coefficients(self, p, q, u_in, dt) -> dict:
        """k_n, d_n, k_t, d_t, St_p, St_q that a contact (p, q) starting at approach speed u_in
        would get (including the slow-contact rule and the gravity floor)."""
        rf = np.zeros(N_F)
        _start_contact(rf, int(p), int(q), float(u_in), 0.0, float(dt), self.radius, self.mass,
                       self.free, self._u_crit, self._k_grav, self._rho, self._prm)
        return {"k_n": rf[F_KN], "d_n": rf[F_DN], "k_t": rf[F_KT], "d_t": rf[F_DT],
                "st_p": rf[F_STP], "st_q": rf[F_STQ]}

    @property
    def u_crit(self) -> np.ndarray:
        """Per-particle critical approach speed 9 St_crit mu_f / (rho_p D_p)."""
        return self._u_crit.copy()

    def note_contacts(self, t):
        """Keep, for each particle not yet in contact, time t, u_in and St of the first touching
        record (a wall or a partner) it appears in."""
        fc = self.first_contact
        if not self.rec_i.shape[0] or not np.isnan(fc[:, 0]).any():
            return
        rows = np.nonzero(self.rec_i[:, I_TOUCH] == 1)[0]
        for col, st_col in ((I_P, F_STP), (I_Q, F_STQ)):
            who = self.rec_i[rows, col]
            keep = who >= 0
            r, w = rows[keep], who[keep]
            new = np.isnan(fc[w, 0])
            w_new, first = np.unique(w[new], return_index=True)
            r_new = r[new][first]
            fc[w_new, 0] = t
            fc[w_new, 1] = self.rec_f[r_new, F_UIN]
            fc[w_new, 2] = self.rec_f[r_new, st_col]

    # ---------------------------------------------------------------- records
    @property
    def n_records(self) -> int:
        return int(self.rec_i.shape[0])

    def records(self) -> dict:
        """The contact records as named columns (copies)."""
        out = {name: self.rec_f[:, k].copy() for k, name in enumerate(FLOAT_COLUMNS)}
        out.update({name: self.rec_i[:, k].copy() for k, name in enumerate(INT_COLUMNS)})
        return out

    def state_dict(self) -> dict:
        """Everything needed to continue bitwise: the records, as numpy arrays (copies)."""
        return {"collision_records_f": self.rec_f.copy(),
                "collision_records_i": self.rec_i.copy(),
                "collision_n_particles": np.array(self.n, dtype=np.int64),
                "collision_first_contact": self.first_contact.copy()}

    def load_state_dict(self, d: dict):
        rf = np.ascontiguousarray(d["collision_records_f"], dtype=np.float64)
        ri = np.ascontiguousarray(d["collision_records_i"], dtype=np.int64)
        n = int(np.asarray(d["collision_n_particles"]))
        if n != self.n:
            raise ValueError(f"collisions: checkpoint has {n} particles, the model {self.n}")
        if rf.ndim != 2 or rf.shape[1] != N_F or ri.ndim != 2 or ri.shape[1] != N_I \
                or rf.shape[0] != ri.shape[0]:
            raise ValueError("collisions: checkpoint records have the wrong shape")
        if ri.shape[0] and (ri[:, I_P].min() < 0 or ri[:, I_P].max() >= n or ri[:, I_Q].min() < -2
                            or ri[:, I_Q].max() >= n):
            raise ValueError("collisions: checkpoint records name particles that do not exist")
        self.rec_f = rf.copy()
        self.rec_i = ri.copy()
        if "collision_first_contact" in d:
            self.first_contact[...] = d["collision_first_contact"]


# ----------------------------------------------------------------------------- integration
def integrate(model: CollisionModel, t, dt, span, n_sub, x, u, omega, F_ext, T_ext, mass, inertia,
              free) -> dict:
    """Advance the free particles over ``span`` in ``n_sub`` equal sub-steps delta = span/n_sub
    with the external force F_ext and torque T_ext frozen. Each sub-step (Heun):

        F_c0 = F_c(x, u);  u~ = u + delta/m (F_ext + F_c0);  x~ = x + delta/2 (u + u~)
        F_c1 = F_c(x~, u~); u' = u + delta/m (F_ext + (F_c0 + F_c1)/2);  x' = x + delta/2 (u + u')

    omega alike with I and the torques, then the spring update and the periodic wrap in x and z.
    Non-free particles keep x, u, omega (their motion belongs to the caller).

    Returns a dict: ``x``, ``u``, ``omega`` (new arrays) and the time averages over the span of
    what was applied, sum(delta (F_c0 + F_c1)/2) / span: ``force``, ``torque``, and per part
    ``force_normal``, ``force_tangential``, ``force_lubrication``.
    """
    n_sub = int(n_sub)
    if n_sub < 1:
        raise ValueError(f"collisions: n_sub = {n_sub} must be >= 1")
    if not span > 0:
        raise ValueError(f"collisions: span = {span!r} must be > 0")
    n = model.n
    x = np.ascontiguousarray(x, dtype=np.float64)
    u = np.ascontiguousarray(u, dtype=np.float64)
    omega = np.ascontiguousarray(omega, dtype=np.float64)
    F_ext = np.ascontiguousarray(F_ext, dtype=np.float64)
    T_ext = np.ascontiguousarray(T_ext, dtype=np.float64)
    free = np.ascontiguousarray(free, dtype=np.bool_)
    mass = np.asarray(mass, dtype=np.float64)
    inertia = np.asarray(inertia, dtype=np.float64)
    inv_m = np.where(free, 1.0 / np.where(free, mass, 1.0), 0.0)
    inv_i = np.where(free, 1.0 / np.where(free, inertia, 1.0), 0.0)
    if not dt > 0:
        raise ValueError(f"collisions: dt = {dt!r} must be > 0")
    args = model._kernel_args()
    x, u, omega, *acc, model.rec_f, model.rec_i = _integrate(
        float(t), float(dt), float(span), n_sub, x, u, omega, F_ext, T_ext, inv_m, inv_i, free,
        *args)
    model.n_pair_searches += 2 * n_sub * (n > 1)
    names = ("force", "torque", "force_normal", "force_tangential", "force_lubrication")
    out = {k: v / span for k, v in zip(names, acc)}
    out.update(x=x, u=u, omega=omega)
    return out


def dry_step(model: CollisionModel, t, dt, x, u, omega, F_ext, T_ext, mass=None, inertia=None,
             free=None) -> dict:
    """One fluid step dt of particle motion alone: the RK3 spans (8/15, 2/15, 5/15) dt integrated
    with substeps = (8, 2, 5) sub-steps (each dt/15 by default), F_ext and T_ext frozen.
    Returns the dict of :func:`integrate` with the averages taken over dt."""
    mass = model.mass if mass is None else mass
    inertia = model.inertia if inertia is None else inertia
    free = model.free if free is None else free
    acc = None
    t0 = t
    for frac, n_sub in zip(RK3_SPANS, model.params.substeps):
        span = frac * dt
        res = integrate(model, t0, dt, span, n_sub, x, u, omega, F_ext, T_ext, mass, inertia, free)
        x, u, omega = res["x"], res["u"], res["omega"]
        if acc is None:
            acc = {k: v * (span / dt) for k, v in res.items() if k not in ("x", "u", "omega")}
        else:
            for k in acc:
                acc[k] += res[k] * (span / dt)
        t0 += span
    acc.update(x=x, u=u, omega=omega)
    return acc
